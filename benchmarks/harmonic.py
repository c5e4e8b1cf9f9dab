"""Benchmark: wang2017's period-1 branch (Omega 2.5 down to 0.5) by harmonic balance against shooting.

In one run:

1. the reference: shooting continuation at 1024 event-split RK4 steps per period (its special
   points are exact to ~1e-9: PD 1.92195, 1.32461, LP 0.57677, 0.75000);
2. the smallest number of harmonics H whose HB branch matches every special point of the
   reference to ``--tol`` (default 1e-4), found by trying H = 2, 3, 4, 6, 8, ... in turn;
   (the multipliers, so the PD test functions, from the engine's monodromy of the HB orbit, the
   default; the same search with Hill's multipliers, ``monodromy="hill"``, is printed beside it);
3. that HB branch timed against shooting continuation of the same branch, at its default 256
   steps per period and at the fewest steps per period (of 16, 24, 32, 48, 64, ...) that also match
   the reference to ``--tol`` (equal accuracy); each the median of ``--repeat`` runs, the methods
   interleaved, first calls (compilation, cache load) excluded; printed: both times, the ratio
   shooting/HB (above 1: HB faster) and every special point's value and error;
4. when HB is the slower one (the floor of issue 16: no slower than shooting at equal accuracy),
   a profile of the HB branch: where the time goes.

Run: ``PYTHONPATH=. python benchmarks/harmonic.py [--tol 1e-4] [--repeat 3] [--profile]``.
"""

import argparse
import cProfile
import io
import pstats
import time

import numpy as np

from gearctl.bifurcation import continuation
from gearctl.model.files import load_model
from gearctl.orbits import HarmonicBalance, Shooting

BOUNDS = (2.5, 0.5)
HARMONICS = (2, 3, 4, 6, 8, 10, 12, 16, 20, 24, 32, 40, 48, 64, 80, 96, 128)
STEPS = (16, 24, 32, 48, 64, 96, 128, 192, 256)


def errors(branch, reference):
    """Per reference special point: the matched point (same type, nearest value) and its |error|."""
    out = []
    for r in reference.special_points:
        same = [s for s in branch.special_points if s.type == r.type]
        s = min(same, key=lambda s: abs(s.value - r.value)) if same else None
        out.append((r, s, abs(s.value - r.value) if s is not None else float("inf")))
    return out


def matches(branch, reference, tol):
    """Whether every special point of ``reference`` has a partner in ``branch`` within ``tol``
    (and the branch has no extra special points)."""
    e = errors(branch, reference)
    return len(branch.special_points) == len(reference.special_points) and all(
        err < tol for _, _, err in e
    )


def branch(model, method):
    """The benchmarked call: the whole branch."""
    return continuation(model, "Omega", BOUNDS, method=method)


def smallest(model, reference, tol, make, grid):
    """The first setting of ``grid`` whose branch matches the reference to ``tol``: (setting, branch, seconds spent)."""
    t0 = time.perf_counter()
    for n in grid:
        b = branch(model, make(n))
        if matches(b, reference, tol):
            return n, b, time.perf_counter() - t0
    return None, None, time.perf_counter() - t0


def timed(model, runs, repeat):
    """Median and range of each ``(name, method)`` of ``runs``, the calls interleaved; first calls excluded."""
    for _, m in runs:
        continuation(model, "Omega", (2.5, 2.4), method=m)  # compile / load once, untimed
    times = {name: [] for name, _ in runs}
    last = {}
    for _ in range(repeat):
        for name, m in runs:
            t0 = time.perf_counter()
            last[name] = branch(model, m)
            times[name].append(time.perf_counter() - t0)
    return {name: (np.median(t), min(t), max(t), last[name]) for name, t in times.items()}


def profile(model, method, lines=18):
    """The top ``lines`` functions of one HB branch by cumulative and by internal time (cProfile)."""
    pr = cProfile.Profile()
    pr.enable()
    branch(model, method)
    pr.disable()
    s = io.StringIO()
    st = pstats.Stats(pr, stream=s)
    total = max(st.total_tt, 1e-12)
    shares = {}
    for (path, _, func), (_, _, _, cum, _) in st.stats.items():
        for label, (end, name) in SHARES.items():
            if path.endswith(end) and func == name:
                shares[label] = max(shares.get(label, 0.0), cum)
    s.write(
        "where the time goes (cumulative, of "
        f"{total:.2f} s): "
        + ", ".join(f"{lb} {100 * shares[lb] / total:.0f} %" for lb in SHARES if lb in shares)
        + "\n"
    )
    st.sort_stats("cumulative").print_stats(lines)
    st.sort_stats("tottime").print_stats(lines)
    return s.getvalue()


