"""Build ``wang2017_omega_sweep.npz``: the event-aware DOP853 reference of the 201-value Omega sweep.

Omega = linspace(0.5, 2.5, 201), wang2017 defaults otherwise, every value from rest,
300 transient + 100 kept periods; stores the stroboscopic samples of both states, the
detected period of each value (-1: none up to 32 at 1e-6) and the settings. Then checks the
reference against itself: every value again at ten times tighter tolerances, a few also at ten
times looser ones; the differences (up to a shift of the n-cycle: at Omega = 1.64-1.77 the
transient is chaotic) are stored and printed (the largest over the periodic values, and where).
Run: ``python tests/reference/make_wang2017_omega_sweep.py [--processes 2] [--check-only]`` (about 17 min
on 2 cores; ``--check-only`` keeps the stored samples and redoes only the check, 10 min).
"""

import argparse
import time
from pathlib import Path

import numpy as np

from wang2017_reference import ATOL, DEFAULTS, RTOL, cycle_distance, detect_period, reference_sweep

OUT = Path(__file__).with_name("wang2017_omega_sweep.npz")
TRANSIENT, PERIODS, MAX_PERIOD, PERIOD_TOL = 300, 100, 32, 1e-6
CHECK_VALUES = (0.6, 1.2, 1.45, 1.73, 2.0, 2.5)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--processes", type=int, default=2)
    ap.add_argument("--check-only", action="store_true", help="keep the stored samples, redo the tolerance check")
    args = ap.parse_args()
    values = np.linspace(0.5, 2.5, 201)
    if args.check_only:
        samples = np.load(OUT)["samples"]
    else:
        t0 = time.perf_counter()
        samples = reference_sweep(values, TRANSIENT, PERIODS, processes=args.processes)
        elapsed = time.perf_counter() - t0
        print(f"reference sweep: {elapsed:.1f} s on {args.processes} processes ({elapsed / len(values):.2f} s per"
              f" value and process share)")
    period = np.array([detect_period(s, MAX_PERIOD, PERIOD_TOL) or -1 for s in samples])
    print(f"periodic values: {(period > 0).sum()} of {len(values)}")
    index = [int(np.argmin(abs(values - v))) for v in CHECK_VALUES]
    tight = reference_sweep(values, TRANSIENT, PERIODS, RTOL / 10, ATOL / 10, processes=args.processes)
    loose = reference_sweep(values[index], TRANSIENT, PERIODS, RTOL * 10, ATOL * 10, processes=args.processes)
    d_tight = np.array([cycle_distance(a, b, max(n, 1)) for a, b, n in zip(tight, samples, period)])
    d_loose = np.array([cycle_distance(a, samples[i], max(period[i], 1)) for a, i in zip(loose, index)])
    print(f"{'Omega':>6} {'period':>6} {'|rtol 1e-13 - 1e-12|':>21} {'|rtol 1e-11 - 1e-12|':>21}")
    for i, b in zip(index, d_loose):
        print(f"{values[i]:6.2f} {period[i]:6d} {d_tight[i]:21.2e} {b:21.2e}")
    periodic = np.flatnonzero(period > 0)
    worst = periodic[np.argmax(d_tight[periodic])]
    print(f"rtol 1e-13 against 1e-12 on all {len(periodic)} periodic values: largest {d_tight[worst]:.2e} at Omega ="
          f" {values[worst]:.2f}, median {np.median(d_tight[periodic]):.1e}, above 1e-10 at Omega = "
          + " ".join(f"{values[i]:.2f}" for i in periodic if d_tight[i] > 1e-10))
    np.savez_compressed(
        OUT, values=values, samples=samples, period=period, transient=TRANSIENT, periods=PERIODS,
        rtol=RTOL, atol=ATOL, method="solve_ivp DOP853, one call per smooth piece (terminal events on x = +-b)",
        max_period=MAX_PERIOD, period_tol=PERIOD_TOL, x0=np.zeros(2),
        param_names=np.array(list(DEFAULTS)), param_values=np.array(list(DEFAULTS.values())),
        check_tight=d_tight, check_loose_values=values[index], check_loose=d_loose)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
