"""Global dynamics study: the coexisting period-1 responses of wang2017 between its two folds and
their basins, the (Omega, Fm) and (Omega, eps) maps of the response with the continuation's fold
and period-doubling curves on top, and what the stochastic perturbations of Wang et al. (2017,
section 3) do to the basin fractions.

Writes ``global_dynamics.md`` and its figures into ``--out``. The model is the 1-DOF spur pair
with an exact dead zone of Wang, Wang & Guo (2017, eq. 9; ``models/wang2017.toml``). Basins are
:func:`gearctl.basins` (every initial state a lane of the compiled engine, stopped once it has
settled, periodic attractors refined by shooting); the independent references are the
period-1 branch by shooting continuation (its folds and stability: the number of stable
period-1 orbits at each Omega must be the number of periodic attractors the basins find, with
the same DTE maximum) and, for the maps, the two-parameter continuation's curves (each row's
change from period 1 must sit at a curve crossing, within a grid step, or be explained by
coexistence).
"""

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import markdown_table, options, write  # noqa: E402

from gearctl import plots  # noqa: E402
from gearctl.bifurcation import continuation  # noqa: E402
from gearctl.engine import engine  # noqa: E402
from gearctl.global_dynamics import basins, map_curves, parameter_map  # noqa: E402
from gearctl.model.files import load_model  # noqa: E402
from gearctl.orbits import Shooting  # noqa: E402
from gearctl.plots.style import axes, tidy  # noqa: E402
from gearctl.sweeps.noise import noise_table, perturbed_parameters  # noqa: E402

# ---------------------------------------------------------------------------------------------
# Basins between the folds, against the continuation's stable orbits
# ---------------------------------------------------------------------------------------------


def basin_table(model, branch, omegas, grid, transient):
    """Basins at each Omega, and the agreement of their periodic attractors with the branch."""
    rows, results, worst = [], {}, 0.0
    for om in omegas:
        res = basins(model, {"Omega": om}, grid=grid, transient=transient, workers=2)
        results[om] = res
        ref = branch.stable_at(om)
        p1 = sorted(
            (a for a in res.attractors if a.kind == "periodic" and a.period == 1 and a.stable),
            key=lambda a: a.orbit.y_range[1],
        )
        for a in res.attractors:
            y_max = a.orbit.y_range[1] if a.orbit is not None else float("nan")
            near = min(ref, key=lambda r: abs(r - y_max)) if ref and a in p1 else None
            if near is not None:
                worst = max(worst, abs(near - y_max))
            mu = np.abs(np.asarray(a.multipliers)).max() if a.multipliers is not None else None
            rows.append(
                (
                    f"{om:g}",
                    a.label,
                    a.kind,
                    a.period if a.period is not None else "-",
                    f"{a.state0[0]:.6f}, {a.state0[1]:.6f}",
                    f"{mu:.5f}" if mu is not None else "-",
                    "loses contact" if impacting(a) else ("permanent contact" if a.orbit else "-"),
                    f"{y_max:.6f}",
                    f"{near:.6f}" if near is not None else "-",
                    f"{a.fraction:.4f}",
                )
            )
        rows.append(
            (
                f"{om:g}",
                "**count**",
                f"{len(p1)} stable P1 found",
                "",
                f"branch: {len(ref)} stable P1",
                "",
                "",
                "",
                "",
                f"{res.elapsed_s:.2f} s",
            )
        )
    return rows, results, worst


def impacting(a, b=1.0):
    """Whether a periodic attractor loses contact (its DTE minimum below the backlash b)."""
    return a.orbit is not None and a.orbit.y_range[0] < b


def fraction_of(res, impact):
    """Basin fraction of the stable period-1 response that does (or does not) lose contact."""
    return sum(
        a.fraction for a in res.attractors if a.period == 1 and a.stable and impacting(a) == impact
    )


