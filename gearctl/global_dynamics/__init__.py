"""Global dynamics: what the long-run responses of a model are over its states and parameters.

Two-parameter maps (:func:`parameter_map`, :class:`ParameterMap`, in
:mod:`~gearctl.global_dynamics.maps`) give per cell of a grid of two parameters the period
(up to 32), the largest Lyapunov exponent and the DTE RMS of the response, built on the
brute-force sweeps of :mod:`gearctl.sweeps` (every cell a lane of the compiled engine,
checkpointed, resumable, local threads or a Dask cluster with the same numbers), with the fold
and period-doubling curves of the two-parameter continuation to overlay (:func:`map_curves`).
"""

from gearctl.global_dynamics.maps import ParameterMap, map_curves, parameter_map

__all__ = ["ParameterMap", "map_curves", "parameter_map"]
