"""Figures of a parameter sweep (:class:`~gearctl.sweeps.SweepResult`): the brute-force
bifurcation diagram (the DTE at t = kT against the parameter), the RMS or Lyapunov curve and
Poincare maps at chosen values."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearctl.plots.style import BRANCH_STYLE, axes, axes_grid, state_names, tidy


def sweep_branches(result) -> list[tuple[list, str, str]]:
    """The points of a sweep per direction and initial state, with their colour and label.

    Parameters
    ----------
    result : SweepResult
        The sweep.

    Returns
    -------
    list of tuple
        ``(points, colour, label)`` per branch. A fresh-start sweep starts every value from
        its initial state, so its directions are one and the same branch: one per initial
        state, labelled by it.
    """
    out = []
    starts = sorted({q.start for q in result.points})
    if result.options.get("start") == "fresh":
        for s in starts:
            pts = result.branch(result.points[0].direction, s)
            if pts:
                out.append((pts, f"C{s % 10}", f"fresh start from x0 #{s}"))
        return out
    for s in starts:
        for d in ("up", "down"):
            pts = result.branch(d, s)
            if pts:
                colour, label = BRANCH_STYLE[d]
                if len(starts) > 1:
                    colour, label = f"C{(2 * s + (d == 'down')) % 10}", f"{label}, x0 #{s}"
                out.append((pts, colour, label))
    return out


def dte_scatter(ax: Axes, points: list, **style) -> None:
    """Draw the DTE samples at t = kT of sweep points against their parameter value.

    Parameters
    ----------
    ax : Axes
        The axes.
    points : list of SweepPoint
        The points.
    **style
        Passed to :meth:`matplotlib.axes.Axes.plot`.
    """
    xs = np.concatenate([np.full(q.dte.size, q.value) for q in points])
    ax.plot(xs, np.concatenate([q.dte for q in points]), ".", **style)


def bifurcation_plot(result, ylabel: str = "DTE at t = kT", ax: Axes | None = None) -> Figure:
    """Stroboscopic DTE samples of every kept period against the swept parameter.

    A legend tells the branches apart (directions, initial states) when there are several.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    ylabel : str
        Label of the vertical axis.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (7, 4))
    branches = sweep_branches(result)
    for pts, colour, label in branches:
        size = float(np.clip(400 / max(len(pts), 1), 1.2, 3.0))  # dots for a dense sweep
        dte_scatter(ax, pts, ms=size, mew=0, color=colour, alpha=0.8)
        ax.plot([], [], ".", color=colour, label=label)
    ax.set_xlabel(result.param)
    ax.set_ylabel(ylabel)
    ax.set_title(
        f"{result.model}: bifurcation diagram ({result.options['periods']} kept periods per value)"
    )
    if len(branches) > 1:  # one branch: nothing to tell apart
        ax.legend(loc="best", fontsize=8, markerscale=3)
    return tidy(fig)


_CURVES = {
    "rms": ("RMS of the DTE", "frequency response"),
    "lyapunov": ("largest Lyapunov exponent", "largest Lyapunov exponent (above zero: chaos)"),
}


def sweep_curve_plot(result, quantity: str = "rms", ax: Axes | None = None) -> Figure:
    """The RMS of the DTE or the largest Lyapunov exponent against the parameter, per branch.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    quantity : {"rms", "lyapunov"}
        The quantity drawn.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    ylabel, title = _CURVES[quantity]
    fig, ax = axes(ax, (7, 3.5))
    branches = sweep_branches(result)
    for pts, colour, label in branches:
        values = [getattr(q, quantity) for q in pts]
        ax.plot([q.value for q in pts], values, ".-", ms=3, lw=0.8, color=colour, label=label)
    if quantity == "lyapunov":
        ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel(result.param)
    ax.set_ylabel(ylabel)
    ax.set_title(f"{result.model}: {title}")
    if len(branches) > 1:
        ax.legend(loc="best", fontsize=8)
    return tidy(fig)


def sweep_poincare_plot(
    result, values: Sequence[float], direction: str | None = None, ax: Sequence[Axes] | None = None
) -> Figure:
    """Poincare maps (first two states at t = kT) of the sweep points nearest to ``values``.

    Parameters
    ----------
    result : SweepResult
        The sweep.
    values : sequence of float
        Parameter values; one panel each.
    direction : {"up", "down"}, optional
        The branch (default: the first point's direction); initial state 0.
    ax : sequence of Axes, optional
        One axes per value; else a new figure with a grid of at most three columns.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    values = list(values)
    cols = min(3, len(values))
    rows = -(-len(values) // cols)
    fig, grid = axes_grid(ax, rows, cols, (3.4 * cols, 3 * rows))
    for a in grid[len(values) :]:
        a.set_visible(False)
    d = direction or result.points[0].direction
    pts = [q for q in result.points if q.direction == d and q.start == 0]
    names = state_names(result)
    for a, v in zip(grid, values):
        q = min(pts, key=lambda q: abs(q.value - v))
        a.plot(q.poincare[0], q.poincare[1], ".", ms=3, color="C3")
        a.set_title(
            f"{result.param} = {q.value:.4g}: {f'period {q.multiple}' if q.multiple else q.kind}",
            fontsize=9,
        )
        a.set_xlabel(names[0])
        a.set_ylabel(names[1])
    tidy(fig)  # before the layout: it may change the tick labels
    if ax is None:
        fig.tight_layout()
    return fig
