#!/usr/bin/env python3
r"""Integrates the exported condensed model of a gearbox (`gearvib condense`) with SciPy's
`solve_ivp(method="DOP853")` and compares wall time and gearing deformations with
`gearvib simulate` at the same t_end, rtol and atol, in the same run.

The right-hand side is the one of `Gearbox::rhs` (src/condensed/gearbox.rs), M = I in modal
coordinates, y = [x; v]:

    ẍ = f_E − K x − (D + ω₀G) v + Σ_meshes c (k̄ d + b ḋ − F(GD, ĠD, t))
                                 + Σ_bearings Rᵀ (F_Hertz(Δ, t) + K_B Δ)

with d = c·x, GD = d − Δ_TE(t), the backlash law (normal / interruption / inverse, damping
"always" or "contact"), constant or Cai stiffness (pairs in mesh taken at t), Δ = R x with
R = R_in − R_out, and the Hertz elements at θ_j = θ₀ + ω_cage t + 2πj/N.

SciPy gets no event location: gearvib locates every mesh switch (GD = 0, GD = −c), every rolling
element's loss of contact and every Cai stiffness jump and holds one branch of the law per step;
SciPy steps over these kinks and only its error control notices them. SciPy's work is therefore
a lower bound of what the same accuracy guarantee would cost it, and its results near a switch
are only as good as the step-size controller happens to make them.

Run from the repository root:

    cargo build --release
    pip install --user numpy scipy
    target/release/gearvib condense examples/reference-gearbox.toml --out target/condense
    python3 benches/scipy_solve_ivp.py --export target/condense          # runs gearvib simulate itself
    # or compare with an existing run (its t_end, rtol, atol are taken from its summary.json):
    target/release/gearvib simulate examples/reference-gearbox.toml --t-end 0.02 \
        --rtol 1e-8 --atol 1e-12 --out target/sim
    python3 benches/scipy_solve_ivp.py --export target/condense --gearvib-out target/sim
"""
import argparse, json, math, os, subprocess, sys, time
import numpy as np
from scipy.integrate import solve_ivp

TWO_PI = 2.0 * math.pi


