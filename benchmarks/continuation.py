"""Benchmark: the period-1 branch of wang2017 continued in Omega from 2.5 down to 0.5.

Prints, for shooting with 64 step-aligned RK4 steps per period (256 stage points per period, the
node count of AUTO's NTST = 60 x NCOL = 4 mesh: "mesh equivalent to 60 x 4") and with the default
256 steps, and for collocation 60 x 4: points, points per second, corrector (Newton) steps and the
time per Newton step, and the PD/LP values found; then the whole ``gearctl continue`` command as a
fresh process (process start, imports and model build included), against the 2 s floor and
AUTO-07p's 0.45 s for such a branch of the smoothed model. Also the ratio against a baseline in
the same process: the same branch by natural-parameter continuation (find_orbit at fixed Omega
values from the previous orbit) at the same number of points, which finds no folds.
Run: ``python benchmarks/continuation.py [--quick]``.
"""

import argparse
import subprocess
import sys
import time

import numpy as np

from gearctl.bifurcation import continuation
from gearctl.model.files import load_model
from gearctl.orbits import Collocation, Shooting, find_orbit


def run(model, method, label):
    continuation(
        model, "Omega", (2.5, 2.4), method=method
    )  # build/compile/load once, outside the timing
    t0 = time.perf_counter()
    b = continuation(model, "Omega", (2.5, 0.5), method=method)
    dt = time.perf_counter() - t0
    sp = ", ".join(f"{s.type} {s.value:.8f}" for s in b.special_points)
    print(
        f"{label:>28} {len(b.points):6d} {dt:7.3f} {len(b.points) / dt:8.1f} {b.newton_steps:7d} "
        f"{1e3 * dt / max(b.newton_steps, 1):8.2f}  {b.end_reason}; {sp}"
    )
    return b, dt


def natural(model, method, values):
    orbit = find_orbit(model, {"Omega": values[0]}, method=method)
    t0 = time.perf_counter()
    for om in values[1:]:
        orbit = find_orbit(model, {"Omega": om}, method=method, guess=orbit, throw=False)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--quick",
        action="store_true",
        help="only the 64-step shooting branch and its baseline (skip 256 steps and collocation)",
    )
    args = ap.parse_args()
    quick = args.quick
    model = load_model("wang2017")
    print(
        f"{'method':>28} {'points':>6} {'time s':>7} {'points/s':>8} {'Newton':>7} {'ms/step':>8}  end; special points"
    )
    b, dt = run(model, Shooting(steps_per_period=64), "shooting, 64 steps (60x4)")
    base = natural(model, Shooting(steps_per_period=64), np.linspace(2.5, 0.5, len(b.points)))
    print(
        f"natural-parameter baseline (find_orbit at {len(b.points)} fixed values): {base:.3f} s; "
        f"ratio baseline/continuation {base / dt:.2f} (and it cannot pass the folds)"
    )
    if not quick:
        run(model, Shooting(), "shooting, 256 steps")
        run(
            model.with_backlash("smooth", 200.0),
            Collocation(intervals=60, degree=4, split_at_switches=False),
            "collocation 60x4, smooth 200",
        )
    for steps in (64, 256):
        cmd = [
            sys.executable,
            "-m",
            "gearctl",
            "continue",
            "wang2017",
            "--param",
            "Omega",
            "--values",
            "2.5:0.5",
            "--steps",
            str(steps),
            "--json",
        ]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        ok = "ok" if proc.returncode == 0 else proc.stderr.strip()[-200:]
        print(
            f"whole command ({steps} steps), process start included: {wall:.2f} s "
            f"(floor 2 s: {'met' if wall < 2 else 'MISSED'}; AUTO-07p 0.45 s: ratio {wall / 0.45:.2f}) {ok}"
        )


if __name__ == "__main__":
    main()
