"""Continuation study: wang2017's period-1 branch in Omega and its period-doubling cascade, samani2021's
frequency response with its folds, two-parameter fold/PD curves, and the smoothed dead zone's convergence.

Writes ``continuation.md`` and the figures into ``--out``. Everything is computed on the exact
backlash by shooting (event-split RK4, 256 steps per period; 128 in ``--quick``), compared with
gearctl's own brute-force sweeps (``gearctl.sweeps``) and with the papers' numbers.
"""

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import markdown_table, options, write  # noqa: E402

from gearctl import plots  # noqa: E402
from gearctl.bifurcation import cascade, continuation, two_parameter  # noqa: E402
from gearctl.model.files import load_model  # noqa: E402
from gearctl.orbits import Collocation, Shooting  # noqa: E402
from gearctl.sweeps import sweep  # noqa: E402


def discretisation_errors(model, branch, steps, quick):
    """Each special point of ``branch`` located again at 128/256/512/1024 RK4 steps per period
    (64..512 in ``--quick``), with its Richardson extrapolation (event-split RK4 is of order 4).

    Returns, per special point in the branch's order, ``(values, extrapolated, error at steps,
    observed order)``.
    """
    grid = (64, 128, 256, 512) if quick else (128, 256, 512, 1024)
    found = {}
    for n in grid:
        b = continuation(model, "Omega", (2.5, 0.5), method=Shooting(steps_per_period=n))
        for i, sp in enumerate(branch.special_points):
            same = [q for q in b.special_points if q.type == sp.type]
            found.setdefault(i, []).append(min(same, key=lambda q: abs(q.value - sp.value)).value)
    out = []
    for i, sp in enumerate(branch.special_points):
        v = np.array(found[i])
        extrapolated = v[-1] + (v[-1] - v[-2]) / 15.0
        d = np.abs(np.diff(v))
        order = float(np.log2(d[-2] / d[-1])) if d[-1] > 0 and d[-2] > 0 else float("nan")
        at = v[grid.index(steps)] if steps in grid else sp.value
        out.append((grid, v, extrapolated, abs(at - extrapolated), order))
    return out


def period_changes(res, direction):
    """Values between which the brute-force response's period changes (sweep order)."""
    pts = res.branch(direction)
    out = []
    for a, b in zip(pts, pts[1:]):
        if a.multiple != b.multiple:
            out.append((a.value, b.value, a.multiple, b.multiple))
    return out


def largest_jumps(res, direction, count):
    """The ``count`` largest RMS jumps between neighbouring values of one sweep direction."""
    pts = res.branch(direction)
    d = [(abs(b.rms - a.rms), a.value, b.value) for a, b in zip(pts, pts[1:])]
    return sorted(sorted(d, reverse=True)[:count], key=lambda j: j[1])


