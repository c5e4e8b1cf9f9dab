"""Benchmark: a 400 x 400 stability chart of zajicek2017 (Omega x kappa, zeta = 0.03).

gearctl's PGF method (borders from one eigenvalue problem of the system matrix per kind and
frequency, classification by determinant signs) against a Floquet grid of the same resolution
(the monodromy of the compiled step-aligned RK4 period map, 256 steps per period, at every one
of the 400 x 400 points, unstable where max |multiplier| > 1; borders at the midpoints of the
grid brackets), in the same process.

The Floquet grid costs ~4 s per column on this machine, so by default it is timed on every
20th column (20 of the 400) and its time scaled by 20 (each column is the same work); ``--full``
runs all 400 columns. Border accuracy is measured on those columns against reference borders
(PGF with N = 60, which agrees with Floquet bisection to 1e-9, tests/test_linear.py).
Run: ``python benchmarks/stability.py [--quick] [--full]``.
"""

import argparse
import time

import numpy as np

from gearctl import linear
from gearctl.model.files import load_model


def floquet_grid(model, base, omegas, kappas, steps):
    """The baseline: multipliers at every grid point; unstable flags and bracket-midpoint borders."""
    unstable = np.zeros((kappas.size, omegas.size), bool)
    borders = {}
    iO, iK = model.parameter_names.index("Omega"), model.parameter_names.index("kappa")
    for c, Om in enumerate(omegas):
        P = np.repeat(base[None, :], kappas.size, axis=0)
        P[:, iO], P[:, iK] = Om, kappas
        rho = np.abs(np.linalg.eigvals(linear.monodromy(model, P, steps))).max(axis=1)
        unstable[:, c] = rho > 1 + 1e-6
        jumps = np.nonzero(unstable[:-1, c] != unstable[1:, c])[0]
        borders[Om] = 0.5 * (kappas[jumps] + kappas[jumps + 1])
    return unstable, borders


def border_error(found, reference, lo, hi):
    """Largest distance from a reference border (inside the range) to the nearest found one, and back."""
    ref = np.array([r for r in reference if lo < r < hi])
    found = np.asarray(found, float)
    if not ref.size and not found.size:
        return 0.0
    if not ref.size or not found.size:
        return np.inf
    dist = np.abs(ref[:, None] - found[None, :])
    return max(dist.min(axis=1).max(), dist.min(axis=0).max())


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--quick", action="store_true", help="a 100 x 100 chart, every 10th Floquet column"
    )
    ap.add_argument(
        "--full", action="store_true", help="time every Floquet column (about 23 minutes)"
    )
    args = ap.parse_args()
    quick, full = args.quick, args.full
    n = 100 if quick else 400
    every = 1 if full else (10 if quick else 20)
    model = load_model("zajicek2017")
    o = {"zeta": 0.03}
    base = model.parameter_values(o)
    omegas, kappas = np.linspace(0.3, 2.5, n), np.linspace(0.0, 3.0, n)
    sub = omegas[::every]
    linear.stability_chart(model, "Omega", sub[:2], "kappa", kappas, o)  # build and compile once
    floquet_grid(model, base, sub[:1], kappas, 256)

    print(f"zajicek2017, zeta = 0.03: {n} x {n} chart, Omega in [0.3, 2.5], kappa in [0, 3]")
    print(f"{'method':>34} {'time s':>9} {'ratio':>7} {'border err':>11} {'flags differ':>13}")
    t0 = time.perf_counter()
    fl_unstable, fl_borders = floquet_grid(model, base, sub, kappas, 256)
    t_floquet = (time.perf_counter() - t0) * every
    ref = linear.stability_chart(model, "Omega", sub, "kappa", kappas, o, harmonics=60)
    spacing = kappas[1] - kappas[0]
    err_fl = max(border_error(fl_borders[v], ref.borders_at(v), kappas[0], kappas[-1]) for v in sub)
    label = "Floquet grid, RK4 256 steps" + ("" if full else f" (x{every})")
    print(f"{label:>34} {t_floquet:9.2f} {1.0:7.1f} {err_fl:11.2e} {'-':>13}")
    for N in (20, 40):
        t0 = time.perf_counter()
        chart = linear.stability_chart(model, "Omega", omegas, "kappa", kappas, o, harmonics=N)
        t_pgf = time.perf_counter() - t0
        cols = np.arange(0, n, every)
        err = max(
            border_error(chart.borders_at(v), ref.borders_at(v), kappas[0], kappas[-1]) for v in sub
        )
        differ = int((chart.unstable[:, cols] != fl_unstable).sum())
        print(
            f"{f'PGF eigenvalues, N = {N}':>34} {t_pgf:9.2f} {t_floquet / t_pgf:7.1f} {err:11.2e} "
            f"{differ:>6} of {fl_unstable.size}"
        )
    print(
        f"grid spacing of kappa: {spacing:.2e} (a grid locates a border to half of it); the PGF borders are "
        "exact up to the truncation, at every frequency.\nflags differ: grid points classified differently "
        "from the Floquet grid on the timed columns (points within the Floquet tolerance of a border)."
    )


if __name__ == "__main__":
    main()
