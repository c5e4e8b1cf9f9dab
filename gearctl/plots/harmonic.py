"""Figures of a harmonic-balance frequency response (:func:`gearctl.bifurcation.harmonic_response`):
the branch over the shooting branch and the brute-force sweep, and the amplitude of each
harmonic of the output along the branch."""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearctl.plots.bifurcation import branch_plot
from gearctl.plots.style import axes, decade_ticks, tidy

SHOWN_HARMONICS = 12
"""Harmonics drawn one by one in :func:`harmonic_amplitudes_plot`; the others as one grey band."""


def harmonic_response_plot(result, ax: Axes | None = None) -> Figure:
    """The frequency response by harmonic balance over the shooting branch and the sweep.

    Solid where stable, dashed where unstable (the multipliers of the branch), special points
    labelled, as :func:`gearctl.plots.branch_plot` draws a continued branch.

    Parameters
    ----------
    result : HarmonicBranch
        The result of :func:`gearctl.bifurcation.harmonic_response` (its ``shooting`` branch
        and ``sweep`` are drawn beneath when present).
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    branches, labels = [], []
    if result.shooting is not None:
        branches.append(result.shooting)
        labels.append("shooting (solid stable, dashed unstable)")
    branches.append(result.branch)
    labels.append(f"harmonic balance, H = {result.harmonics} (solid stable, dashed unstable)")
    title = (
        f"{result.model}: period-{result.multiple}T frequency response in {result.param} "
        "by harmonic balance"
    )
    return branch_plot(branches, result.sweep, title=title, ax=ax, labels=labels)


def harmonic_amplitudes_plot(result, ax: Axes | None = None) -> Figure:
    """The amplitude of each harmonic of the output along a harmonic-balance branch (log scale).

    Harmonic :math:`k` has the frequency :math:`k\\,2\\pi/(nT)`; the dead zone's kink makes the
    amplitudes decay algebraically in :math:`k`, so the highest harmonics show how much the
    truncation leaves out. Up to :data:`SHOWN_HARMONICS` + 1 harmonics are drawn one by one;
    of more, the first :data:`SHOWN_HARMONICS`, and the rest as one grey band.

    Parameters
    ----------
    result : HarmonicBranch
        The result of :func:`gearctl.bifurcation.harmonic_response`.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (7.5, 4.5))
    v = np.array([q.value for q in result.branch.points])
    A = np.asarray(result.amplitudes, float)
    A = np.where(A > 0, A, np.nan)  # log scale: a zero harmonic is left out
    cmap = colormaps["viridis"]
    width = A.shape[1] if A.ndim == 2 else 0
    shown = width if width <= SHOWN_HARMONICS + 1 else SHOWN_HARMONICS  # no band of one
    for k in range(shown):
        ax.plot(v, A[:, k], "-", lw=1.0, color=cmap(k / max(shown - 1, 1)), label=f"k = {k}")
    if width > shown:
        rest = A[:, shown:]
        lo, hi = np.nanmin(rest, axis=1), np.nanmax(rest, axis=1)
        ax.fill_between(
            v, lo, hi, color="0.6", alpha=0.5, lw=0, label=f"k = {shown}..{A.shape[1] - 1}"
        )
    ax.set_yscale("log")
    finite = A[np.isfinite(A)]
    if finite.size:
        decade_ticks(ax, finite)
    ax.set_xlabel(result.param)
    ax.set_ylabel("|Y_k| (amplitude of harmonic k of the DTE)")
    ax.set_title(
        f"{result.model}: harmonic amplitudes along the period-{result.multiple}T branch "
        f"(H = {result.harmonics})",
        fontsize=10,
    )
    ax.legend(fontsize=6, ncol=2, loc="best")
    return tidy(fig)
