"""Benchmark: basins of attraction of wang2017 on a 61 x 41 grid of initial states, gearctl against Numba.

The point: Omega = 0.7, eps = 0.2, Fm = Fah = 0.1, zeta = 0.05 (b = 1), between the two folds of
the period-1 branch, where a no-impact and an impacting period-1 response coexist with a saddle
(Wang et al. 2017, eq. 3, the exact dead zone). The grid: x(0) in [-3, 3] (61 values) times
v(0) in [-3, 3] (41 values), at phase 0.

gearctl's :func:`gearctl.basins` (the batched engine on every core, per-cell convergence: a cell
stops once it recurs or comes near an attractor already catalogued; the attractors refined by
shooting) against the hand-written Numba kernel ``benchmarks/peers/numba_kernels.basins``
(the same event-split RK4 with 144 steps per period, ``prange`` over the cells, a per-cell
recurrence stop after its transient, cycles merged up to the shift, Newton on P^n), run in two
ways: the usual fixed transient (200 periods) and no transient at all (the recurrence test from
the first period: per-cell convergence as in gearctl, the fastest the kernel can be).

Accuracy is checked on every cell, not a sample: the two label arrays must be the same up to
the naming of the attractors, and the attractors' phase-0 states and multipliers are compared
with each other. Times are the median [min-max] of ``--repeat`` runs, interleaved; first calls
(gearctl's build or cache load, Numba's cache load or JIT) are excluded.
Floor (issue 17): gearctl's cells per second no slower than the peer's with the same settings
(a transient of at most 200 periods, 64 more for the recurrence); the ratio against the kernel
without a transient is printed too.
Run: ``python benchmarks/basins.py [--repeat 5]`` (needs the ``bench`` extra: Numba).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from gearctl.global_dynamics import basins
from gearctl.model.files import load_model

PEERS = Path(__file__).resolve().parent / "peers"

PARAMS = {"zeta": 0.05, "eps": 0.2, "Fm": 0.1, "Fah": 0.1, "b": 1.0, "Omega": 0.7}
XS, VS = np.linspace(-3, 3, 61), np.linspace(-3, 3, 41)


def run_gearctl(model):
    r = basins(model, PARAMS, grid=(("x", XS), ("v", VS)), workers=2)
    return r, r.elapsed_s


def run_peer(transient, periods):
    import numba_kernels as nk  # the bench extra (Numba), imported only to run

    prm = tuple(PARAMS[k] for k in ("zeta", "eps", "Fm", "Fah", "b"))
    t0 = time.perf_counter()
    r = nk.basins(
        XS, VS, PARAMS["Omega"], transient=transient, periods=periods, params=prm, parallel=True
    )
    return r, time.perf_counter() - t0


def compare(g, p):
    """Cells whose labels differ once the peer's attractors are named as gearctl's, and the attractors' gaps."""
    names, gaps = {}, []
    for a, (n, pts, M) in enumerate(zip(p["period"], p["points"], p["monodromy"])):
        best = min(
            (i for i, att in enumerate(g.attractors) if att.period == n),
            key=lambda i: min(np.abs(pts[j] - g.attractors[i].state0).max() for j in range(n)),
            default=None,
        )
        names[a] = -2 if best is None else best
        if best is not None:
            att = g.attractors[best]
            d = min(np.abs(pts[j] - att.state0).max() for j in range(n))
            mu = np.sort_complex(np.linalg.eigvals(M))
            dm = np.abs(mu - np.sort_complex(np.asarray(att.multipliers))).max()
            gaps.append((att.label, n, d, dm))
    mapped = np.vectorize(lambda a: names.get(a, -1) if a >= 0 else -1)(p["labels"])
    return int((mapped != g.labels).sum()), gaps


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    sys.path.insert(0, str(PEERS))
    model = load_model("wang2017")
    cells = XS.size * VS.size
    t0 = time.perf_counter()
    run_gearctl(model)
    print(f"first gearctl call (build or cache load + run): {time.perf_counter() - t0:.2f} s")
    t0 = time.perf_counter()
    run_peer(1, 2)
    print(f"first Numba call (cache load or JIT): {time.perf_counter() - t0:.2f} s")
    runs = {
        "gearctl basins, 2 threads": lambda: run_gearctl(model),
        "Numba, transient 200": lambda: run_peer(200, 64),
        "Numba, no transient": lambda: run_peer(0, 264),
    }
    times = {k: [] for k in runs}
    last = {}
    for _ in range(args.repeat):
        for name, fn in runs.items():
            last[name], t = fn()
            times[name].append(t)
    g = last["gearctl basins, 2 threads"]
    print(f"\n{cells} cells ({XS.size} x {VS.size}), wang2017 at {PARAMS}")
    print(
        f"{'':28} {'time s (median [min-max])':>27} {'cells/s':>9} {'periods/cell':>13} {'/ gearctl':>10}"
    )
    base = np.median(times["gearctl basins, 2 threads"])
    for name, t in times.items():
        med = np.median(t)
        per = (
            g.periods_run.mean()
            if name.startswith("gearctl")
            else last[name]["steps"] / 144 / cells
        )
        print(
            f"{name:28} {med:10.3f} [{min(t):.3f}-{max(t):.3f}] {cells / med:9.0f} {per:13.1f} "
            f"{base / med:10.2f}"
        )
    print("\ngearctl's attractors:")
    for a in g.attractors:
        mods = np.abs(np.asarray(a.multipliers)) if a.multipliers is not None else None
        print(
            f"  {a.label:6} {a.kind:9} period {a.period}  x0 {a.state0}  |mu| {mods}  fraction {a.fraction:.4f}"
        )
    worst = 0
    for name in ("Numba, transient 200", "Numba, no transient"):
        bad, gaps = compare(g, last[name])
        worst = max(worst, bad)
        print(f"{name}: {bad} of {cells} cells labelled differently")
        for label, n, d, dm in gaps:
            print(
                f"  {label}: period {n}, |x0 gearctl - Numba| {d:.1e}, |mu gearctl - Numba| {dm:.1e}"
            )
    same = np.median(times["Numba, transient 200"])
    strong = np.median(times["Numba, no transient"])
    verdict = "MET" if same >= base and worst == 0 else "MISSED"
    print(
        f"\nfloor (gearctl's cells per second no slower than the peer with the same settings, "
        f"every label the same): {verdict}; gearctl {cells / base:.0f} cells/s, Numba (transient "
        f"200) {cells / same:.0f} cells/s, ratio {same / base:.2f}"
    )
    print(
        f"against the peer stopping every cell at its first recurrence: gearctl {cells / base:.0f} "
        f"cells/s, Numba {cells / strong:.0f} cells/s, ratio {strong / base:.2f}"
    )


if __name__ == "__main__":
    main()