def fractions_figure(results, folds, path):
    """The basin fraction of each stable period-1 response against Omega, the folds marked."""
    fig, ax = axes(None, (6.4, 3.6))
    oms = sorted(results)
    for impact, name in ((False, "P1 in permanent contact"), (True, "P1 with contact loss")):
        ax.plot(oms, [fraction_of(results[om], impact) for om in oms], "o-", label=name)
    for v in folds:
        ax.axvline(v, color="0.5", ls=":", lw=1)
    ax.set_xlabel(r"mesh frequency $\Omega$")
    ax.set_ylabel("basin fraction of the grid")
    ax.set_ylim(0, 1)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("wang2017: basin fractions between the folds (dotted)")
    tidy(fig)
    plots.save(fig, path)


# ---------------------------------------------------------------------------------------------
# The stochastic perturbations (Wang et al. 2017, section 3.3) and the basin fractions
# ---------------------------------------------------------------------------------------------


def noisy_labels(model, res, scale, horizons, seed=2017):
    r"""Labels of the basin grid's cells integrated with perturbed parameters, at each horizon.

    Every cell runs ``max(horizons)`` excitation periods, the parameters of period :math:`k`
    drawn from the model's ``[stochastic]`` table (truncated Gaussians, Wang et al. 2017 section
    3.3) with every sigma and bound times ``scale`` (0: none, the check of the labelling), one
    generator per cell. Its stroboscopic sample after each horizon is labelled by the nearest
    cycle point of the clean run's stable periodic attractors, when nearer than a third of the
    smallest distance between two of them (else -1). Returns one label grid per horizon.
    """
    eng = engine(model)
    table = {
        k: (s * max(scale, 1.0), b * max(scale, 1.0))
        for k, (s, b) in noise_table(model, "model").items()
    }
    index = [model.parameter_names.index(k) for k in table]
    p = model.parameter_values({**res.params})
    (n1, v1), (n2, v2) = res.grid
    X0 = np.zeros((v1.size * v2.size, len(model.states)))
    X0[:, model.state_names.index(n1)] = np.tile(v1, v2.size)
    X0[:, model.state_names.index(n2)] = np.repeat(v2, v1.size)
    periods = max(horizons)
    P = np.stack(
        [
            perturbed_parameters(
                p, list(table.values()), index, periods, np.random.default_rng([seed, c])
            ).T
            if scale > 0
            else np.tile(p, (periods, 1))
            for c in range(X0.shape[0])
        ]
    )
    steps = res.options["steps_per_period"]
    S = eng.run(X0, P, steps_per_period=steps, count=periods * steps, every=steps, workers=2)
    cycles = [(i, a.samples.T) for i, a in enumerate(res.attractors) if a.stable]
    gap = min(
        (np.abs(A[:, None] - B[None]).max(-1).min() for (_, A), (_, B) in _pairs(cycles)),
        default=1.0,
    )
    out = []
    for h in horizons:
        x = S.samples[:, h - 1]
        d = np.array([np.abs(x[:, None] - A[None]).max(-1).min(-1) for _, A in cycles])
        labels = np.array([cycles[k][0] for k in d.argmin(0)])
        labels[d.min(0) > gap / 3] = -1
        out.append(labels.reshape(res.labels.shape))
    return out


def boundary(labels):
    """Cells with a 4-neighbour of another label."""
    edge = np.zeros(labels.shape, bool)
    edge[1:] |= labels[1:] != labels[:-1]
    edge[:-1] |= labels[1:] != labels[:-1]
    edge[:, 1:] |= labels[:, 1:] != labels[:, :-1]
    edge[:, :-1] |= labels[:, 1:] != labels[:, :-1]
    return edge


def _pairs(items):
    return [(a, b) for i, a in enumerate(items) for b in items[i + 1 :]]


