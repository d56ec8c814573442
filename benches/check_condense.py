#!/usr/bin/env python3
"""Rebuilds the static residual of a `gearvib condense` export with NumPy alone, from the
matrices, coupling rows and index.json — a check that the export describes the model fully.

    cargo run --release -- condense examples/reference-gearbox.toml --out target/condense
    python3 benches/check_condense.py target/condense
"""
import json, numpy as np, sys
d = sys.argv[1]
ix = json.load(open(f"{d}/index.json"))
K = np.load(f"{d}/stiffness.npy"); f = np.load(f"{d}/static_load.npy"); x = np.load(f"{d}/static_state.npy")
r = f - K @ x
for m in ix["meshes"]:
    # The static residual has no transmission error (gearvib's static state, eq. 16).
    c = np.load(f"{d}/{m['row']}"); dd = c @ x; gd = dd
    cb = np.load(f"{d}/{m['back_row']}"); gdb = cb @ x
    k = m["mean_stiffness"]; cl = m["backlash"]
    F = k*gd if gd > 0 else 0.0
    Fb = k*(gdb - cl) if gdb > cl else 0.0
    r -= c * (F - k*dd) + cb * Fb
for b in ix["bearings"]:
    Ri = np.load(f"{d}/{b['inner_rows']}"); Ro = np.load(f"{d}/{b['outer_rows']}") if b["outer_rows"] else 0*Ri
    D = Ri @ x - Ro @ x
    n = b["elements"]; e = b["hertz_exponent"]; kc = b["contact_stiffness"]; a = b["contact_angle"]
    F = np.zeros(3)
    for j in range(n):
        th = b["initial_angle"] + 2*np.pi*j/n
        u = np.array([np.cos(th)*np.cos(a), np.sin(th)*np.cos(a), np.sin(a)])
        dl = u @ D - b["clearance"]
        if dl > 0: F -= kc * dl**e * u
    rem = F + np.array(b["linear_stiffness"]) @ D
    r += Ri.T @ rem - Ro.T @ rem
print("symmetric K:", np.abs(K-K.T).max()/np.abs(K).max(), " rebuilt static residual:", np.linalg.norm(r), "N; gearvib:", ix["static_residual"])
