"""Figures of one simulation (:class:`~gearctl.simulation.SimulationResult`): the DTE over
time, the phase portrait and the Poincare map (the states at t = kT)."""

from __future__ import annotations

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearctl.plots.style import axes, state_names, tidy


def time_series_plot(sim, periods: int = 10, ax: Axes | None = None) -> Figure:
    """The DTE over the last ``periods`` kept periods, the samples at t = kT marked.

    Parameters
    ----------
    sim : SimulationResult
        The simulation.
    periods : int
        Number of periods shown.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (7, 3))
    k = sim.options["samples_per_period"]
    n = min(len(sim.t), periods * k + 1)
    ax.plot(sim.t[-n:] / sim.period, sim.y[-n:], lw=1)
    ax.plot(sim.t[-n::k] / sim.period, sim.y[-n::k], "o", ms=3, color="C3", label="t = kT")
    ax.set_xlabel("t / T")
    ax.set_ylabel("DTE")
    ax.set_title(f"{sim.model}: time series")
    ax.legend(loc="upper right", fontsize=8)
    return tidy(fig)


def phase_portrait_plot(sim, ax: Axes | None = None) -> Figure:
    """Phase portrait of the kept periods (first two states) with the Poincare section.

    Parameters
    ----------
    sim : SimulationResult
        The simulation.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (5, 4))
    ax.plot(sim.x[0], sim.x[1], lw=0.5, alpha=0.7)
    ax.plot(sim.poincare[0], sim.poincare[1], ".", ms=5, color="C3", label="Poincare (t = kT)")
    names = state_names(sim)
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_title(f"{sim.model}: phase portrait")
    ax.legend(loc="best", fontsize=8)
    return tidy(fig)


def poincare_plot(sim, ax: Axes | None = None) -> Figure:
    """The stroboscopic samples (states at t = kT) alone.

    Parameters
    ----------
    sim : SimulationResult
        The simulation.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (4.5, 4))
    ax.plot(sim.poincare[0], sim.poincare[1], ".", ms=4, color="C3")
    names = state_names(sim)
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_title(f"{sim.model}: Poincare map ({sim.poincare.shape[1]} periods)")
    return tidy(fig)
