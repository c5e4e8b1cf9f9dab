"""Figures of a periodic orbit (:class:`~gearctl.orbits.PeriodicOrbit`): the orbit in the
phase plane over the simulated attractor, and its Floquet multipliers against the unit circle."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearctl.plots.style import axes, state_names, tidy


def orbit_phase_plot(orbit, sim=None, ax: Axes | None = None) -> Figure:
    """A periodic orbit in the phase plane (first two states), over a simulated attractor.

    Parameters
    ----------
    orbit : PeriodicOrbit
        The orbit (dashed when unstable).
    sim : SimulationResult, optional
        A simulation drawn underneath in grey, e.g. from
        :func:`gearctl.orbits.attractor.attractor_simulation`.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (5.5, 4.2))
    if sim is not None:
        ax.plot(sim.x[0], sim.x[1], lw=0.4, color="0.6", label="simulated attractor")
        ax.plot(
            sim.poincare[0], sim.poincare[1], ".", ms=3, color="0.3", label="its Poincare samples"
        )
    label = f"{orbit.multiple}T orbit ({orbit.floquet.stability}, {orbit.method})"
    ax.plot(orbit.x[0], orbit.x[1], "-" if orbit.stable else "--", lw=1.6, color="C3", label=label)
    ax.plot(*orbit.state0[:2], "o", ms=6, color="C3", mfc="w", label="x(0)")
    names = state_names(orbit)
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.set_title(f"{orbit.model}: periodic orbit", fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=7)
    return tidy(fig)


def multipliers_plot(orbit, ax: Axes | None = None) -> Figure:
    """The Floquet multipliers of an orbit against the unit circle.

    Parameters
    ----------
    orbit : PeriodicOrbit
        The orbit.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (4.2, 4.2))
    th = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.cos(th), np.sin(th), "k-", lw=0.8)
    mu = np.asarray(orbit.multipliers)
    ax.plot(mu.real, mu.imag, "x", ms=9, mew=2, color="C3")
    for m in mu:
        text = f"{m.real:.4g}{m.imag:+.3g}i" if abs(m.imag) > 1e-12 else f"{m.real:.5g}"
        ax.annotate(text, (m.real, m.imag), textcoords="offset points", xytext=(5, 6), fontsize=7)
    r = max(1.2, 1.1 * np.abs(mu).max())
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_aspect("equal")
    ax.axhline(0, color="0.8", lw=0.5)
    ax.axvline(0, color="0.8", lw=0.5)
    ax.set_xlabel("Re mu")
    ax.set_ylabel("Im mu")
    ax.set_title(f"Floquet multipliers: {orbit.floquet.stability}", fontsize=10)
    return tidy(fig)
