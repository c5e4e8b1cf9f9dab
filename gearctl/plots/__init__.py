"""Figures from result objects, as a library.

Every function ``*_plot(result, ..., ax=None)`` draws into the given Axes (or makes a new
:class:`matplotlib.figure.Figure`, without pyplot) and returns the figure; :func:`save`
writes it. Importing this package never changes matplotlib's backend.

Where each lives:

* :mod:`~gearctl.plots.style` -- the shared look, :func:`figure`, :func:`save`;
* :mod:`~gearctl.plots.simulation` -- time series, phase portrait, Poincare map;
* :mod:`~gearctl.plots.sweeps` -- bifurcation diagram, RMS/Lyapunov curves, Poincare maps of a sweep;
* :mod:`~gearctl.plots.orbits` -- a periodic orbit and its Floquet multipliers;
* :mod:`~gearctl.plots.bifurcation` -- continued branches, multipliers along them, two-parameter curves;
* :mod:`~gearctl.plots.harmonic` -- a harmonic-balance frequency response and its harmonic amplitudes;
* :mod:`~gearctl.plots.maps` -- two-parameter maps of the period and the largest Lyapunov exponent;
* :mod:`~gearctl.plots.basins` -- basins of attraction over two states, phase portraits of their attractors;
* :mod:`~gearctl.plots.linear` -- stability charts, periodic steady states;
* :mod:`~gearctl.plots.feedback` -- controller before/after, control signal;
* :mod:`~gearctl.plots.gears` -- mesh stiffness, waveforms over the mesh phase.
"""

from gearctl.plots.basins import attractor_phase_plot, basins_plot
from gearctl.plots.bifurcation import branch_multipliers_plot, branch_plot, two_parameter_plot
from gearctl.plots.feedback import control_before_after_plot, control_signal_plot
from gearctl.plots.gears import mesh_stiffness_plot, waveform_plot
from gearctl.plots.harmonic import harmonic_amplitudes_plot, harmonic_response_plot
from gearctl.plots.linear import stability_chart_plot, steady_state_plot
from gearctl.plots.maps import map_lyapunov_plot, map_period_plot
from gearctl.plots.orbits import multipliers_plot, orbit_phase_plot
from gearctl.plots.simulation import phase_portrait_plot, poincare_plot, time_series_plot
from gearctl.plots.style import figure, save
from gearctl.plots.sweeps import bifurcation_plot, sweep_curve_plot, sweep_poincare_plot

__all__ = [
    "attractor_phase_plot",
    "basins_plot",
    "bifurcation_plot",
    "branch_multipliers_plot",
    "branch_plot",
    "control_before_after_plot",
    "control_signal_plot",
    "figure",
    "harmonic_amplitudes_plot",
    "harmonic_response_plot",
    "map_lyapunov_plot",
    "map_period_plot",
    "mesh_stiffness_plot",
    "multipliers_plot",
    "orbit_phase_plot",
    "phase_portrait_plot",
    "poincare_plot",
    "save",
    "stability_chart_plot",
    "steady_state_plot",
    "sweep_curve_plot",
    "sweep_poincare_plot",
    "time_series_plot",
    "two_parameter_plot",
    "waveform_plot",
]
