"""Figures of gear-pair properties (:mod:`gearctl.gears`): the mesh stiffness over two mesh
cycles (ISO 6336-1 method B or the potential-energy method) and any periodic waveform over
the mesh phase."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from gearctl.plots.style import axes, tidy


def mesh_stiffness_plot(result, ax: Axes | None = None) -> Figure:
    """Mesh stiffness over two mesh cycles, the zones of more pairs in contact shaded, its Fourier
    series overlaid.

    The pairs in contact follow the total contact ratio
    :math:`\\varepsilon_\\gamma = \\varepsilon_\\alpha + \\varepsilon_\\beta` (ISO 6336-1:2019;
    :attr:`~gearctl.gears.stiffness.MeshStiffness.pairs_in_contact`); a helical pair
    also gets its total contact-line length on a second axis.

    Parameters
    ----------
    result : MeshStiffness
        The result of :func:`gearctl.gears.stiffness.mesh_stiffness`.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (7, 3.4))
    lo, hi = result.pairs_in_contact
    helical = result.overlap_ratio > 0
    source = "eps_gamma = eps_alpha + eps_beta" if helical else "eps_alpha"
    for i, (a, b) in enumerate(result.contact_zones):
        if b > a:
            label = f"{hi} pairs in contact ({lo} elsewhere; from {source})" if i == 0 else None
            ax.axvspan(a, b, color="C1", alpha=0.15, lw=0, label=label)
    slices = " (slice average)" if result.overlap_ratio else ""
    ax.plot(result.tau, result.k / 1e6, lw=1.5, label="mesh stiffness" + slices)
    ax.plot(
        result.tau,
        result.waveform(2 * np.pi * result.tau) / 1e6,
        "--",
        lw=1,
        label=f"Fourier series ({len(result.k_fourier)} harmonics)",
    )
    ax.axhline(
        result.k_mean / 1e6,
        color="0.4",
        lw=0.8,
        ls=":",
        label=f"mean {result.k_mean / 1e6:.4g} N/µm",
    )
    ax.set_xlim(0, 2)
    ax.set_xlabel("mesh periods (0: a new pair enters contact)")
    ax.set_ylabel("k (N/µm)")
    if helical:  # the total length of the contact lines, what the slices' stiffness follows
        t = np.linspace(0, 2, 801)
        ax.plot([], [], color="0.35", lw=0.8, label="contact-line length (right)")
        a2 = ax.twinx()
        a2.plot(t, result.contact_line_length(t), color="0.35", lw=0.8)
        a2.set_ylabel("contact lines (mm)", fontsize=8)
        a2.set_ylim(bottom=0)
    g = result.pair
    ratios = f"eps_alpha = {result.contact_ratio:.4f}"
    if helical:
        ratios += (
            f", eps_beta = {result.overlap_ratio:.4f}, eps_gamma = {result.total_contact_ratio:.4f}"
        )
    ax.set_title(
        f"{result.method}: z = {g.z1:g}/{g.z2:g}, m = {g.module:g} mm, b = {g.face_width:g} mm, "
        + ratios,
        fontsize=9,
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=7, ncol=3, frameon=False)
    return tidy(fig)


def waveform_plot(theta, values, title: str, ylabel: str, ax: Axes | None = None) -> Figure:
    """A periodic waveform over the mesh phase.

    Parameters
    ----------
    theta : array_like
        Mesh phase, rad.
    values : array_like
        The waveform at ``theta``.
    title : str
        Title.
    ylabel : str
        Label of the vertical axis.
    ax : Axes, optional
        Draw into these axes; else a new figure is made.

    Returns
    -------
    Figure
        The figure drawn into.
    """
    fig, ax = axes(ax, (6, 3))
    ax.plot(np.asarray(theta) / (2 * np.pi), values)
    ax.set_xlabel("mesh periods")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    return tidy(fig)