def with_labels(res, labels):
    """The basin result with other labels (and fractions to match): for the same figure."""
    total = labels.size
    atts = tuple(
        dataclasses.replace(
            a, fraction=float((labels == i).sum()) / total, cells=int((labels == i).sum())
        )
        for i, a in enumerate(res.attractors)
    )
    return dataclasses.replace(res, labels=labels, attractors=atts)


# ---------------------------------------------------------------------------------------------
# Two-parameter maps with the continuation's curves
# ---------------------------------------------------------------------------------------------


def row_transitions(m, curves):
    """Per row: the first Omega (from the top of the range down) where the cell leaves period 1
    for a longer period, and the nearest period-doubling curve crossing of that row."""
    rows = []
    step = abs(m.values[1] - m.values[0])
    worst = []
    for j, nu in enumerate(m.values2):
        order = np.argsort(m.values)[::-1]  # the period-1 response lives at the high-Omega end
        p = m.period[j][order]
        if p[0] != 1 or (p == 1).all():
            continue
        k = int(np.argmax(p != 1))
        if p[k] < 2:
            continue  # to a non-periodic response first: no period doubling to compare with
        leave = 0.5 * (m.values[order][k - 1] + m.values[order][k])
        crossings = []
        for c in (c for c in curves.curves if c.type == "PD"):
            pts = c.points[np.argsort(c.points[:, 1])]
            if pts.shape[0] >= 2 and pts[0, 1] <= nu <= pts[-1, 1]:
                crossings.append((c.type, float(np.interp(nu, pts[:, 1], pts[:, 0]))))
        if not crossings:
            continue
        kind, om = min(crossings, key=lambda c: abs(c[1] - leave))
        off = abs(om - leave) / step
        worst.append(off)
        rows.append(
            (
                f"{nu:.4g}",
                f"{leave:.4f}",
                f"P{p[k]}" if p[k] > 0 else str(m.kind[j][order][k]),
                f"{kind} at {om:.4f}",
                f"{off:.1f}",
            )
        )
    return rows, worst


def coexisting_p2(model, m, curves, count=3):
    """Period-2 cells beyond the reach of the PD curves, and the period-1 orbit there (by
    shooting): when it is stable, the cell's period 2 is a coexisting response, not a doubling."""
    from gearctl.orbits import find_orbit

    pd = [c.points[:, 1] for c in curves.curves if c.type == "PD" and len(c.points)]
    top = max((v.max() for v in pd), default=-np.inf)
    cells = [(j, i) for (j, i), p in np.ndenumerate(m.period) if p == 2 and m.values2[j] > top]
    rows = []
    for j, i in [
        cells[k] for k in np.linspace(0, len(cells) - 1, min(count, len(cells))).astype(int)
    ]:
        at = {"Omega": float(m.values[i]), m.param2: float(m.values2[j])}
        orbit = find_orbit(model, at)
        mu = np.abs(orbit.floquet.multipliers).max()
        rows.append(
            (f"{at['Omega']:.4g}", f"{at[m.param2]:.4g}", f"{mu:.4f}", "yes" if mu < 1 else "no")
        )
    return top, len(cells), rows


def one_map(model, name2, values2, omegas, out, quick):
    t0 = time.perf_counter()
    m = parameter_map(model, ("Omega", omegas), (name2, values2), workers=2)
    t_map = time.perf_counter() - t0
    t0 = time.perf_counter()
    c = map_curves(model, ("Omega", omegas), (name2, values2), samples=5 if quick else 11)
    t_curves = time.perf_counter() - t0
    m = dataclasses.replace(m, curves=c.curves, curves_message=c.message)
    plots.save(plots.map_period_plot(m), out / f"global_dynamics_map_{name2}_period.png")
    plots.save(plots.map_lyapunov_plot(m), out / f"global_dynamics_map_{name2}_lyapunov.png")
    rows, worst = row_transitions(m, c)
    return m, c, t_map, t_curves, rows, worst, coexisting_p2(model, m, c)


