"""Benchmark: a 201-value Omega sweep of wang2017 (0.5 to 2.5, 300 transient + 100 kept periods per value).

gearctl's sweep (compiled step-aligned RK4 period maps, tangent maps for the Lyapunov
exponents, mapped across values on every core) against the plain loop users write today:
``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-9, a NumPy right-hand side) on a subset of
the same values, in the same process. Both start every value from the zero state.
Prints the time per value of each and their ratio, and the largest difference of the
stroboscopic samples on the periodic values (gearctl against SciPy, and both against
cvodes at rtol 1e-12).
Run: ``python benchmarks/sweep.py [--quick]``.
"""

import argparse
import os
import time

import numpy as np
from scipy.integrate import solve_ivp
from simulate import rhs  # the same hand-written NumPy right-hand side as benchmarks/simulate.py

from gearctl.model.files import load_model
from gearctl.simulation import simulate
from gearctl.sweeps import sweep


def distance(a, b, period):
    """Largest difference of two sample sequences of a period-n response, up to a shift of the n-cycle
    (which point of the cycle the transient reaches at t = (N+1)T is itself sensitive near bifurcations)."""
    return min(
        np.abs(np.roll(a, j, axis=1)[:, period:] - b[:, period:]).max() for j in range(period)
    )


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--quick", action="store_true", help="SciPy on every 40th value, gearctl on every core only"
    )
    args = ap.parse_args()
    quick = args.quick
    model = load_model("wang2017")
    N, M = 300, 100
    values = np.linspace(0.5, 2.5, 201)
    subset = values[::40] if quick else values[::20]
    t0 = time.perf_counter()
    sweep(model, "Omega", [1.0], start="fresh", transient=1, periods=2)  # build and compile once
    print(
        f"build + compile (first use; cached on disk afterwards): {time.perf_counter() - t0:.2f} s"
    )
    runs = {}
    for label, kw in [
        ("gearctl, every core", {}),
        ("gearctl, 1 thread", {"workers": 1}),
        ("gearctl, 128 steps", {"steps_per_period": 128}),
    ]:
        if quick and label != "gearctl, every core":
            continue
        res = sweep(model, "Omega", values, start="fresh", transient=N, periods=M, **kw)
        runs[label] = res
        print(
            f"{label:22s}: {res.elapsed_s:7.3f} s for {len(values)} values = {res.elapsed_s / len(values) * 1e3:7.3f}"
            f" ms per value"
        )
    res = runs["gearctl, every core"]
    per_value = res.elapsed_s / len(values)
    t0 = time.perf_counter()
    scipy_samples = []
    for Om in subset:
        p = dict(model.defaults, Omega=Om)
        T = 2 * np.pi / Om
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
        scipy_samples.append(s.y)
    scipy_per_value = (time.perf_counter() - t0) / len(subset)
    print(
        f"{'scipy DOP853 rtol 1e-9':22s}: {scipy_per_value * len(subset):7.3f} s for {len(subset)} values = "
        f"{scipy_per_value * 1e3:7.1f} ms per value (2 cores on this machine: {os.cpu_count()})"
    )
    print(
        f"ratio per value (scipy / gearctl, every core): {scipy_per_value / per_value:.0f}x"
        + (
            ""
            if quick
            else f";  1 thread: {scipy_per_value / (runs['gearctl, 1 thread'].elapsed_s / len(values)):.0f}x"
        )
    )
    print(
        f"{'Omega':>6} {'period':>6} {'|gearctl - scipy|':>18} {'|gearctl - cvodes|':>19} {'|scipy - cvodes|':>17}"
    )
    worst = [0.0, 0.0, 0.0]
    for Om, ys in zip(subset, scipy_samples):
        q = min(res.points, key=lambda q: abs(q.value - Om))
        if q.multiple is None:
            print(f"{Om:6.2f} {'-':>6}  (not periodic: samples not compared, kind {q.kind})")
            continue
        ref = simulate(
            model, {"Omega": Om}, transient=N, periods=M, method="cvodes", rtol=1e-12, atol=1e-13
        ).poincare
        n = q.multiple
        d, dc, sc = distance(q.poincare, ys, n), distance(q.poincare, ref, n), distance(ys, ref, n)
        worst = [max(w, e) for w, e in zip(worst, (d, dc, sc))]
        print(f"{Om:6.2f} {n:6d} {d:18.2e} {dc:19.2e} {sc:17.2e}")
    print(
        f"largest difference on the periodic values (floor 1e-6): gearctl vs scipy {worst[0]:.2e}, "
        f"gearctl vs cvodes {worst[1]:.2e}, scipy vs cvodes {worst[2]:.2e}"
    )


if __name__ == "__main__":
    main()
