r"""The result of :func:`gearctl.orbits.find_orbit`: a periodic orbit with its monodromy and Floquet analysis.

The orbit :math:`x(t) = x(t + nT)` is stored on :math:`[0, nT]` with its output
:math:`y` (the dynamic transmission error), the monodromy
:math:`M = \partial x(nT)/\partial x(0)`, the sensitivities :math:`\partial x(nT)/\partial p`
and :math:`\partial x(nT)/\partial u`, and the Floquet analysis of :math:`M`
(:mod:`gearctl.orbits.floquet`). ``orbit.save(path, model)`` writes the ``orbit`` file kind
and :func:`gearctl.load` reads it back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from gearctl.io import jsonable
from gearctl.orbits.floquet import Floquet
from gearctl.orbits.protocol import Trajectory
from gearctl.results import ComplexArray, Result


@dataclass(frozen=True)
class PeriodicOrbit(Result):
    r"""A periodic orbit with its monodromy and Floquet analysis (result of :func:`find_orbit`).

    Attributes
    ----------
    model : str
        Name of the model.
    params : dict
        The full parameter set.
    method : {"shooting", "collocation"}
        The discretisation.
    options : dict
        The method's settings (segments and steps, or intervals, degree, points, switchings).
    multiple : int
        :math:`n`: the orbit has period :math:`nT`.
    period : float
        :math:`nT`.
    state0 : ndarray, shape (n_states,)
        :math:`x(0)` (= :math:`x(nT)`).
    t : ndarray, shape (n_t,)
        Times of the orbit on :math:`[0, nT]`.
    x : ndarray, shape (n_states, n_t)
        The states at ``t``.
    y : ndarray, shape (n_t,)
        The output (the DTE) at ``t``.
    y_range : tuple of float
        (min, max) of the output over those points.
    monodromy : ndarray, shape (n_states, n_states)
        :math:`M = \partial x(nT)/\partial x(0)`.
    dxT_dp : ndarray, shape (n_states, n_params)
        Sensitivities of :math:`x(nT)` to the parameters (model order).
    dxT_du : ndarray, shape (n_states, n_inputs)
        Sensitivities of :math:`x(nT)` to the inputs.
    floquet : Floquet
        Multipliers, exponents, stability, Liouville check.
    residual : float
        :math:`\|r\|_\infty` of the discretised problem at the returned solution.
    iterations : int
        Newton iterations (summed over mesh rebuilds and guesses).
    switching_times : tuple of float
        The contact/separation instants the collocation mesh was split at.
    success : bool
        Whether Newton converged (``False`` only with ``find_orbit(..., throw=False)``).
    message : str
        Newton's final message (why it failed, when it did).
    elapsed_s : float
        Wall time of the search (not counting the compilation or loading of the model's
        engine before it).
    states : tuple of str
        Names of the states.
    minimal_multiple : int or None
        :math:`m`, the orbit's minimal period in excitation periods: the smallest divisor of
        ``multiple`` with :math:`x(mT) = x(0)` (:func:`~gearctl.orbits.find.minimal_multiple`).
        Below ``multiple`` the orbit is the period-:math:`m` orbit traversed
        ``multiple / m`` times, and its multipliers are the ``multiple / m``-th powers of
        that orbit's. ``None``: not checked (a failed search, a file written before 0.3).
    unknowns : ndarray or None
        The discretisation's unknowns ``w``.
    discretisation : Discretisation or None
        The object that interprets ``unknowns`` (:mod:`gearctl.orbits.protocol`), for
        continuation; not written to files.

    Notes
    -----
    Files keep the 0.1 keys ``x_range``, ``multipliers``, ``stable``, ``stability`` and
    ``liouville_error`` beside the fields.
    """

    kind: ClassVar[str] = "orbit"

    model: str
    params: dict
    method: str
    options: dict
    multiple: int
    period: float
    state0: np.ndarray
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    y_range: tuple[float, ...]
    monodromy: np.ndarray
    dxT_dp: np.ndarray
    dxT_du: np.ndarray
    floquet: Floquet
    residual: float
    iterations: int
    switching_times: tuple[float, ...]
    success: bool
    message: str
    elapsed_s: float
    states: tuple[str, ...] = ()
    minimal_multiple: int | None = None
    unknowns: np.ndarray | None = field(default=None, repr=False)
    discretisation: Any = field(default=None, repr=False, compare=False)

    @property
    def x_range(self) -> tuple[float, ...]:
        """The output's range: the 0.1 name of :attr:`y_range`, kept for scripts."""
        return self.y_range

    @property
    def multipliers(self) -> ComplexArray:
        """The Floquet multipliers, by decreasing modulus (:attr:`Floquet.multipliers`)."""
        return self.floquet.multipliers

    @property
    def stable(self) -> bool:
        """Whether the orbit is asymptotically stable (:attr:`Floquet.stable`)."""
        return self.floquet.stable

    @property
    def liouville_error(self) -> float:
        r""":math:`|\det M - \exp\int\operatorname{tr}\,\partial f/\partial x\,dt|` (:attr:`Floquet.liouville_error`)."""
        return self.floquet.liouville_error

    def trajectory(self) -> Trajectory:
        """The orbit as a :class:`~gearctl.orbits.protocol.Trajectory` (a guess for another search).

        Returns
        -------
        Trajectory
            ``t`` and ``x``.
        """
        return Trajectory(self.t, self.x)

    def summary(self) -> dict[str, Any]:
        """The CLI's JSON fields (``gearctl orbit --json``).

        Returns
        -------
        dict
            ``period``, ``multiple``, ``method``, ``state0``, ``multipliers`` ([re, im]),
            ``stable``, ``x_range``, ``residual``, ``liouville_error`` (the file,
            :meth:`to_dict`, has ``minimal_multiple`` too).
        """
        out = {
            "period": self.period,
            "multiple": self.multiple,
            "method": self.method,
            "state0": self.state0.tolist(),
            "multipliers": [[m.real, m.imag] for m in self.multipliers],
            "stable": self.stable,
            "x_range": list(self.y_range),
            "residual": self.residual,
            "liouville_error": self.liouville_error,
        }
        return jsonable(out)  # plain Python types, no np.float64

    def extra_dict(self) -> dict[str, Any]:
        """The documented file keys that are not fields.

        Returns
        -------
        dict
            ``x_range``, ``multipliers``, ``stable``, ``stability`` and ``liouville_error``.
        """
        return {
            "x_range": list(self.y_range),
            "multipliers": self.multipliers,
            "stable": self.stable,
            "stability": self.floquet.stability,
            "liouville_error": self.liouville_error,
        }

    def to_dict(self) -> dict[str, Any]:
        """The fields and :meth:`extra_dict` as JSON values, without ``discretisation``.

        Returns
        -------
        dict
            What :meth:`save` writes under ``data``.
        """
        out = super().to_dict()
        del out["discretisation"]
        return out