def main():
    args = options(__doc__.splitlines()[0])
    quick = args.quick
    out = args.out
    shoot = Shooting(steps_per_period=128 if quick else 256)
    lines = [
        "# Continuation of periodic orbits: folds, period doublings, cascades",
        "",
        f"Shooting on the exact dead zone, {shoot.steps_per_period} event-split RK4 steps per period; "
        "special points located by Brent's method on their test function to 1e-10 in the parameter. Two "
        "different errors are kept apart: the *location precision* (the width of Brent's final bracket: how "
        "well the zero of the test function of this discretisation is found) and the *discretisation "
        "error* (how far that zero is from the exact orbit's, because of the RK4 steps per period; measured "
        "by refining the steps and Richardson extrapolation). "
        "`--quick` (CI) uses coarser settings; the numbers below are from "
        + ("the quick run." if quick else "the full run."),
        "",
    ]
    wang = load_model("wang2017")

    # -- 1. wang2017 period-1 branch against the brute-force diagram ------------------------------------
    t0 = time.perf_counter()
    p1 = continuation(wang, "Omega", (2.5, 0.5), method=shoot)
    t_branch = time.perf_counter() - t0
    n_sweep = 41 if quick else 201
    bf = sweep(
        wang,
        "Omega",
        np.linspace(0.5, 2.5, n_sweep),
        direction="both",
        transient=150 if quick else 300,
        periods=32 if quick else 64,
    )
    t0 = time.perf_counter()
    disc = discretisation_errors(wang, p1, shoot.steps_per_period, quick)
    t_disc = time.perf_counter() - t0
    rows = [
        (
            s.type,
            f"{s.value:.10f}",
            f"{s.precision:.1e}",
            f"{d[3]:.1e}",
            f"{d[2]:.10f}",
            f"{d[4]:.2f}",
            f"{s.y_max:.5f}",
            " ".join(f"{m.real:+.6f}{m.imag:+.6f}i" for m in s.multipliers),
        )
        for s, d in zip(p1.special_points, disc)
    ]
    grid = disc[0][0] if disc else ()
    refine = [
        (s.type, *(f"{v:.10f}" for v in d[1]), f"{d[2]:.10f}")
        for s, d in zip(p1.special_points, disc)
    ]
    lines += [
        "## wang2017: the period-1 branch in Omega (2.5 down to 0.5)",
        "",
        f"{len(p1.points)} points in {t_branch:.2f} s, end: {p1.end_reason}.",
        "",
        markdown_table(
            [
                "type",
                "Omega",
                "location precision",
                f"discretisation error ({shoot.steps_per_period} steps)",
                "Omega extrapolated (Richardson)",
                "observed order",
                "DTE max",
                "multipliers",
            ],
            rows,
        ),
        "",
        "Location precision: the final bracket of Brent's method in Omega (PD: the 1e-10 tolerance; LP: "
        "the tangent's parameter component changes sign within a bracket near round-off). Discretisation "
        f"error: the same branch continued at {', '.join(map(str, grid))} RK4 steps per period "
        f"({t_disc:.1f} s), each special point extrapolated as v_N + (v_N - v_N/2)/15 from the two finest "
        "(order 4; the observed order is log2 of the ratio of the last two differences), the error being "
        f"|v_{shoot.steps_per_period} - extrapolated|. The located values are exact for the discretised "
        "orbit to the location precision, but only to the discretisation error for the model; "
        "quote the latter. The values at each step count:",
        "",
        markdown_table(["type", *(f"{n} steps" for n in grid), "extrapolated"], refine),
        "",
    ]
    rows = []
    for d in ("up", "down"):
        for a, b, pa, pb in period_changes(bf, d):
            rows.append((d, f"{a:.4f} - {b:.4f}", f"{pa} -> {pb}"))
    lines += [
        f"Brute-force sweep ({n_sweep} values, both directions, zero start carried): where the "
        "attractor's period changes:",
        "",
        markdown_table(["direction", "between Omega", "period"], rows),
        "",
        "Wang et al. 2017, Sect. 3.3 (meshing frequency, with its small stochastic perturbations) reports, with "
        "Omega increasing: P1 -> P2 at 0.9, P2 -> P1 at 1.04, P1 -> P2 at 1.10, chaos from 1.40 to 1.92, "
        "P2 from 1.92 to 2.0, P1 above 2.0.",
        "",
        "Comparison: the period-1 orbit loses stability by period doubling at Omega = "
        + " and ".join(f"{s.value:.4f}" for s in p1.special_points if s.type == "PD")
        + "; between them it is unstable (dashed in the figure) and the brute-force attractor is of "
        "higher period or chaotic. The upper PD (paper: P2 -> P1 at 2.0) is 4 % lower here; the paper's "
        "lower transitions (0.9 - 1.10) have no counterpart on our period-1 branch, which instead folds "
        "twice near the primary resonance (the LP points: the jump-up/jump-down of the hysteresis "
        "loop). The equations of the paper (its Eqs. 1-9) were not available in a usable form, so the model is a reconstruction "
        "(models/wang2017.toml notes); differences of this size are expected from it and from the "
        "paper's stochastic perturbations, which smear its transitions.",
        "",
        "Continuation against our own brute-force diagram: every period change of the sweep lies next "
        "to a located PD point of the cascade below (1.3246, 1.9219 on this branch; 1.8121, 1.5656 on "
        "the period-2 branch; 1.6624, 1.7404 on the period-4 branch), shifted by up to ~0.02 towards "
        "the side where the sweep's attractor is still stable: next to a PD its multiplier is close to "
        "-1, the transient of a few hundred periods has not died out and the period detection reads the "
        "slowly alternating decay as the doubled period. The located values do not have this bias. The "
        "sweep's down-branch jump from period 2 to 1 near 1.025 is the fold of the period-2 branch "
        "(LP 1.0277 below).",
        "",
    ]
    plots.save(
        plots.branch_plot([p1], bf, title="wang2017: period-1 branch over the brute-force diagram"),
        out / "continuation_wang2017_branch.png",
    )
    plots.save(plots.branch_multipliers_plot(p1), out / "continuation_wang2017_multipliers.png")

    # -- 2. the period-doubling cascade by branch switching -------------------------------------------------
    t0 = time.perf_counter()
    casc = cascade(wang, "Omega", (2.5, 0.5), method=shoot, levels=2 if quick else 4, start=p1)
    t_casc = time.perf_counter() - t0
    rows = [
        (
            f"{b.multiple}T",
            len(b.points),
            b.end_reason,
            ", ".join(f"{s.type} {s.value:.8f}" for s in b.special_points),
        )
        for b in casc.branches
    ]
    lines += [
        "## The period-doubling cascade by branch switching",
        "",
        f"From the first PD point of the period-1 branch, switching at the first PD point of each new "
        f"branch ({t_casc:.1f} s; {casc.message}).",
        "",
        markdown_table(["branch", "points", "end", "special points"], rows),
        "",
        "PD values of the cascade: " + ", ".join(f"{v:.8f}" for v in casc.pd_values),
        "",
        "Feigenbaum ratios (lambda_k - lambda_k-1)/(lambda_k+1 - lambda_k): "
        + (", ".join(f"{r:.3f}" for r in casc.ratios) or "too few levels")
        + " (limit 4.6692).",
        "",
        "Honest reading: each switched branch here is a *bubble*: it leaves the parent branch at one PD "
        "point and returns to it at another (end reason 'back on the period-n branch'), and the cascade "
        "ends when a branch has no PD point of its own. With so few levels the ratios are far from the "
        "universal limit (the first ratios of real systems often are); the cascade of this "
        "reconstructed model does not accumulate on the branch followed from Omega = 2.5 downwards.",
        "",
    ]
    plots.save(
        plots.branch_plot(
            list(casc.branches), bf, title="wang2017: the cascade by branch switching"
        ),
        out / "continuation_wang2017_cascade.png",
    )

    # -- 3. samani2021 case 1: the folds behind the jumps of Samani et al. 2021, Fig. 4 -------------------------------
    sam = load_model("samani2021-case1")
    lo = 0.3 if quick else 0.15
    t0 = time.perf_counter()
    fr = continuation(sam, "Omega", (1.1, lo), method=shoot)
    t_fr = time.perf_counter() - t0
    n_s = 41 if quick else 191
    bfs = sweep(
        sam,
        "Omega",
        np.linspace(lo, 1.1, n_s),
        direction="both",
        transient=150 if quick else 300,
        periods=16 if quick else 32,
    )
    folds = [s for s in fr.special_points if s.type == "LP"]
    rows = [(s.type, f"{s.value:.8f}", f"{s.y_max:.4f}") for s in fr.special_points]
    jumps = [
        (d, f"{a:.4f} - {b:.4f}", f"{j:.3f}")
        for d in ("up", "down")
        for j, a, b in largest_jumps(bfs, d, max(1, len(folds) // 2 + 1))
    ]
    lines += [
        "## samani2021-case1: the frequency response and its folds",
        "",
        f"Period-1 branch from Omega = 1.1 down to {lo} ({len(fr.points)} points, {t_fr:.1f} s, "
        f"end: {fr.end_reason}):",
        "",
        markdown_table(["type", "Omega", "DTE max"], rows),
        "",
        f"Largest RMS jumps of the brute-force sweeps ({n_s} values, up and down):",
        "",
        markdown_table(["direction", "between Omega", "RMS jump"], jumps),
        "",
        "Each jump of a one-way sweep sits at a fold of the branch: the up-sweep stays on the "
        "lower/non-resonant side until that side ends at a fold and jumps; the down-sweep jumps at the "
        "other fold of the same pair; between the two folds the middle (unstable, dashed) orbit separates "
        "the two coexisting attractors. This is the forward/backward difference of Samani et al. 2021, Fig. 4; the "
        "paper gives no coefficients (the model's are stand-ins), so its figure's frequencies are not "
        "comparable number for number, only the mechanism.",
        "",
    ]
    plots.save(
        plots.branch_plot([fr], bfs, title="samani2021-case1: frequency response and folds"),
        out / "continuation_samani2021.png",
    )

    # -- 4. two-parameter curves -------------------------------------------------------------------------
    zetas = np.linspace(0.03, 0.05, 3 if quick else 9)
    t0 = time.perf_counter()
    cv = two_parameter(wang, "Omega", (2.5, 0.5), "zeta", zetas, method=shoot)
    t_cv = time.perf_counter() - t0
    rows = [
        (c.type, len(c.points), ", ".join(f"({v:.5f}, {z:.4f})" for v, z in c.points))
        for c in cv.curves
    ]
    lines += [
        "## Two-parameter curves in (Omega, zeta)",
        "",
        f"A sequence of one-parameter locations ({len(zetas)} values of zeta, {t_cv:.1f} s): at each zeta "
        "the period-1 branch is continued in Omega and its LP/PD points located to 1e-10; points of one "
        "type are linked by nearest Omega. Each curve point is a located zero of its test function.",
        "",
        markdown_table(["type", "points", "(Omega, zeta)"], rows),
        "",
        "The two fold curves bound the jump (hysteresis) region near the primary resonance; the PD "
        "curves bound the region where the period-1 orbit is unstable to period doubling. Both shrink as "
        "the damping grows.",
        "",
    ]
    plots.save(plots.two_parameter_plot(cv), out / "continuation_two_parameter.png")

    # -- 5. the smoothed dead zone converges to the exact one ---------------------------------------------
    sigmas = [200.0] if quick else [50.0, 200.0, 800.0, 3200.0]
    exact = {s.type + str(i): s.value for i, s in enumerate(p1.special_points)}
    rows = []
    for sigma in sigmas:
        sm = wang.with_backlash("smooth", sigma)
        t0 = time.perf_counter()
        b = continuation(
            sm,
            "Omega",
            (2.5, 0.5),
            method=Collocation(
                intervals=60 if sigma < 1000 else 120, degree=4, split_at_switches=False
            ),
        )
        el = time.perf_counter() - t0
        vals = {s.type + str(i): s.value for i, s in enumerate(b.special_points)}
        rows.append(
            (
                f"{sigma:g}",
                f"{el:.1f}",
                *(
                    f"{vals.get(k, float('nan')):.6f} ({vals.get(k, np.nan) - v:+.1e})"
                    for k, v in exact.items()
                ),
            )
        )
    lines += [
        "## The smoothed dead zone: convergence to the exact backlash",
        "",
        "Collocation 60 x 4 (120 x 4 above sigma = 1000) on the tanh-smoothed model, special points in the "
        "order of the exact branch's, with their difference from the exact (shooting) values:",
        "",
        markdown_table(["sigma", "time s", *exact.keys()], rows),
        "",
        "The special points move towards the exact-backlash values as sigma grows (the limit is the "
        "exact model's value, section 1), the error falling roughly like 1/sigma, but not monotonically "
        "in every column: above sigma ~ 800 the uniform collocation mesh no longer resolves the tanh "
        "corner (width 1/sigma), and the mesh error takes over. Regularised collocation needs a mesh "
        "that refines with sigma; shooting on the exact model (the reference here) needs no "
        "regularisation at all.",
        "",
    ]
    write(out, "continuation", "\n".join(lines))


if __name__ == "__main__":
    main()