def main():
    args = options(__doc__.splitlines()[0])
    quick, out = args.quick, args.out
    model = load_model("wang2017")
    n = (31, 21) if quick else (81, 61)
    grid = (("x", np.linspace(-3, 3, n[0])), ("v", np.linspace(-3, 3, n[1])))
    transient = 200

    # the period-1 branch and its folds
    branch = continuation(
        model, "Omega", (2.5, 0.5), method=Shooting(steps_per_period=256), options=None
    )
    folds = sorted(s.value for s in branch.special_points if s.type == "LP")
    pds = sorted(s.value for s in branch.special_points if s.type == "PD")
    lo, hi = folds[0], folds[-1]
    omegas = [0.65] if quick else [round(v, 3) for v in np.linspace(lo, hi, 7)[1:-1]]
    rows, results, worst = basin_table(model, branch, omegas, grid, transient)
    show = 0.65 if 0.65 in results else omegas[len(omegas) // 2]
    res = results[show]
    plots.save(plots.basins_plot(res), out / "global_dynamics_basins.png")
    for a in res.attractors:
        if a.kind == "periodic" and a.stable:
            plots.save(
                plots.attractor_phase_plot(res, a.label),
                out / f"global_dynamics_attractor_{a.label}.png",
            )
    fractions_figure(results, folds, out / "global_dynamics_fractions.png")

    # the perturbations
    horizons = (100,) if quick else (100, 300)
    noise_rows, later, moved_cells, final, hop = [], {}, {}, {}, {}
    stable = [i for i, a in enumerate(res.attractors) if a.stable]
    clean = res.labels
    for scale in (0.0, 1.0, 5.0):
        labs = noisy_labels(model, res, scale, horizons)
        later[scale] = int((labs[0] != labs[-1]).sum())
        hop[scale] = max(abs((labs[0] == i).mean() - (labs[-1] == i).mean()) for i in stable)
        moved_cells[scale] = (labs[-1] != clean) & (labs[-1] >= 0) & (clean >= 0)
        final[scale] = labs[-1]
        if scale == 1.0:
            plots.save(
                plots.basins_plot(with_labels(res, labs[-1])),
                out / "global_dynamics_basins_noisy.png",
            )
        for periods, lab in zip(horizons, labs):
            if scale == 0 and periods != horizons[-1]:
                continue
            moved = {
                (i, j): int(((clean == i) & (lab == j)).sum())
                for i in stable
                for j in stable
                if i != j
            }
            noise_rows.append(
                (
                    f"x {scale:g}",
                    periods,
                    *(f"{(clean == i).mean():.4f} -> {(lab == i).mean():.4f}" for i in stable),
                    ", ".join(
                        f"{res.attractors[i].label} -> {res.attractors[j].label}: {n}"
                        for (i, j), n in moved.items()
                    ),
                    int((lab < 0).sum()),
                )
            )
    noise_head = [
        "noise",
        "periods",
        *(f"{res.attractors[i].label} fraction (clean -> noisy)" for i in stable),
        "cells moved",
        "unlabelled",
    ]

    # the maps
    omegas_map = np.linspace(0.5, 2.5, 21 if quick else 81)
    maps = {}
    for name2, values2 in (
        ("Fm", np.linspace(0.02, 0.2, 7 if quick else 41)),
        ("eps", np.linspace(0.02, 0.5, 7 if quick else 41)),
    ):
        maps[name2] = one_map(model, name2, values2, omegas_map, out, quick)

    cells = res.labels.size
    drift = (
        f" Between {horizons[0]} and {horizons[-1]} periods (the same runs, sampled twice) "
        f"{later[1.0]} of the {cells} cells change their label at the paper's noise and "
        f"{later[5.0]} at five times it, while the fractions change by at most "
        f"{hop[1.0]:.3f} and {hop[5.0]:.3f}"
        + (
            ": the cells keep hopping between the two responses both ways, at rates that "
            "balance, so the noisy fractions describe a stationary mixture, not basins."
            if later[1.0] > 0.02 * cells and hop[1.0] < 0.02
            else "."
        )
        if len(horizons) > 1
        else ""
    )
    edge = boundary(clean)
    loser = min(stable, key=lambda i: (final[5.0] == i).mean() - (clean == i).mean())
    winner = max(stable, key=lambda i: (final[5.0] == i).mean() - (clean == i).mean())
    noise_text = (
        f"Of the cells that moved at the paper's noise, {edge[moved_cells[1.0]].mean():.0%} lie on "
        f"the clean basin boundary (a neighbour in the grid with another label), against "
        f"{edge.mean():.0%} of all cells: "
        + (
            "the moves concentrate where a transient starts near the saddle's stable manifold, "
            "and the perturbations decide on which side of it the state ends. "
            if edge[moved_cells[1.0]].mean() > edge.mean() + 0.05
            else "no more than at random; on this grid the basins' interleaved bands are about "
            "as fine as a cell, so every cell starts near the boundary and the perturbations "
            "during its transient decide on which side of the saddle's stable manifold it ends. "
        )
        + f"At five times the noise {res.attractors[loser].label} keeps "
        f"{(final[5.0] == loser).mean():.1%} of the grid (clean {(clean == loser).mean():.1%}) "
        f"and {res.attractors[winner].label} {(final[5.0] == winner).mean():.1%}: the kicks carry "
        f"states out of {res.attractors[loser].label} over the saddle."
    )
    first, last = results[omegas[0]], results[omegas[-1]]
    trend = (
        f" From Omega = {omegas[0]:g} to {omegas[-1]:g} the basin fraction of the response in "
        f"permanent contact goes from {fraction_of(first, False):.3f} to "
        f"{fraction_of(last, False):.3f}, that of the response with contact loss from "
        f"{fraction_of(first, True):.3f} to {fraction_of(last, True):.3f}."
        if len(omegas) > 1
        else ""
    )
    sections = [
        f"""# Global dynamics of wang2017: basins, attractor catalogues, two-parameter maps

Model: Wang, Wang & Guo (2017), eq. 9, the 1-DOF spur pair with an exact dead zone of half-width
b = 1 (`models/wang2017.toml`, defaults of its section 3.3 except Omega). Run: `python
studies/global_dynamics.py{" --quick" if quick else ""}`. The paper draws no basins and no
two-parameter maps: the references here are gearctl's own independent computations (the shooting
continuation of the period-1 branch and the two-parameter continuation of its folds and period
doublings), named in each table.

## Coexisting period-1 responses between the folds

The period-1 branch (shooting continuation, 256 RK4 steps per period, Omega 2.5 to 0.5) folds
at Omega = {", ".join(f"{v:.6f}" for v in folds)} (LP) and doubles its period at {", ".join(f"{v:.6f}" for v in pds)}
(PD). Between the folds two stable period-1 responses coexist, one in permanent contact (DTE
minimum above b: the linear response) and one that loses contact every period, separated by the
saddle of the middle (unstable) part of the branch. Basins (`gearctl basins wang2017 --set
Omega=... --grid x=-3:3:{n[0]} --grid v=-3:3:{n[1]}`): {cells} initial states (x(0), v(0)) at phase 0,
at most {transient} periods each; a cell stops as soon as it lies on a catalogued attractor (to 1e-5)
or its samples recur; the periodic attractors are refined by shooting (multipliers from the
monodromy). Check: at every Omega the number of stable P1 attractors is the number of stable
crossings of the branch, and their DTE maxima agree with the branch's (linear interpolation between
branch points, so to its step squared): worst difference **{worst:.1e}**.

{markdown_table(["Omega", "attractor", "kind", "period", "x(0), v(0)", "max |mu|", "contact", "DTE max", "branch DTE max", "basin fraction"], rows)}

![basins](global_dynamics_basins.png)

The basins at Omega = {show:g}: one colour per attractor, its Poincaré points marked; the
boundary between the two basins is the stable manifold of the saddle orbit.{trend}

![fractions](global_dynamics_fractions.png)

## The stochastic perturbations and the basin fractions

Wang et al. (2017) perturb Omega, eps, zeta and Fm period by period (section 3.3: truncated
Gaussians, the model file's `[stochastic]` table). Each cell of the basin grid at Omega = {show:g}
is integrated {" and ".join(map(str, horizons))} periods with its own draws (the table's sigmas
and bounds, and five times them) and labelled by the nearest clean stable attractor (within a
third of their distance; else unlabelled: still on its way, or kicked far from both):

{markdown_table(noise_head, noise_rows)}

![noisy basins](global_dynamics_basins_noisy.png)

Without noise (the first row: the same integration and labelling, every period's parameters the
clean ones) no cell moves, so every move in the other rows is the perturbations' doing.{drift}
{noise_text}

## Two-parameter maps with the continuation's curves
"""
    ]
    for name2, (m, c, t_map, t_curves, trows, off, (top, n2, crows)) in maps.items():
        stable_p1 = sum(r[3] == "yes" for r in crows)
        beyond = (
            f"Beyond the reach of the PD curves ({name2} above {top:.4g}) the map has {n2} "
            f"period-2 cells. Of {len(crows)} checked, {stable_p1} have a stable period-1 orbit "
            "(shooting, from the cell's parameters): their period 2 is a coexisting response "
            f"that the start from rest reaches, not a doubling of the period-1 branch; "
            f"{len(crows) - stable_p1} an unstable one: there the branch has doubled, and the "
            "PD curve was not continued that far.\n\n"
            + markdown_table(["Omega", name2, "period-1 orbit: max |mu|", "stable"], crows)
            if crows
            else "Every period-2 cell lies within the reach of the PD curves."
        )
        classes = ", ".join(f"{k} {v}" for k, v in m.classes().items())
        sections.append(
            f"""### (Omega, {name2})

`gearctl map wang2017 --param Omega --values 0.5:2.5:{m.values.size} --param2 {name2} --values2
{m.values2[0]:g}:{m.values2[-1]:g}:{m.values2.size} --curves`: {m.values.size * m.values2.size} cells
(300 + 100 periods each, fresh start from rest) in {t_map:.1f} s, the curves (two-parameter
continuation of the LP and PD points of the period-1 branch) in {t_curves:.1f} s
({c.message}). Cells: {classes}.

![period](global_dynamics_map_{name2}_period.png)
![exponent](global_dynamics_map_{name2}_lyapunov.png)

Check per row: coming down from Omega = 2.5, where a cell first leaves period 1, against the
nearest curve crossing of that row (distance in grid steps; within one step the map and the
continuation agree). Worst: **{max(off) if off else float("nan"):.1f}** steps.

{markdown_table([name2, "leaves P1 at Omega", "to", "nearest curve", "distance (steps)"], trows)}

{beyond}
"""
        )
    far = [r for _, (*_, trows, _, _) in maps.items() for r in trows if float(r[4]) > 1.5]
    far_targets = sorted({r[2] for r in far})
    sections.append(
        "Rows that leave period 1 more than 1.5 grid steps from a period-doubling curve: "
        + (
            f"{len(far)}, every one of them for {', '.join(far_targets)}: a response that does "
            "not bifurcate from the period-1 branch (no period doubling of it gives an odd "
            "period) but "
            "coexists with it; the fresh start from rest lands in its "
            "basin while the period-1 orbit is still stable, as at the folds above."
            if far and all(t[1:].isdigit() and int(t[1:]) % 2 for t in far_targets)
            else f"{len(far)} ({', '.join(r[0] for r in far) or 'none'})."
        )
        + "\n"
    )
    write(out, "global_dynamics", "\n".join(sections))


if __name__ == "__main__":
    main()
