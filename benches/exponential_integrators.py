#!/usr/bin/env python3
r"""Issue 13's first direction, measured: exponential integrators on the condensed gearbox.

The condensed model y' = L y + N(t, y), y = [x; v], with L = [[0, I], [-(K + sI), -D]]: the whole
linear operator of `gearvib condense` (shafts, housing, mean mesh stiffness, the bearings'
tangent stiffness, damping and gyroscopics; s = (2π·1 Hz)² moves the axial rigid-body modes off
their Jordan block and is handed back in N). N = rhs − L y is what the coupling laws add to
their linearisation, plus the static load and the transmission error. L is diagonalised once, in
coordinates with each velocity scaled by 1/sqrt(K_jj + s) (which brings cond(V) from ~1e5 to
~30), so the exponentials are elementwise.

Two methods against SciPy's DOP853 on short segments (no switch handling in any of them):
- Lawson–DOP853: DOP853's own 8th-order tableau in the integrating-factor frame, fixed steps;
- ETDRK4 (Cox & Matthews 2002; φ-functions by the contour means of Kassam & Trefethen 2005),
  fixed steps.
Each is compared at the segment's end with a DOP853 run at rtol 1e-13 (GD of every mesh); the
cost is counted in evaluations of N (rhs for DOP853). See benches/README.md, "Issue 13, fourth
round".

    target/release/gearvib condense benches/reference-gearbox-precalibration.toml --out target/pre-export
    target/release/gearvib simulate benches/reference-gearbox-precalibration.toml --t-end 0.01 \
        --rtol 1e-12 --atol 1e-16 --out target/pre-t10
    python3 benches/exponential_integrators.py target/pre-export target/pre-t10/final_state.npy
"""
import argparse, math, os, sys
import numpy as np
from scipy.integrate import solve_ivp
from scipy.integrate._ivp import dop853_coefficients as dop853

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scipy_solve_ivp import CondensedGearbox  # noqa: E402

A = dop853.A[:12, :12]
B = dop853.B
C = dop853.C[:12]


class Split:
    """L in a scaled eigenbasis, and N in those coordinates."""

    def __init__(self, g, shift_hz=1.0):
        self.g, m = g, g.m
        self.m = m
        s = (2 * math.pi * shift_hz) ** 2
        n = 2 * m
        L = np.zeros((n, n))
        L[:m, m:] = np.eye(m)
        L[m:, :m] = -(g.K + s * np.eye(m))
        L[m:, m:] = -g.D
        self.L = L
        scale = np.concatenate([np.ones(m), 1.0 / np.sqrt(np.diag(g.K) + s)])
        lam, W = np.linalg.eig((scale[:, None] * L) / scale[None, :])
        self.lam = lam
        self.V = W / scale[:, None]
        self.Vi = np.linalg.inv(W) * scale[None, :]
        self.cond = np.linalg.cond(W)

    def nz(self, t, z):
        y = (self.V @ z).real
        return self.Vi @ (self.g.rhs(t, y) - self.L @ y)

    def lawson(self, t, y0, length, steps):
        h, lam = length / steps, self.lam
        em = [np.exp(-c * h * lam) for c in C]
        ep = [np.exp(c * h * lam) for c in C]
        eh = np.exp(h * lam)
        z = self.Vi @ y0
        for _ in range(steps):
            k = []
            for i in range(12):
                acc = z.copy()
                for j in range(i):
                    if A[i, j] != 0.0:
                        acc += h * A[i, j] * em[j] * k[j]
                k.append(self.nz(t + C[i] * h, ep[i] * acc))
            acc = z.copy()
            for j in range(12):
                if B[j] != 0.0:
                    acc += h * B[j] * em[j] * k[j]
            z = eh * acc
            t += h
        return (self.V @ z).real, 12 * steps

    def etdrk4(self, t, y0, length, steps, contour=64):
        h = length / steps
        zl = h * self.lam
        r = np.exp(2j * np.pi * (np.arange(1, contour + 1) - 0.5) / contour)
        lr = zl[:, None] + r[None, :]
        q = h * np.mean((np.exp(lr / 2) - 1) / lr, axis=1)
        f1 = h * np.mean((-4 - lr + np.exp(lr) * (4 - 3 * lr + lr ** 2)) / lr ** 3, axis=1)
        f2 = h * np.mean((2 + lr + np.exp(lr) * (-2 + lr)) / lr ** 3, axis=1)
        f3 = h * np.mean((-4 - 3 * lr - lr ** 2 + np.exp(lr) * (4 - lr)) / lr ** 3, axis=1)
        e, e2 = np.exp(zl), np.exp(zl / 2)
        z = self.Vi @ y0
        for _ in range(steps):
            nu = self.nz(t, z)
            az = e2 * z + q * nu
            na = self.nz(t + h / 2, az)
            bz = e2 * z + q * na
            nb = self.nz(t + h / 2, bz)
            cz = e2 * az + q * (2 * nb - nu)
            nc = self.nz(t + h, cz)
            z = e * z + f1 * nu + 2 * f2 * (na + nb) + f3 * nc
            t += h
        return (self.V @ z).real, 4 * steps


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("export", help="folder of `gearvib condense`")
    p.add_argument("state", nargs="?", help="final_state.npy of a tight `gearvib simulate` run to start a second segment from")
    p.add_argument("--t0", type=float, default=0.01, help="the time that state belongs to, s")
    p.add_argument("--length", type=float, default=3e-4, help="segment length, s")
    a = p.parse_args()
    g = CondensedGearbox(a.export)
    sp = Split(g)
    m = g.m
    print(f"m = {m}; cond of the scaled eigenbasis {sp.cond:.3g}; fastest mode {abs(sp.lam).max() / 2 / math.pi:.4g} Hz")
    gd = lambda t, y: g.gd(t, y[:m], y[m:])[2]
    starts = [("from the static state, t0 = 0", 0.0, np.concatenate([g.x0, np.zeros(m)]))]
    if a.state:
        starts.append((f"from the tight run's state at t0 = {a.t0:g} s", a.t0, np.load(a.state)))
    for label, t0, y0 in starts:
        t1 = t0 + a.length
        ref = solve_ivp(g.rhs, (t0, t1), y0, method="DOP853", rtol=1e-13, atol=1e-20).y[:, -1]
        gr = gd(t1, ref)
        print(f"== {label}, {1e3 * a.length:g} ms; |GD error| of each mesh at the end, m")
        for rtol in [1e-7, 1e-8, 1e-9]:
            sol = solve_ivp(g.rhs, (t0, t1), y0, method="DOP853", rtol=rtol, atol=1e-12)
            err = np.abs(gd(t1, sol.y[:, -1]) - gr)
            print(f"  DOP853 rtol {rtol:g}: {sol.nfev:5d} RHS, mean step {1e6 * a.length / (len(sol.t) - 1):5.1f} µs, "
                  + " / ".join(f"{x:.1e}" for x in err))
        for name, method in [("Lawson-DOP853", sp.lawson), ("ETDRK4", sp.etdrk4)]:
            for h in [30e-6, 20e-6, 10e-6, 5e-6, 2.5e-6]:
                steps = int(round(a.length / h))
                y, evals = method(t0, y0, a.length, steps)
                err = np.abs(gd(t1, y) - gr)
                print(f"  {name} h {1e6 * a.length / steps:4.1f} µs: {evals:5d} N, " + " / ".join(f"{x:.1e}" for x in err))


if __name__ == "__main__":
    main()
