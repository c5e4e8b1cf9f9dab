"""Figures of continuation results (:mod:`gearctl.bifurcation`): branches with their special
points (LP: multiplier +1, PD: -1, NS: a complex pair on the unit circle), the multipliers
along a branch, and the two-parameter curves of special points."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearctl.plots.style import axes, axes_grid, decade_ticks, place_labels, tidy
from gearctl.plots.sweeps import dte_scatter, sweep_branches


def _stability_runs(points):
    """Consecutive runs of equal stability, each sharing its first point with the previous run."""
    runs, start = [], 0
    for i in range(1, len(points) + 1):
        if i == len(points) or points[i].stable != points[start].stable:
            runs.append((points[start].stable, points[max(start - 1, 0) : i]))
            start = i
    return runs


def _draw_branch(ax, br, colour, label=None):
    for stable, pts in _stability_runs(br.points):
        v = [q.value for q in pts]
        P = np.array([q.dte for q in pts])
        style, lw = ("-", 1.4) if stable else ("--", 1.0)
        for k in range(P.shape[1]):
            ax.plot(v, P[:, k], style, color=colour, lw=lw)
        ax.plot(v, [q.y_max for q in pts], style, color=colour, lw=0.5, alpha=0.6)
    ax.plot(
        [],
        [],
        "-",
        color=colour,
        label=label or f"period {br.multiple}T (solid stable, dashed unstable)",
    )
    marks = {"PD": "o", "LP": "s"}
    labels = []
    for s in br.special_points:
        y = s.dte[0]
        ax.plot(s.value, y, marks.get(s.type, "^"), ms=6, mfc="w", color="k")
        labels.append(((s.value, y), f"{s.type} {s.value:.5g}"))
    return labels


def branch_plot(
    branches: Sequence,
    sweep=None,
    title: str | None = None,
    ax: Axes | None = None,
    labels: Sequence[str] | None = None,
) -> Figure:
    """Continued branches (solid where stable, dashed where unstable), special points labelled.

    Each branch is drawn by its DTE samples at t = kT (one curve per k: what a brute-force
    bifurcation diagram shows) and, thinner, by the DTE maximum.

    Parameters
    ----------
    branches : sequence of Branch
        The branches, in one parameter.
    sweep : SweepResult, optional
        A brute-force sweep whose stroboscopic samples are drawn underneath in grey.
    title : str, optional
        The title (default: model and parameter).
    ax : Axes, optional
        Draw into these axes; else a new figure is made.
    labels : sequence of str, optional
        The legend entry of each branch (default: its period, solid stable, dashed unstable).

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (7.5, 4.5))
    if sweep is not None:
        for pts, _, _ in sweep_branches(sweep):
            dte_scatter(ax, pts, ms=1.5, color="0.6", alpha=0.7, zorder=0)
        ax.plot([], [], ".", color="0.55", label="brute-force sweep (t = kT)")
    marks = []
    for j, br in enumerate(branches):
        names = labels[j] if labels is not None and j < len(labels) else None
        marks += _draw_branch(ax, br, f"C{j % 10}", names)
    first = branches[0]
    ax.set_xlabel(first.param)
    ax.set_ylabel("DTE at t = kT (thin: max of the DTE)")
    ax.set_title(title or f"{first.model}: continuation in {first.param}", fontsize=10)
    ax.legend(loc="best", fontsize=7)
    tidy(fig)
    place_labels(ax, [a for a, _ in marks], [t for _, t in marks])  # none overlapping
    return fig


def branch_multipliers_plot(branch, ax: Sequence[Axes] | None = None) -> Figure:
    """Moduli of the Floquet multipliers along a branch, and the real ones against +1 and -1.

    Parameters
    ----------
    branch : Branch
        The branch.
    ax : sequence of two Axes, optional
        Axes for the moduli and for the real multipliers; else a new figure.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, (a1, a2) = axes_grid(ax, 2, 1, (7, 5), sharex=True)
    v = np.array([q.value for q in branch.points])
    mu = np.array([q.multipliers for q in branch.points])
    for k in range(mu.shape[1]):
        a1.plot(v, np.abs(mu[:, k]), ".", ms=2.5, label=f"|mu_{k + 1}|")
        real = np.where(np.abs(mu[:, k].imag) < 1e-9, mu[:, k].real, np.nan)
        a2.plot(v, real, ".", ms=2.5, label=f"mu_{k + 1} (real)")
    a1.axhline(1, color="k", lw=0.7)
    a2.axhline(1, color="k", lw=0.7)
    a2.axhline(-1, color="k", lw=0.7)
    for s in branch.special_points:
        for a in (a1, a2):
            a.axvline(s.value, color="0.6", lw=0.6, ls=":")
    a1.set_ylabel("|mu|")
    a1.set_yscale("log")
    decade_ticks(a1, np.abs(mu))
    a2.set_ylabel("real multipliers")
    a2.set_ylim(-3, 3)
    a2.set_xlabel(branch.param)
    a1.set_title(
        f"{branch.model}: Floquet multipliers along the period-{branch.multiple}T branch",
        fontsize=10,
    )
    a1.legend(fontsize=7, loc="upper right")
    tidy(fig)
    place_labels(
        a1, [(s.value, 1.0) for s in branch.special_points], [s.type for s in branch.special_points]
    )
    return fig


_CURVE_STYLE = {
    "LP": ("C3", "s-", "fold (LP)"),
    "PD": ("C0", "o-", "period doubling (PD)"),
    "NS": ("C2", "^-", "Neimark-Sacker (NS)"),
}


def draw_curves(ax: Axes, curves, lw: float = 1.2, halo: bool = False) -> set[str]:
    """Draw two-parameter curves of special points (one legend entry per type).

    Parameters
    ----------
    ax : Axes
        Where to draw.
    curves : sequence of Curve
        Each with ``type`` and ``points`` (rows of the two parameters).
    lw : float
        Line width.
    halo : bool
        Underlay each curve with a wider white line (to stand out on a colour map).

    Returns
    -------
    set of str
        The curve types drawn.
    """
    seen = set()
    for c in curves:
        colour, mark, label = _CURVE_STYLE.get(c.type, ("k", ".-", c.type))
        pts = np.asarray(c.points, float).reshape(-1, 2)
        if halo:
            ax.plot(pts[:, 0], pts[:, 1], mark, color="white", ms=5, lw=3.0, zorder=3)
        ax.plot(
            pts[:, 0],
            pts[:, 1],
            mark,
            color=colour,
            ms=3,
            lw=lw,
            label=None if c.type in seen else label,
            **({"zorder": 4} if halo else {}),
        )
        seen.add(c.type)
    return seen


def two_parameter_plot(curves, ax: Axes | None = None) -> Figure:
    """Fold (LP) and period-doubling (PD) curves in the plane of the two parameters.

    Parameters
    ----------
    curves : Curves
        The result of :func:`gearctl.bifurcation.two_parameter`.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (6.5, 4.5))
    seen = draw_curves(ax, curves.curves)
    ax.set_xlabel(curves.param)
    ax.set_ylabel(curves.param2)
    ax.set_title("two-parameter curves of special points", fontsize=10)
    if seen:  # no special point found: no legend to draw
        ax.legend(fontsize=8)
    return tidy(fig)
