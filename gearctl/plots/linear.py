"""Figures of the linear periodic analysis (:mod:`gearctl.linear`): the stability chart
(borders of kind T, multiplier +1, and 2T, multiplier -1; Zajíček & Dupal 2017) and the
periodic steady state by the periodic Green's function with its harmonics."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearctl.plots.style import axes, axes_grid, tidy

_BORDERS = {"T": ("C0", "border T (multiplier +1)"), "2T": ("C3", "border 2T (multiplier -1)")}


def stability_chart_plot(chart, ax: Axes | None = None) -> Figure:
    """A stability chart: unstable regions shaded, borders marked by kind.

    Parameters
    ----------
    chart : StabilityChart
        The result of :func:`gearctl.linear.stability_chart`.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (7, 4.5))
    x, y = chart.values, chart.values2
    if x.size > 1 and y.size > 1:
        ax.pcolormesh(
            x,
            y,
            chart.unstable.astype(float),
            shading="nearest",
            cmap="Greys",
            vmin=0,
            vmax=2.2,
            rasterized=True,
        )
    for kind, (color, label) in _BORDERS.items():
        pts = np.array([(b.value, b.value2) for b in chart.borders if b.kind == kind]).reshape(
            -1, 2
        )
        ax.plot(pts[:, 0], pts[:, 1], ".", ms=2 if x.size > 100 else 4, color=color, label=label)
    ax.set_xlim(x.min(), x.max())
    ax.set_ylim(y.min(), y.max())
    ax.set_xlabel(chart.param)
    ax.set_ylabel(chart.param2)
    ax.set_title(f"{chart.model}: stability chart ({chart.method}; shaded = unstable)", fontsize=10)
    ax.legend(loc="upper right", fontsize=7, markerscale=3)
    return tidy(fig)


def steady_state_plot(ss, sim=None, ax: Sequence[Axes] | None = None) -> Figure:
    """The periodic steady state over one period (and a simulation's last period), with its harmonics.

    Parameters
    ----------
    ss : SteadyState
        The result of :func:`gearctl.linear.steady_state`.
    sim : SimulationResult, optional
        A simulation whose last period is drawn dashed for comparison.
    ax : sequence of two Axes, optional
        Axes for the waveform and for the harmonics; else a new figure.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, (a, b) = axes_grid(ax, 1, 2, (10, 3.5), gridspec_kw={"width_ratios": [2, 1]})
    a.plot(ss.t / ss.period, ss.y, lw=1.5, label=f"PGF, {ss.harmonics} harmonics")
    if sim is not None:
        k = sim.options["samples_per_period"]
        label = f"RK4 simulation, period {sim.options['transient'] + sim.options['periods']}"
        t = (sim.t[-k - 1 :] - sim.t[-k - 1]) / sim.period
        a.plot(t, sim.y[-k - 1 :], "--", lw=1, color="C3", label=label)
    a.set_xlabel("t / T")
    a.set_ylabel("DTE")
    a.set_title(f"{ss.model}: periodic steady state", fontsize=10)
    a.legend(fontsize=7)
    amp = np.abs(ss.output_harmonics)
    amp[1:] *= 2
    b.semilogy(np.arange(amp.size), np.maximum(amp, 1e-18), "o-", ms=3)
    b.set_xlabel("harmonic j")
    b.set_ylabel("|amplitude|")
    b.set_title("DTE harmonics", fontsize=10)
    return tidy(fig)
