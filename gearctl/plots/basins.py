"""Figures of the basins of attraction (:class:`~gearctl.global_dynamics.BasinResult`): the
label of every cell as a colour over the two grid states, one fixed qualitative colour per
attractor (light grey where a cell settled on nothing), each attractor's Poincaré points
:math:`x(kT)` marked on top; and the phase portrait of one attractor in the plane of the two
grid states."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from gearctl.plots.style import axes, tidy

_COLOURS = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#bcbd22",
    "#17becf",
)
"""The attractors' colours in their order (tab10 without its grey), repeated past nine."""

DIVERGENT = "#111111"
"""Colour of the divergent cells."""

UNSETTLED = "#e6e6e6"
"""Colour of the cells that settled on nothing (label -1)."""


def attractor_colour(result, index: int) -> str:
    """The colour of attractor ``index`` of ``result`` (the same in every basin figure).

    Parameters
    ----------
    result : BasinResult
        The basins.
    index : int
        Index into ``result.attractors``; -1 for the cells that settled on nothing.

    Returns
    -------
    str
        A hex colour: :data:`UNSETTLED` for -1, :data:`DIVERGENT` for the divergent entry,
        else the ``index``-th of :data:`_COLOURS` (cycled).
    """
    if index < 0:
        return UNSETTLED
    if result.attractors[index].kind == "divergent":
        return DIVERGENT
    return _COLOURS[index % len(_COLOURS)]


def _describe(a) -> str:
    """``period n`` (``, unstable``) or the kind of an attractor."""
    if a.kind == "periodic":
        note = ", not refined" if a.multipliers is None else ""
        return f"period {a.period}" + (", unstable" if a.stable is False else note)
    if a.kind == "long-period":
        return f"no period up to {a.period}" if a.period else "long-period"
    return a.kind


def _plane(result) -> tuple[int, int]:
    """Indices of the two grid states among the result's states."""
    names = list(result.states) or [result.grid[0][0], result.grid[1][0]]
    return names.index(result.grid[0][0]), names.index(result.grid[1][0])


def _points(ax: Axes, a, i: int, j: int, colour: str, label: str | None = None) -> bool:
    """Mark the Poincaré points of attractor ``a`` in the plane of states ``i``, ``j``."""
    pts = np.asarray(a.samples, float)
    if pts.ndim != 2 or not pts.shape[1] or not np.isfinite(pts[[i, j]]).any():
        return False
    if a.kind == "periodic":
        style = {"marker": "o", "ms": 7, "mfc": colour, "mec": "k", "mew": 1.2}
    else:
        style = {"marker": ".", "ms": 3, "mfc": "k", "mec": "k"}
    ax.plot(pts[i], pts[j], ls="none", zorder=4, label=label, **style)
    return True


def _limits(ax: Axes, result, i: int, j: int) -> None:
    """The grid's extent (half a cell beyond its end values), widened to show every Poincaré
    point of the attractors that lies outside it."""
    spans = []
    for (_, v), row in zip(result.grid, (i, j)):
        v = np.asarray(v, float)
        half = np.ptp(v) / (2 * (v.size - 1))
        pts = [np.asarray(a.samples, float)[row] for a in result.attractors if a.samples.size]
        pts = np.concatenate(pts) if pts else np.empty(0)
        pts = pts[np.isfinite(pts)]
        lo, hi = v.min() - half, v.max() + half
        if pts.size and (pts.min() < lo or pts.max() > hi):
            margin = 0.05 * (max(hi, pts.max()) - min(lo, pts.min()))
            lo, hi = min(lo, pts.min() - margin), max(hi, pts.max() + margin)
        spans.append((lo, hi))
    ax.set_xlim(*spans[0])
    ax.set_ylim(*spans[1])


