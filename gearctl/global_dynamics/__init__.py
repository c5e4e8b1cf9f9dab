r"""Global dynamics: which responses coexist, where each attracts from, and how the response
type changes over two parameters.

:func:`basins` labels every initial state of a grid over two states by the attractor it
settles on; :func:`attractors` lists the coexisting attractors from a few initial states;
:func:`parameter_map` gives per cell of a grid of two parameters the period (up to 32), the
largest Lyapunov exponent and the DTE RMS of the response, with the fold and period-doubling
curves of the two-parameter continuation to overlay (:func:`map_curves`). The cells are lanes
of the compiled engine (:mod:`gearctl.engine`), locally on threads or on a dask cluster
(:mod:`gearctl.sweeps.executor`), checkpointed and resumable; periodic attractors are refined
by shooting (:func:`gearctl.find_orbit`), the others classified by their largest Lyapunov
exponent (:mod:`gearctl.sweeps.analysis`).

Where things live
    :mod:`~gearctl.global_dynamics.basins`
        :func:`basins`: the grid, its blocks, the checkpoint, the result.
    :mod:`~gearctl.global_dynamics.catalogue`
        :func:`attractors`, and the order and labels of the attractors found.
    :mod:`~gearctl.global_dynamics.settle`
        Integrating a batch of cells until each has settled.
    :mod:`~gearctl.global_dynamics.cells`
        The vectorised per-cell tests: recurrence, divergence, running away.
    :mod:`~gearctl.global_dynamics.identify`
        The running catalogue: cycles up to the cyclic shift, refinement, clouds.
    :mod:`~gearctl.global_dynamics.checkpoint`
        The JSON-lines checkpoint of finished blocks.
    :mod:`~gearctl.global_dynamics.results`
        :class:`Attractor` and :class:`BasinResult`.
    :mod:`~gearctl.global_dynamics.maps`
        :func:`parameter_map`, :class:`ParameterMap` and :func:`map_curves`.
"""

from gearctl.global_dynamics.basins import basins
from gearctl.global_dynamics.catalogue import attractors
from gearctl.global_dynamics.maps import ParameterMap, map_curves, parameter_map
from gearctl.global_dynamics.results import ATTRACTOR_KINDS, Attractor, BasinResult

__all__ = [
    "ATTRACTOR_KINDS",
    "Attractor",
    "BasinResult",
    "ParameterMap",
    "attractors",
    "basins",
    "map_curves",
    "parameter_map",
]