class CondensedGearbox:
    """The condensed model of eq. (14) rebuilt from an export folder."""

    def __init__(self, folder):
        ld = lambda name: np.load(os.path.join(folder, name))
        self.index = ix = json.load(open(os.path.join(folder, "index.json")))
        self.m = m = ix["size"]
        self.K = ld("stiffness.npy")
        # damping.npy is D without gyroscopics; the operator holds D + ω₀G.
        self.D = ld("damping.npy") + ix["driving_speed_rad_s"] * ld("gyroscopic.npy")
        self.f = ld("static_load.npy")
        self.x0 = ld("static_state.npy")
        self.meshes = ix["meshes"]
        self.C = np.array([ld(me["row"]) for me in self.meshes]).reshape(-1, m)
        # Back flanks (SPEC §5): their own row c_b; exports from before it had the torsional
        # back law only, c_b = −c.
        self.Cb = np.array([ld(me["back_row"]) if "back_row" in me else -ld(me["row"])
                            for me in self.meshes]).reshape(-1, m)
        # External harmonic excitations: row · A cos(ω t + φ).
        ex = ix.get("excitations", [])
        self.E = np.array([ld(e["row"]) * e["amplitude"] for e in ex]).reshape(-1, m)
        self.ex_w = np.array([TWO_PI * e["frequency_hz"] for e in ex])
        self.ex_phase = np.array([e["phase"] for e in ex])
        self.kbar = np.array([me["mean_stiffness"] for me in self.meshes])
        self.b = np.array([me["damping"] for me in self.meshes])
        self.backlash = np.array([me["backlash"] for me in self.meshes])
        self.always = np.array([me["damping_mode"] == "always" for me in self.meshes])
        for me in self.meshes:
            if me["stiffness_law"] not in ("constant", "cai"):
                sys.exit(f"unknown stiffness law {me['stiffness_law']!r} of mesh {me['name']}")
        # Bearings: Δ = R x with R = R_in − R_out, stacked 3 rows per bearing; elements flat.
        rows, kb, el = [], [], {k: [] for k in "bid theta0 start cage ca sa kc cl e".split()}
        for i, be in enumerate(ix["bearings"]):
            r = ld(be["inner_rows"])
            if be["outer_rows"]:
                r = r - ld(be["outer_rows"])
            rows.append(r)
            kb.append(be["linear_stiffness"])
            n = be["elements"]
            el["bid"] += [i] * n
            el["theta0"] += list(TWO_PI * np.arange(n) / n)
            for key, v in [("start", be["initial_angle"]), ("cage", be["cage_speed"]),
                           ("ca", math.cos(be["contact_angle"])), ("sa", math.sin(be["contact_angle"])),
                           ("kc", be["contact_stiffness"]),
                           ("cl", be["clearance"]), ("e", be["hertz_exponent"])]:
                el[key] += [v] * n
        self.nb = len(rows)
        self.R = np.vstack(rows) if rows else np.zeros((0, m))
        self.KB = np.array(kb).reshape(-1, 3, 3)
        self.el = {k: np.array(v) for k, v in el.items()}
        self.bid = np.array(el["bid"], dtype=int)
        # S sums element forces per bearing: F_b = S @ f_elements.
        self.S = np.zeros((self.nb, len(self.bid)))
        self.S[self.bid, np.arange(len(self.bid))] = 1.0

    def te(self, t):
        """Δ(t) and Δ̇(t) of every mesh: Σ_k A_k sin(k·2π frac(t/T) + φ_k)."""
        val, rate = np.zeros(len(self.meshes)), np.zeros(len(self.meshes))
        for i, me in enumerate(self.meshes):
            T = me["mesh_period"]
            theta = TWO_PI * ((t / T) % 1.0)
            for k, (a, ph) in enumerate(me["transmission_error"], start=1):
                val[i] += a * math.sin(k * theta + ph)
                rate[i] += a * k * TWO_PI / T * math.cos(k * theta + ph)
        return val, rate

    def stiffness(self, t):
        """k_z(t) of every mesh (Cai: sum of the parabolas of the pairs in mesh at t)."""
        k = self.kbar.copy()
        for i, me in enumerate(self.meshes):
            if me["stiffness_law"] != "cai":
                continue
            T, eps, km = me["mesh_period"], me["contact_ratio"], me["single_pair_stiffness"]
            offset = me["stiffness_phase"] / TWO_PI * T
            youngest = math.floor((t - offset) / T)
            ages = t - (offset + (youngest - np.arange(int(eps) + 2)) * T)
            ages = ages[(ages >= 0.0) & (ages < eps * T)]
            u = ages / (eps * T)
            k[i] = np.sum(km * (0.55 + 1.8 * u * (1.0 - u)))
        return k

    def gd(self, t, x, v):
        """(d, ḋ, GD, ĠD) of every mesh."""
        d, dd = self.C @ x, self.C @ v
        te, te_rate = self.te(t)
        return d, dd, d - te, dd - te_rate

    def mesh_forces(self, t, gd, rate, gdb, rateb):
        """Front and back normal forces of the backlash law (SPEC §5), contacts from GD and
        GD_b (no branch held): front while GD > 0, back while GD_b > c."""
        k, c = self.stiffness(t), self.backlash
        front, back = gd > 0.0, gdb > c
        f = np.where(front, k * gd + self.b * rate, np.where(~back & self.always, self.b * rate, 0.0))
        fb = np.where(back, k * (gdb - c) + self.b * rateb, 0.0)
        return f, fb

    def rhs(self, t, y):
        m = self.m
        x, v = y[:m], y[m:]
        acc = self.f - self.K @ x - self.D @ v
        if len(self.E):
            acc += self.E.T @ np.cos(self.ex_w * t + self.ex_phase)
        if len(self.meshes):
            d, dd = self.C @ x, self.C @ v
            te, te_rate = self.te(t)
            f, fb = self.mesh_forces(t, d - te, dd - te_rate, self.Cb @ x + te, self.Cb @ v + te_rate)
            acc += self.C.T @ (self.kbar * d + self.b * dd - f) - self.Cb.T @ fb
        if self.nb:
            e = self.el
            delta = (self.R @ x).reshape(self.nb, 3)
            theta = np.mod(e["start"] + e["cage"] * t, TWO_PI) + e["theta0"]
            w = np.stack([np.cos(theta) * e["ca"], np.sin(theta) * e["ca"], e["sa"]], axis=1)
            defl = np.einsum("ij,ij->i", w, delta[self.bid]) - e["cl"]
            q = e["kc"] * np.maximum(defl, 0.0) ** e["e"]
            rem = -(self.S @ (q[:, None] * w)) + np.einsum("bij,bj->bi", self.KB, delta)
            acc += self.R.T @ rem.reshape(-1)
        return np.concatenate([v, acc])