def basins_plot(result, ax: Axes | None = None) -> Figure:
    """The basins of attraction: each cell coloured by the attractor it settles on.

    Parameters
    ----------
    result : BasinResult
        The basins; columns of ``labels`` over the first grid state (horizontal axis), rows
        over the second (vertical axis).
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into: one colour per attractor (:func:`attractor_colour`), the
        attractors' Poincaré points :math:`x(kT)` marked (circles for periodic ones, dots for
        the others; the axes widened beyond the grid to show those outside it), a legend with
        each label, its period or kind and its basin fraction.
    """
    fig, ax = axes(ax, (8, 5))
    (n1, v1), (n2, v2) = result.grid
    v1, v2 = np.asarray(v1, float), np.asarray(v2, float)
    labels = np.asarray(result.labels, int)
    colours = [attractor_colour(result, k) for k in range(-1, len(result.attractors))]
    ax.pcolormesh(
        v1,
        v2,
        labels + 1,
        shading="nearest",
        cmap=ListedColormap(colours),
        vmin=-0.5,
        vmax=len(colours) - 0.5,
        rasterized=True,
    )
    i, j = _plane(result)
    marked = False
    for k, a in enumerate(result.attractors):
        marked |= _points(ax, a, i, j, colours[k + 1])
    _limits(ax, result, i, j)
    handles = [
        Patch(
            facecolor=colours[k + 1],
            edgecolor="0.3",
            label=f"{a.label}: {_describe(a)} ({a.fraction:.0%})",
        )
        for k, a in enumerate(result.attractors)
    ]
    unsettled = float(np.mean(labels < 0)) if labels.size else 0.0
    if unsettled:
        handles.append(
            Patch(
                facecolor=UNSETTLED, edgecolor="0.3", label=f"settled on nothing ({unsettled:.0%})"
            )
        )
    if marked:
        handles.append(
            Line2D([], [], ls="none", marker="o", mfc="w", mec="k", label="Poincare points x(kT)")
        )
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    ax.set_xlabel(f"{n1} at t = 0")
    ax.set_ylabel(f"{n2} at t = 0")
    ax.set_title(
        f"{result.model}: basins of attraction ({v1.size} x {v2.size} initial states)",
        fontsize=10,
    )
    return tidy(fig)


def attractor_phase_plot(result, label: str, ax: Axes | None = None) -> Figure:
    r"""The phase portrait of one attractor of a basin result, in the plane of the grid states.

    Parameters
    ----------
    result : BasinResult
        The basins.
    label : str
        The attractor's label (e.g. ``"P1-a"``).
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into: a periodic attractor's shooting orbit over its period
        :math:`nT` (dashed when unstable; absent when read back from a file), its Poincaré
        points :math:`x(kT)` marked; the title gives the kind, the period and the moduli
        :math:`|\mu|` of the Floquet multipliers, or the largest Lyapunov exponent.

    Raises
    ------
    InputError
        When ``result`` has no attractor ``label``.
    """
    from gearctl.errors import InputError

    found = [k for k, a in enumerate(result.attractors) if a.label == label]
    if not found:
        known = ", ".join(a.label for a in result.attractors) or "none"
        raise InputError(f"label: no attractor {label!r} (attractors: {known})")
    k = found[0]
    a = result.attractors[k]
    colour = attractor_colour(result, k)
    fig, ax = axes(ax, (5.5, 4.4))
    i, j = _plane(result)
    if a.orbit is not None:
        x = np.asarray(a.orbit.x, float)
        style = "-" if a.stable is not False else "--"
        ax.plot(x[i], x[j], style, lw=1.6, color=colour, label=f"orbit over {a.period}T")
    _points(ax, a, i, j, colour, label="Poincare points x(kT)")
    ax.set_xlabel(result.grid[0][0])
    ax.set_ylabel(result.grid[1][0])
    if a.multipliers is not None and len(a.multipliers):
        moduli = np.sort(np.abs(np.asarray(a.multipliers)))[::-1][:4]
        detail = "|mu| = " + ", ".join(f"{m:.4g}" for m in moduli)
    elif a.lyapunov is not None:
        detail = f"largest Lyapunov exponent {a.lyapunov:.3g}"
    else:
        detail = a.message if a.message != "ok" else ""
    head = f"{result.model}: {a.label}, {_describe(a)}, {a.fraction:.0%} of the cells"
    ax.set_title(head + (f"\n{detail}" if detail else ""), fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=7)
    return tidy(fig)
