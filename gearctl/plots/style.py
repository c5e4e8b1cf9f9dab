"""The shared look of gearctl's figures, new figures without pyplot, and :func:`save`.

Figures are built with :class:`matplotlib.figure.Figure` directly: no pyplot state is
created and the user's matplotlib backend is never switched.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import (
    LogFormatterSciNotation,
    LogLocator,
    NullFormatter,
    NullLocator,
    ScalarFormatter,
)

BRANCH_STYLE = {"up": ("C0", "forward (up)"), "down": ("C3", "backward (down)")}
"""Colour and label of the forward and backward branches of a sweep."""

DPI = 120
"""Resolution of the PNG files written by :func:`save`."""


def figure(figsize: tuple[float, float] = (7, 4), **kwargs: Any) -> Figure:
    """A new figure detached from pyplot.

    Parameters
    ----------
    figsize : tuple of float
        Width and height in inches.
    **kwargs
        Passed to :class:`matplotlib.figure.Figure`.

    Returns
    -------
    Figure
        The empty figure.
    """
    return Figure(figsize=figsize, **kwargs)


def axes(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    """The figure and axes to draw into: ``ax`` and its figure, else a new figure's axes.

    Parameters
    ----------
    ax : Axes or None
        Axes given by the caller.
    figsize : tuple of float
        Size of the new figure when ``ax`` is None.

    Returns
    -------
    tuple
        ``(figure, axes)``.
    """
    if ax is not None:
        return ax.get_figure(), ax
    fig = figure(figsize)
    return fig, fig.add_subplot()


def axes_grid(
    ax: Sequence[Axes] | None, rows: int, cols: int, figsize: tuple[float, float], **kwargs: Any
) -> tuple[Figure, list[Axes]]:
    """The figure and ``rows * cols`` axes to draw into: the given ones, else a new grid.

    Parameters
    ----------
    ax : sequence of Axes or None
        Axes given by the caller (at least ``rows * cols`` of them).
    rows, cols : int
        Shape of the new grid.
    figsize : tuple of float
        Size of the new figure when ``ax`` is None.
    **kwargs
        Passed to :meth:`matplotlib.figure.Figure.subplots` (``sharex``, ``gridspec_kw`` ...).

    Returns
    -------
    tuple
        ``(figure, list of axes)`` in row-major order.
    """
    if ax is not None:
        given = list(ax)
        if len(given) < rows * cols:
            raise ValueError(f"ax: {rows * cols} axes needed, got {len(given)}")
        return given[0].get_figure(), given[: rows * cols]
    fig = figure(figsize)
    grid = fig.subplots(rows, cols, squeeze=False, **kwargs)
    return fig, list(grid.flat)


def state_names(result: Any) -> list[str]:
    """The names of a result's first two states (``x``, ``v`` when it has none).

    Parameters
    ----------
    result : Result
        A result with a ``states`` attribute.

    Returns
    -------
    list of str
        The state names.
    """
    return list(getattr(result, "states", None) or []) or ["x", "v"]


TINY_RELATIVE_SPAN = 1e-3
"""A linear axis narrower than this times its centre value is widened (see :func:`tidy`)."""

WIDENED_RELATIVE_SPAN = 0.1
"""The span of a widened axis relative to its centre value (see :func:`tidy`)."""


def _widen(lo: float, hi: float) -> tuple[float, float] | None:
    """Limits ``WIDENED_RELATIVE_SPAN`` times the centre wide when ``lo, hi`` are too close, else None."""
    centre = 0.5 * (lo + hi)
    if not np.isfinite(centre) or hi - lo >= TINY_RELATIVE_SPAN * abs(centre):
        return None
    half = 0.5 * WIDENED_RELATIVE_SPAN * abs(centre)
    return centre - half, centre + half


def tidy(fig: Figure) -> Figure:
    """Plain tick labels on every linear axis of ``fig``: no offset, no tiny ranges.

    Matplotlib writes ticks of a nearly constant quantity relative to an offset ("1e-14 +
    2.0528e-2" over the axis), which reads as a value. Here each linear axis gets a
    :class:`~matplotlib.ticker.ScalarFormatter` with ``useOffset=False``, and an axis whose
    range is narrower than ``TINY_RELATIVE_SPAN`` times its centre value (the samples of a
    period-1 orbit, equal to rounding) is widened to ``WIDENED_RELATIVE_SPAN`` times it around
    its centre, so its labels need a few digits only and the samples show as the one point
    they are.

    Parameters
    ----------
    fig : Figure
        The figure, after its data are drawn.

    Returns
    -------
    Figure
        ``fig``.
    """
    for ax in fig.axes:
        for axis, get, set_ in (
            (ax.xaxis, ax.get_xlim, ax.set_xlim),
            (ax.yaxis, ax.get_ylim, ax.set_ylim),
        ):
            if axis.get_scale() != "linear" or not isinstance(
                axis.get_major_formatter(), ScalarFormatter
            ):
                continue
            axis.set_major_formatter(ScalarFormatter(useOffset=False))
            lo, hi = sorted(get())
            wider = _widen(lo, hi)
            if wider is not None:
                set_(*wider)
    return fig


def decade_ticks(ax: Axes, values: Any, max_labels: int = 6) -> None:
    """A clean logarithmic vertical axis: labels at whole decades only, at most ``max_labels``.

    The limits are rounded out to whole decades (at least one decade) so at least two
    labelled ticks show; minor ticks carry no label.

    Parameters
    ----------
    ax : Axes
        Axes with a logarithmic vertical scale.
    values : array_like
        The positive values drawn (for the limits).
    max_labels : int
        The most labelled decades (every k-th decade is labelled when there are more).
    """
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v) & (v > 0)]
    if v.size:
        lo, hi = np.floor(np.log10(v.min())), np.ceil(np.log10(v.max()))
        if hi <= lo:
            hi = lo + 1
        ax.set_ylim(10.0**lo, 10.0**hi)
    ax.yaxis.set_major_locator(LogLocator(base=10, numticks=max_labels))
    ax.yaxis.set_major_formatter(LogFormatterSciNotation(labelOnlyBase=True))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_minor_formatter(NullFormatter())


_RINGS = (6, 13, 22, 32, 44)
"""Distances (points) of the candidate label positions from their anchor, nearest first."""

_DIRECTIONS = ((1, 1), (1, -1), (-1, 1), (-1, -1), (0, 1), (0, -1), (1, 0), (-1, 0))
"""Directions of the candidate label positions: the four diagonals, then up/down/right/left."""


def place_labels(
    ax: Axes, anchors: Sequence[tuple[float, float]], labels: Sequence[str], fontsize: float = 7
) -> list:
    """Annotate points with labels placed so that no two labels overlap (nor cover a point).

    A greedy search: each label, in the order given, takes the first candidate position
    (rings of :data:`_RINGS` points around its anchor, eight directions each) whose text box
    inside the axes meets no label placed before it and no anchor. Labels beyond the nearest
    ring get a thin leader line to their point. Call it after the axes' limits are final.

    Parameters
    ----------
    ax : Axes
        The axes (its figure gives the renderer).
    anchors : sequence of (float, float)
        The annotated points, in data coordinates.
    labels : sequence of str
        One text per point.
    fontsize : float
        Size of the labels.

    Returns
    -------
    list of Annotation
        The labels drawn.
    """
    fig = ax.get_figure(root=True)
    renderer = fig._get_renderer()
    frame = ax.get_window_extent(renderer)
    scale = fig.dpi / 72.0
    marks = [ax.transData.transform(p) for p in anchors]
    r = 4 * scale  # half size of a marker, display units
    obstacles = [(x - r, y - r, x + r, y + r) for x, y in marks]
    out = []
    for anchor, text in zip(anchors, labels):
        ann = None
        best = None
        for ring in _RINGS:
            for dx, dy in _DIRECTIONS:
                off = (dx * ring, dy * ring)
                ha = {1: "left", -1: "right", 0: "center"}[dx]
                va = {1: "bottom", -1: "top", 0: "center"}[dy]
                if ann is not None:
                    ann.remove()
                ann = _label(ax, text, anchor, off, ha, va, fontsize)
                ann.update_positions(renderer)
                b = ann.get_window_extent(renderer)
                box = (b.x0, b.y0, b.x1, b.y1)
                clash = sum(_intersect(box, o) for o in obstacles)
                inside = (
                    box[0] >= frame.x0
                    and box[2] <= frame.x1
                    and box[1] >= frame.y0
                    and box[3] <= frame.y1
                )
                if clash == 0 and inside:
                    best = (off, ha, va, box)
                    break
                if best is None:
                    best = (off, ha, va, box)  # nothing free: the nearest position
            if best is not None and clash == 0 and inside:
                break
        ann.remove()
        off, ha, va, box = best
        far = max(abs(off[0]), abs(off[1])) > _RINGS[0]
        ann = _label(ax, text, anchor, off, ha, va, fontsize, leader=far)
        obstacles.append(box)
        out.append(ann)
    return out


def _label(ax, text, anchor, off, ha, va, fontsize, leader=False):
    """``text`` at ``off`` points from ``anchor``, with a thin leader line when ``leader``."""
    line = {"arrowstyle": "-", "lw": 0.4, "color": "0.45", "shrinkA": 1, "shrinkB": 3}
    return ax.annotate(
        text,
        anchor,
        textcoords="offset points",
        xytext=off,
        ha=ha,
        va=va,
        fontsize=fontsize,
        annotation_clip=False,
        arrowprops=line if leader else None,
    )


def _intersect(a: tuple, b: tuple) -> bool:
    """Whether the boxes ``(x0, y0, x1, y1)`` ``a`` and ``b`` overlap."""
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def save(fig: Figure, path: str | Path, dpi: int = DPI) -> Path:
    """Write ``fig`` to ``path`` (the format from the suffix, PNG by default).

    Parameters
    ----------
    fig : Figure
        The figure.
    path : str or Path
        The file to write.
    dpi : int
        Resolution.

    Returns
    -------
    Path
        The file written.
    """
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return Path(path)
