"""Figures of a controller design (:func:`gearctl.feedback.stabilise`): the attractor before
and the controlled run after, and the control signal."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearctl.plots.style import axes, axes_grid, state_names, tidy


def _controlled_path(a, run):
    if "dense" in run:  # a sampled loop: the path of its first periods
        a.plot(
            run["dense"][0], run["dense"][1], lw=0.5, color="C2", alpha=0.8, label="controlled run"
        )
    elif run["x"].shape[1] > 2 * run["strobe"].shape[1]:  # a dense run: its last periods
        k = min(run["x"].shape[1], 64 * 8)
        a.plot(
            run["x"][0, -k:],
            run["x"][1, -k:],
            lw=0.8,
            color="C2",
            label="controlled run (last periods)",
        )


def control_before_after_plot(result, ax: Sequence[Axes] | None = None) -> Figure:
    """Before: the uncontrolled attractor; after: the controlled run converging to the orbit.

    Parameters
    ----------
    result : ControlResult
        The result of :func:`gearctl.feedback.stabilise`.
    ax : sequence of two Axes, optional
        Axes for "before" and "after"; else a new figure.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, (a0, a1) = axes_grid(ax, 1, 2, (9, 3.8), sharex=True, sharey=True)
    un, run, orbit = result.run["uncontrolled"], result.run, result.target
    a0.plot(un.x[0], un.x[1], lw=0.4, alpha=0.7)
    a0.plot(un.poincare[0], un.poincare[1], ".", ms=4, color="C3", label="t = kT")
    a0.set_title("without control", fontsize=10)
    _controlled_path(a1, run)
    a1.plot(orbit.x[0], orbit.x[1], "k--", lw=0.8, label="target orbit")
    s = run["strobe"]
    a1.plot(s[0], s[1], ".", ms=4, color="C1", label="controlled, t = kT")
    a1.plot(*orbit.state0[:2], "o", mfc="w", color="C3", ms=7, label="x*(0)")
    done = "stabilised" if result.stabilized else "not stabilised"
    a1.set_title(f"with {result.method} ({done})", fontsize=10)
    names = state_names(orbit)
    for a in (a0, a1):
        a.set_xlabel(names[0])
        a.legend(loc="best", fontsize=7)
    a0.set_ylabel(names[1])
    fig.suptitle(f"{result.model}: before / after control", fontsize=11)
    return tidy(fig)


def control_signal_plot(result, ax: Axes | None = None) -> Figure:
    """The actuation of the controlled run (held values drawn as steps), named by
    :attr:`~gearctl.feedback.result.ControlResult.signal_label` (a parameter's perturbation
    such as δFm for OGY, or the input u).

    Parameters
    ----------
    result : ControlResult
        The result of :func:`gearctl.feedback.stabilise`.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (7, 3))
    run = result.run
    T = result.target.period / result.target.multiple
    t = np.asarray(run["t"])[: np.asarray(run["u"]).size]
    if "hold" in run:
        ax.step(t / T, run["u"], where="post", lw=1)
    else:
        ax.plot(t / T, run["u"], lw=0.8)
    ax.set_xlabel("t / T")
    label = result.signal_label
    ax.set_ylabel(label.split(" (")[0])
    ax.set_title(
        f"control signal {label}: RMS {result.control_rms:.3g}, peak {result.control_max:.3g}",
        fontsize=10,
    )
    return tidy(fig)
