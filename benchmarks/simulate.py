"""Benchmark: one long simulation (300 transient + 100 kept periods) of wang2017.

gearctl's compiled step-aligned RK4 against the plain SciPy loop users write today
(``solve_ivp``, DOP853, rtol 1e-9, a NumPy right-hand side), in the same process.
Prints the time per run of each, their ratio, and the largest difference of the
stroboscopic samples (both against a cvodes run at rtol 1e-12).
Run: ``python benchmarks/simulate.py [--quick]``.
"""

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from gearctl.model.files import load_model
from gearctl.simulation import simulate


def rhs(t, z, zeta, eps, Fm, Fah, b, Om):
    x, v = z
    f = x - b if x > b else (x + b if x < -b else 0.0)
    return [v, Fm + Fah * Om**2 * np.cos(Om * t) - 2 * zeta * v - (1 + eps * np.cos(Om * t)) * f]


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="Omega = 1.2 only")
    args = ap.parse_args()
    quick = args.quick
    model = load_model("wang2017")
    omegas = [1.2] if quick else [0.8, 1.2, 2.0]
    N, M = (300, 100)
    simulate(model, transient=1, periods=1)  # build and compile once, outside the timing
    print(
        f"{'Omega':>6} {'gearctl s':>10} {'scipy s':>9} {'ratio':>7} {'err gearctl':>12} {'err scipy':>10}"
    )
    for Om in omegas:
        p = dict(model.defaults, Omega=Om)
        T = 2 * np.pi / Om
        t0 = time.perf_counter()
        g = simulate(model, {"Omega": Om}, transient=N, periods=M)
        tg = time.perf_counter() - t0
        t0 = time.perf_counter()
        s = solve_ivp(
            rhs,
            (0, (N + M) * T),
            [0, 0],
            method="DOP853",
            rtol=1e-9,
            atol=1e-12,
            args=tuple(p.values()),
            t_eval=T * np.arange(N + 1, N + M + 1),
        )
        ts = time.perf_counter() - t0
        ref = simulate(
            model, {"Omega": Om}, transient=N, periods=M, method="cvodes", rtol=1e-12, atol=1e-13
        )
        print(
            f"{Om:6.2f} {tg:10.4f} {ts:9.3f} {ts / tg:7.1f} {np.abs(g.poincare - ref.poincare).max():12.2e}"
            f" {np.abs(s.y - ref.poincare).max():10.2e}"
        )


if __name__ == "__main__":
    main()