SHARES = {
    "corrector Newton (residuals, AFT Jacobians, bordered solves)": (
        "bifurcation/problem.py",
        "correct",
    ),
    "AFT residuals": ("orbits/harmonic.py", "residual"),
    "AFT Jacobians": ("orbits/harmonic.py", "jacobian"),
    "compiled field on the grid": ("engine/codegen.py", "__call__"),
    "multipliers by the engine's monodromy": ("orbits/harmonic.py", "engine_sensitivities"),
    "special-point detection and location": ("bifurcation/detection.py", "_detect"),
}
"""The profile's summary: label -> (file suffix, function) whose cumulative time is reported."""


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--tol", type=float, default=1e-4, help="accuracy of the special points (default 1e-4)"
    )
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per method (default 3)")
    ap.add_argument(
        "--profile", action="store_true", help="profile the HB branch even when it is the faster"
    )
    args = ap.parse_args()
    if args.tol <= 0 or args.repeat < 1:
        ap.error("--tol must be positive and --repeat at least 1")
    model = load_model("wang2017")

    t0 = time.perf_counter()
    ref = branch(model, Shooting(steps_per_period=1024))
    print(
        f"reference: shooting, 1024 steps per period, {len(ref.points)} points, "
        f"{time.perf_counter() - t0:.2f} s: "
        + ", ".join(f"{s.type} {s.value:.8f}" for s in ref.special_points)
    )

    H, hb_branch, t_search = smallest(
        model, ref, args.tol, lambda h: HarmonicBalance(harmonics=h, monodromy="engine"), HARMONICS
    )
    if H is None:
        print(f"no H up to {HARMONICS[-1]} matches every special point to {args.tol:g}")
        return 1
    print(
        f"smallest H with every special point within {args.tol:g} (multipliers from the engine's "
        f"monodromy of the HB orbit, the default): H = {H} (search {t_search:.1f} s)"
    )
    hill_grid = tuple(h for h in HARMONICS if h <= 2 * H)
    H_hill, _, t_hill = smallest(
        model, ref, args.tol, lambda h: HarmonicBalance(harmonics=h, monodromy="hill"), hill_grid
    )
    print(
        'with Hill\'s multipliers (monodromy="hill"): '
        + (f"H = {H_hill}" if H_hill else f"no H up to {hill_grid[-1]}")
        + f" (search {t_hill:.1f} s; Hill's method converges slowly on the exact dead zone: "
        "its Jacobian jumps at the contacts)"
    )
    N, _, _ = smallest(model, ref, args.tol, lambda n: Shooting(steps_per_period=n), STEPS)
    print(
        f"fewest shooting steps per period within {args.tol:g}: "
        + (f"{N}" if N else f"none up to {STEPS[-1]}")
    )

    best = HarmonicBalance(harmonics=H, monodromy="engine")
    runs = [(f"HB, H = {H}", best), ("shooting, 256 steps", Shooting())]
    if N and N != 256:
        runs.append((f"shooting, {N} steps", Shooting(steps_per_period=N)))
    res = timed(model, runs, args.repeat)
    print()
    print(
        f"{'method':>22} {'points':>6} {'Newton':>6} {'ms/step':>7} "
        f"{'time s (median [min-max])':>28} {'time / HB':>12}"
    )
    t_hb = res[runs[0][0]][0]
    for name, _ in runs:
        med, lo, hi, b = res[name]
        print(
            f"{name:>22} {len(b.points):6d} {b.newton_steps:6d} "
            f"{1e3 * med / max(b.newton_steps, 1):7.2f} "
            f"{f'{med:.3f} [{lo:.3f}-{hi:.3f}]':>28} {med / t_hb:12.2f}"
        )
    print()
    print("special points (all), against the 1024-step reference:")
    print(f"{'method':>22} {'type':>4} {'reference':>14} {'value':>14} {'error':>9}")
    for name, _ in runs:
        for r, s, err in errors(res[name][3], ref):
            v = f"{s.value:.10f}" if s is not None else "missing"
            print(f"{name:>22} {r.type:>4} {r.value:14.10f} {v:>14} {err:9.1e}")
    slowest_shooting = [res[name][0] for name, _ in runs[1:]]
    equal = res[runs[-1][0]][0] if len(runs) > 2 else res[runs[1][0]][0]
    print()
    print(
        f"floor (HB at {args.tol:g} no slower than shooting at the same accuracy): "
        + ("met" if t_hb <= equal else "MISSED")
        + f"; HB {t_hb:.3f} s, shooting at equal accuracy {equal:.3f} s (ratio {equal / t_hb:.2f}), "
        f"shooting at 256 steps {slowest_shooting[0]:.3f} s (ratio {slowest_shooting[0] / t_hb:.2f})"
    )
    if args.profile or t_hb > equal:
        print()
        print(f"profile of the HB branch (H = {H}), by cumulative and by internal time:")
        print(profile(model, best))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
