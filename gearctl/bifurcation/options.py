r"""Settings of a continuation run: :class:`ContinuationOptions`, checked on construction.

The step control they set (Allgower & Georg 1990, *Introduction to Numerical Continuation
Methods*, Ch. 6): a step of arclength :math:`h` (in the weighted norm of
:mod:`gearctl.bifurcation.palc`) is halved when the corrector fails, when successive unit
tangents turn by more than ``max_angle``,

.. math:: \arccos\langle t_{k-1}, t_k\rangle > \text{max\_angle},

or when a Floquet multiplier moves by more than ``max_multiplier_change`` relative to
:math:`\max(1, |\mu|)`; it grows by 1.5 (up to ``max_step``) after a step that took at most
half the Newton iterations and half those limits. The run ends when :math:`h` falls below
``min_step``.
"""

import math
from dataclasses import dataclass

import numpy as np

from gearctl.errors import InputError
from gearctl.orbits.newton import NewtonOptions

TYPES = ("LP", "PD", "NS")
"""The special point types: fold (limit point), period doubling, Neimark--Sacker."""

_POSITIVE = (
    "step",
    "min_step",
    "max_step",
    "max_angle",
    "max_multiplier_change",
    "locate_tol",
    "switch_size",
)


@dataclass(frozen=True)
class ContinuationOptions:
    r"""Settings of :func:`gearctl.continuation`, checked on construction.

    Parameters
    ----------
    step, min_step, max_step : float
        Initial, smallest and largest arclength step (weighted norm, see
        :mod:`gearctl.bifurcation.palc`).
    max_points : int
        Points on the branch at most.
    newton : NewtonOptions
        The corrector's Newton settings (:mod:`gearctl.orbits.newton`): tolerance on
        :math:`\|r\|_\infty` and on the arclength condition, iterations per step, damping.
    max_angle : float
        Largest angle (rad) between successive tangents; a larger turn halves the step.
    max_multiplier_change : float
        Largest move of a Floquet multiplier per step, relative to ``max(1, |mu|)``; a larger one
        halves the step.
    locate_tol : float
        Parameter precision to which special points are located.
    keep_every : int
        A full orbit is kept every ``keep_every`` points (and at the ends and special points).
    detect : tuple of str
        Which special points to look for (subset of :data:`TYPES`: ``LP``, ``PD``, ``NS``).
    switch_size : float
        Perturbation along the PD eigenvector, relative to the orbit's amplitude.

    Raises
    ------
    InputError
        A setting out of range, naming it.
    """

    step: float = 0.02
    min_step: float = 1e-7
    max_step: float = 0.1
    max_points: int = 2000
    newton: NewtonOptions = NewtonOptions(tol=1e-10, max_iter=12)
    max_angle: float = 0.3
    max_multiplier_change: float = 0.2
    locate_tol: float = 1e-10
    keep_every: int = 10
    detect: tuple[str, ...] = TYPES
    switch_size: float = 0.005

    def __post_init__(self) -> None:
        if not isinstance(self.newton, NewtonOptions):
            raise InputError(
                f"ContinuationOptions newton: expected a NewtonOptions, got {self.newton!r}"
            )
        for name in _POSITIVE:
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not math.isfinite(v)
                or v <= 0
            ):
                raise InputError(
                    f"ContinuationOptions {name}: expected a positive number, got {v!r}"
                )
        if not self.min_step <= self.step <= self.max_step:
            raise InputError(
                f"ContinuationOptions: need min_step <= step <= max_step, got {self.min_step!r}, "
                f"{self.step!r}, {self.max_step!r}"
            )
        for name, low in (("max_points", 2), ("keep_every", 1)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise InputError(
                    f"ContinuationOptions {name}: expected a whole number >= {low}, got {v!r}"
                )
        detect = (self.detect,) if isinstance(self.detect, str) else tuple(self.detect)
        bad = [d for d in detect if d not in TYPES]
        if bad:
            raise InputError(
                f"ContinuationOptions detect: unknown special point type {bad[0]!r}; "
                f"choose from {', '.join(TYPES)}"
            )
        object.__setattr__(self, "detect", detect)