def run_gearvib(args):
    out = args.gearvib_out or "target/scipy-bench/gearvib"
    best = None
    if args.gearvib_out is None:
        cmd = [args.gearvib, "simulate", args.model, "--t-end", repr(args.t_end), "--rtol", repr(args.rtol),
               "--atol", repr(args.atol), "--out", out]
        print("running:", " ".join(cmd), f"(best of {args.repeat})")
        for _ in range(args.repeat):
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            wall = json.load(open(os.path.join(out, "summary.json")))["results"]["wall_seconds"]
            best = wall if best is None else min(best, wall)
    summary = json.load(open(os.path.join(out, "summary.json")))
    if best is not None:  # every run integrates the same steps; keep the least disturbed time
        res = summary["results"]
        res["simulated_seconds_per_wall_second"] *= res["wall_seconds"] / best
        res["wall_seconds"] = best
    header = open(os.path.join(out, "time_courses.csv")).readline().strip().split(",")
    data = np.load(os.path.join(out, "time_courses.npy"))
    return out, summary, dict(zip(header, data.T))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--export", default="target/condense", help="folder of `gearvib condense`")
    p.add_argument("--gearvib-out", help="folder of an existing `gearvib simulate` run (else it is run here)")
    p.add_argument("--model", default="examples/reference-gearbox.toml")
    p.add_argument("--gearvib", default="target/release/gearvib")
    p.add_argument("--t-end", type=float, default=0.02, help="s (0.02 s ≈ 18 mesh periods of G1 at 2300 rpm)")
    p.add_argument("--rtol", type=float, default=1e-8, help="the model's analysis.rtol default")
    p.add_argument("--atol", type=float, default=1e-12, help="the model's analysis.atol default")
    p.add_argument("--repeat", type=int, default=3,
                   help="run each integrator this many times and report the best wall time (a shared machine)")
    args = p.parse_args()

    if not os.path.exists(os.path.join(args.export, "index.json")):
        sys.exit(f"no export in {args.export}: run `{args.gearvib} condense {args.model} --out {args.export}` first")
    g = CondensedGearbox(args.export)
    out, summary, courses = run_gearvib(args)
    st, res = summary["settings"], summary["results"]
    if args.gearvib_out:  # integrate what that run integrated
        args.t_end, args.rtol, args.atol = st["t_end"], st["rtol"], st["atol"]
    omega = TWO_PI * st["speed_rpm"] / 60.0
    same_speed = math.isclose(omega, abs(g.index["driving_speed_rad_s"]), rel_tol=1e-9)
    # summary.json's `model` is the model file's path since the one summary layout; the name is
    # `model_name` (what the export's index calls `model`).
    name = summary.get("model_name", summary["model"])
    if not same_speed or name != g.index["model"]:
        sys.exit(f"the export ({g.index['model']}, {g.index['driving_speed_rad_s']:.6g} rad/s) and the gearvib run "
                 f"({name}, {omega:.6g} rad/s) are not the same model and speed")
    if not res["completed"]:
        print("warning: the gearvib run stopped early:", res["error"])

    t_grid = courses["t_s"]
    t_grid = t_grid[t_grid <= args.t_end]
    y0 = np.concatenate([g.x0, np.zeros(g.m)])
    print(f"model {g.index['model']}: m = {g.m}, {len(g.meshes)} meshes, {g.nb} bearings; "
          f"t_end = {args.t_end:g} s, rtol = {args.rtol:g}, atol = {args.atol:g}")
    wall = math.inf
    for _ in range(max(1, args.repeat)):
        start = time.perf_counter()
        sol = solve_ivp(g.rhs, (0.0, args.t_end), y0, method="DOP853", t_eval=t_grid, rtol=args.rtol, atol=args.atol)
        wall = min(wall, time.perf_counter() - start)
    if not sol.success:
        print("warning: SciPy stopped early:", sol.message)
    reached = sol.t[-1] if len(sol.t) else 0.0

    rows = [("SciPy solve_ivp DOP853 (no event location)", wall, sol.nfev, reached / wall, "-"),
            ("gearvib DOP853 + event location", res["wall_seconds"], res["rhs_evaluations"],
             res["simulated_seconds_per_wall_second"],
             f"{res['steps']} steps, {res['mesh_switches']} mesh / {res['bearing_switches']} bearing switches")]
    print(f"\n{'integrator':44} {'wall s':>9} {'nfev':>8} {'sim s/wall s':>13}  notes")
    for name, w, n, rate, note in rows:
        print(f"{name:44} {w:9.3f} {n:8d} {rate:13.4g}  {note}")
    per_eval = 1e6 * res["wall_seconds"] / res["rhs_evaluations"]
    print(f"speed ratio (SciPy wall / gearvib wall): {wall / res['wall_seconds']:.1f}x; "
          f"per evaluation: SciPy {1e6 * wall / sol.nfev:.1f} µs, gearvib {per_eval:.2f} µs")
    print("(SciPy steps over every switch, so its work is a lower bound; gearvib's wall time excludes the "
          "condensation, like SciPy's excludes loading the export)")

    print(f"\ngearing deformation on gearvib's output grid ({len(sol.t)} points, gearvib: {out}):")
    for i, me in enumerate(g.meshes):
        ref = courses[f"gd_{me['name']}_m"][: len(sol.t)]
        ours = np.array([g.gd(t, sol.y[: g.m, j], sol.y[g.m:, j])[2][i] for j, t in enumerate(sol.t)])
        span = ref.max() - ref.min()
        diff = np.abs(ours - ref)
        j = int(diff.argmax())
        print(f"  mesh {me['name']}: GD in [{1e6 * ref.min():.3f}, {1e6 * ref.max():.3f}] µm; "
              f"max |GD_scipy − GD_gearvib| = {diff.max():.3e} m = {diff.max() / span:.2e} of the range "
              f"(at t = {1e3 * sol.t[j]:.3f} ms), rms {np.sqrt(np.mean(diff ** 2)) / span:.2e}")
        apart = np.nonzero(diff > 1e-3 * span)[0]
        if len(apart):  # impacts amplify small differences: the two runs drift apart from here
            print(f"    the difference first exceeds 1e-3 of the range at t = {1e3 * sol.t[apart[0]]:.3f} ms")


if __name__ == "__main__":
    main()
