"""Figures of a two-parameter map (:class:`~gearctl.global_dynamics.ParameterMap`): the period
as a discrete colour map (period 1, 2, 4, 8, ..., other periods, chaotic, quasi-periodic,
long-period, failed) and the largest Lyapunov exponent on a diverging colour map centred on
0, with the fold (LP) and period-doubling (PD) curves of the two-parameter continuation
drawn on top when the map carries them."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import CenteredNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from gearctl.plots.bifurcation import draw_curves
from gearctl.plots.style import axes, tidy

_OTHER = {
    "other": ("#8c564b", "other period"),
    "chaotic": ("#111111", "chaotic"),
    "quasi-periodic": ("#9467bd", "quasi-periodic"),
    "long-period": ("#bdbdbd", "no period up to the limit"),
    "failed": ("#ff00ff", "failed (blow-up)"),
}
_POWERS = ("#1f77b4", "#2ca02c", "#ff7f0e", "#d62728", "#e377c2", "#17becf", "#bcbd22")
"""Colours of period 1, 2, 4, 8, 16, 32, 64."""


def period_classes(result) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """The discrete class of every cell of a map, with each class's colour and label.

    Parameters
    ----------
    result : ParameterMap
        The map.

    Returns
    -------
    codes : ndarray of int
        Shape of ``result.period``: an index into ``classes``.
    classes : list of tuple
        ``(colour, label)`` per class: ``period 1``, ``period 2``, ``period 4``, ... (the
        powers of 2 up to ``max_period``), ``other period``, then the kinds without a period.
    """
    top = int(result.options.get("max_period", 32))
    powers = [2**k for k in range(len(_POWERS)) if 2**k <= top]
    classes = [(_POWERS[k], f"period {p}") for k, p in enumerate(powers)]
    classes += list(_OTHER.values())
    index = {p: k for k, p in enumerate(powers)}
    names = list(_OTHER)
    codes = np.empty(result.period.shape, int)
    for (j, i), p in np.ndenumerate(result.period):
        if p > 0:
            codes[j, i] = index.get(int(p), len(powers) + names.index("other"))
        else:
            kind = str(result.kind[j, i])
            kind = kind if kind in _OTHER else "failed"
            codes[j, i] = len(powers) + names.index(kind)
    return codes, classes


def _frame(ax: Axes, result, title: str) -> None:
    x, y = result.values, result.values2
    dx = (x.max() - x.min()) / (2 * (x.size - 1))
    dy = (y.max() - y.min()) / (2 * (y.size - 1))
    ax.set_xlim(x.min() - dx, x.max() + dx)
    ax.set_ylim(y.min() - dy, y.max() + dy)
    ax.set_xlabel(result.param)
    ax.set_ylabel(result.param2)
    start = "fresh start per cell" if result.start == "fresh" else f"followed up {result.param}"
    ax.set_title(f"{result.model}: {title} ({start})", fontsize=10)


def map_period_plot(result, ax: Axes | None = None) -> Figure:
    """The period of the response over the two parameters, as discrete colours with a legend.

    Parameters
    ----------
    result : ParameterMap
        The map (its ``curves``, when attached, are drawn on top).
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (8, 4.8))
    codes, classes = period_classes(result)
    ax.pcolormesh(
        result.values,
        result.values2,
        codes,
        shading="nearest",
        cmap=ListedColormap([c for c, _ in classes]),
        vmin=-0.5,
        vmax=len(classes) - 0.5,
        rasterized=True,
    )
    draw_curves(ax, result.curves, lw=1.4, halo=True)
    _frame(ax, result, "period of the response")
    total = codes.size
    handles = [
        Patch(facecolor=colour, edgecolor="0.3", label=f"{label} ({n / total:.0%})")
        for k, (colour, label) in enumerate(classes)
        if (n := int((codes == k).sum()))
    ]
    curve_handles, _ = ax.get_legend_handles_labels()
    ax.legend(
        handles=handles + curve_handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=7,
        frameon=False,
    )
    return tidy(fig)


def map_lyapunov_plot(result, ax: Axes | None = None) -> Figure:
    """The largest Lyapunov exponent over the two parameters, a diverging colour map centred on 0.

    Parameters
    ----------
    result : ParameterMap
        The map (its ``curves``, when attached, are drawn on top).
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into: red where the exponent is positive (chaos), blue where
        negative (a stable response), white at 0.
    """
    fig, ax = axes(ax, (8, 4.8))
    lyap = np.ma.masked_invalid(result.lyapunov)
    half = float(np.abs(lyap).max()) if lyap.count() else 1.0
    mesh = ax.pcolormesh(
        result.values,
        result.values2,
        lyap,
        shading="nearest",
        cmap="RdBu_r",
        norm=CenteredNorm(0.0, half if half > 0 else 1.0),
        rasterized=True,
    )
    fig.colorbar(mesh, ax=ax, label="largest Lyapunov exponent")
    draw_curves(ax, result.curves, lw=1.4, halo=True)
    _frame(ax, result, "largest Lyapunov exponent")
    if result.curves:
        ax.legend(loc="upper right", fontsize=7)
    return tidy(fig)
