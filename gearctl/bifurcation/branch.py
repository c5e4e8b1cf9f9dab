r"""The results of a continuation: :class:`Branch`, its :class:`BranchPoint` records and its
:class:`SpecialPoint` list, and the branch file (``branch.json``).

A branch stores, after BifurcationKit.jl's design (Veltz 2020, *BifurcationKit.jl*), a thin
record per continuation step (parameter, output range, DTE at :math:`t = kT`, multipliers,
stability, step, Newton iterations), a full orbit only every ``keep_every`` steps, and the
special points, each with the bracket in which its test function changed sign, the precision
reached and whether it was located or only bracketed. A point is stable when every Floquet
multiplier lies inside the unit circle, :math:`|\mu_i| < 1` (Kuznetsov 2004, *Elements of
Applied Bifurcation Theory*, 3rd ed., Sect. 1.5).

The file is the :class:`gearctl.results.Result` contract: ``branch.save(path, model)`` writes
it and :func:`gearctl.load` reads it back (the 0.1 keys ``x_max``, ``x_min`` and ``poincare``
of the DTE are written as well and read when the new ones are missing).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from gearctl.errors import InputError
from gearctl.io import jsonable
from gearctl.results import ComplexArray, Result

END_REASONS = (
    "bound reached",
    "maximum number of points",
    "step too small",
    "Newton failed",
    "discretisation failed",
    "closed loop",
    "back on the period-n branch",
)
"""Why a branch ended. The last: a switched branch of period :math:`2nT` met the orbit of
period :math:`nT` it was switched from (its ``message`` names the period)."""

FAILURES = ("step too small", "Newton failed", "discretisation failed")
"""The end reasons that are failures (``success`` False)."""

_OLD_NAMES = {"y_max": "x_max", "y_min": "x_min", "dte": "poincare"}


def _with_new_names(data: dict[str, Any]) -> dict[str, Any]:
    """``data`` with the fields of 0.1 files (``x_max``, ``x_min``, ``poincare``) renamed."""
    return {**{new: data[old] for new, old in _OLD_NAMES.items() if old in data}, **data}


class _OutputRange:
    """The 0.1 names of the output range, shared by the point records."""

    @property
    def x_max(self) -> float:
        """0.1 name of ``y_max``, kept for scripts."""
        return self.y_max

    @property
    def x_min(self) -> float:
        """0.1 name of ``y_min``, kept for scripts."""
        return self.y_min

    def extra_dict(self) -> dict[str, Any]:
        """The 0.1 keys ``x_max``, ``x_min`` and ``poincare`` (documented JSON).

        Returns
        -------
        dict
            The same values as ``y_max``, ``y_min``, ``dte``.
        """
        return {"x_max": self.y_max, "x_min": self.y_min, "poincare": self.dte}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Result:
        """Rebuild the record from :meth:`to_dict` output, or from a 0.1 file.

        Parameters
        ----------
        data : dict
            Its JSON members.

        Returns
        -------
        Result
            An instance of ``cls``.
        """
        return super().from_dict(_with_new_names(data))


@dataclass(frozen=True)
class BranchPoint(_OutputRange, Result):
    """The thin record of one point of a branch.

    Attributes
    ----------
    value : float
        The continued parameter.
    y_max, y_min : float
        Largest and smallest output (the DTE) over the orbit.
    dte : ndarray
        The output at :math:`t = kT`, :math:`k = 0..n-1` (what a brute-force diagram shows).
    stable : bool
        Every multiplier inside the unit circle.
    n_unstable : int
        Multipliers outside the unit circle.
    multipliers : ndarray of complex
        The Floquet multipliers, by decreasing modulus.
    step : float
        The arclength step that reached this point (0 for the first).
    iterations : int
        Corrector iterations.
    """

    value: float
    y_max: float
    y_min: float
    dte: np.ndarray
    stable: bool
    n_unstable: int
    multipliers: ComplexArray
    step: float
    iterations: int


@dataclass(frozen=True)
class SpecialPoint(_OutputRange, Result):
    """A fold (``LP``), period doubling (``PD``) or Neimark--Sacker point (``NS``) of a branch.

    Attributes
    ----------
    type : str
        ``"LP"``, ``"PD"`` or ``"NS"``.
    value : float
        The located parameter value.
    y_max, y_min : float
        Largest and smallest output over the orbit there.
    bracket : tuple of float
        Parameter values of the two branch points between which the test function changed sign.
    precision : float
        Width in the parameter of the final bracket of the location.
    located : bool
        ``precision <= locate_tol``; otherwise the point is only bracketed.
    index : int
        Index of the branch point before it.
    multipliers : ndarray of complex
        The Floquet multipliers there.
    eigenvector : ndarray
        Real eigenvector of the critical multiplier (LP, PD), real part for NS.
    test : float
        The test function at the returned point.
    state0 : ndarray
        :math:`x(0)` of the orbit there.
    params : dict
        The full parameter set there.
    multiple : int
        The orbit's period in excitation periods.
    dte : ndarray
        The output at :math:`t = kT`, :math:`k = 0..n-1`.
    t, x : ndarray
        The orbit (restart and branch switching input), states as rows.
    """

    type: str
    value: float
    y_max: float
    y_min: float
    bracket: tuple[float, float]
    precision: float
    located: bool
    index: int
    multipliers: ComplexArray
    eigenvector: np.ndarray
    test: float
    state0: np.ndarray
    params: dict
    multiple: int
    dte: np.ndarray
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class KeptOrbit(Result):
    """A full orbit kept on a branch.

    Attributes
    ----------
    index : int
        The branch point it belongs to.
    t, x : ndarray
        Its times and states (states as rows).
    """

    index: int
    t: np.ndarray
    x: np.ndarray


@dataclass(frozen=True)
class Restart(Result):
    """Where a branch ended, from which :func:`gearctl.continuation` (``start=branch``) goes on.

    Attributes
    ----------
    value : float
        The parameter at the last point.
    direction : float
        Sign of the parameter's rate along the branch there.
    t, x : ndarray
        The last orbit.
    """

    value: float
    direction: float
    t: np.ndarray
    x: np.ndarray


@dataclass(frozen=True)
class Branch(Result):
    """Result of :func:`gearctl.continuation`: one branch of periodic orbits.

    Attributes
    ----------
    model : str
        The model's name.
    param : str
        The continued parameter.
    bounds : tuple of float
        (start, stop) of the continued parameter as asked.
    params : dict
        The full parameter set at the first point.
    method : str
        ``"shooting"`` or ``"collocation"``.
    method_options : dict
        The discretisation's settings.
    multiple : int
        Orbits of period ``multiple`` x T.
    options : dict
        The :class:`~gearctl.bifurcation.options.ContinuationOptions`.
    points : tuple of BranchPoint
        One record per point.
    orbits : tuple of KeptOrbit
        Full orbits every ``keep_every`` points, and the last one.
    special_points : tuple of SpecialPoint
        In the order met.
    end_reason : str
        One of :data:`END_REASONS`.
    success : bool
        False when the branch ended on a failure (one of :data:`FAILURES`).
    message : str
        ``"ok"``, or what ended the branch and what to try.
    restart : Restart
        The last orbit and direction.
    newton_steps : int
        Corrector iterations in total (location included).
    elapsed_s : float
        Wall time of the run.
    """

    kind: ClassVar[str] = "branch"

    model: str
    param: str
    bounds: tuple[float, float]
    params: dict
    method: str
    method_options: dict
    multiple: int
    options: dict
    points: tuple[BranchPoint, ...]
    orbits: tuple[KeptOrbit, ...]
    special_points: tuple[SpecialPoint, ...]
    end_reason: str
    success: bool
    message: str
    restart: Restart
    newton_steps: int
    elapsed_s: float

    def __post_init__(self) -> None:
        if self.end_reason not in END_REASONS:
            raise ValueError(f"Branch end_reason: {self.end_reason!r} is not in END_REASONS")

    @property
    def values(self) -> np.ndarray:
        """The continued parameter at every point."""
        return np.array([q.value for q in self.points])

    def stable_at(self, value: float) -> list[float]:
        r"""The DTE maxima of the branch's stable orbits at ``value`` of the continued parameter.

        Every segment between two consecutive stable points whose values bracket ``value``
        gives one orbit, its DTE maximum interpolated linearly,
        :math:`(1 - w)\,y_a + w\,y_b` with :math:`w = (\lambda - \lambda_a)/(\lambda_b -
        \lambda_a)` (so to the branch's step squared). Two or more: coexisting stable orbits
        (between two folds).

        Parameters
        ----------
        value : float
            The parameter value.

        Returns
        -------
        list of float
            The interpolated DTE maxima, in increasing order (empty: no stable orbit there).
        """
        out = []
        for a, b in zip(self.points[:-1], self.points[1:]):
            if a.stable and b.stable and a.value != b.value:
                if (a.value - value) * (b.value - value) <= 0:
                    w = (value - a.value) / (b.value - a.value)
                    out.append((1 - w) * a.y_max + w * b.y_max)
        return sorted(out)

    def summary(self) -> dict[str, Any]:
        """The CLI's JSON fields (``param``, ``branch``, ``special_points``, ``end_reason``).

        Returns
        -------
        dict
            ``param``, ``multiple``, ``branch`` (``value``, ``x_max``, ``x_min``, ``stable``,
            ``multipliers`` as [re, im]), ``special_points`` (``type``, ``value``, ``x_max``,
            ``located``, ``precision``, ``bracket``) and ``end_reason``.
        """
        out = {
            "param": self.param,
            "multiple": self.multiple,
            "branch": [
                {
                    "value": q.value,
                    "x_max": q.y_max,
                    "x_min": q.y_min,
                    "stable": q.stable,
                    "multipliers": [[m.real, m.imag] for m in q.multipliers],
                }
                for q in self.points
            ],
            "special_points": [
                {
                    "type": s.type,
                    "value": s.value,
                    "x_max": s.y_max,
                    "located": s.located,
                    "precision": s.precision,
                    "bracket": list(s.bracket),
                }
                for s in self.special_points
            ],
            "end_reason": self.end_reason,
        }
        return jsonable(out)  # plain Python types, no np.float64


def save_branch(branch: Branch, path: str | Path, model: Any = None) -> Path:
    """Write ``branch`` as a self-describing JSON file: ``branch.save(path, model)``.

    Parameters
    ----------
    branch : Branch
        The branch.
    path : str or Path
        The file to write.
    model : Model, optional
        The model, whose citation and source go into the header.

    Returns
    -------
    Path
        The file written.
    """
    return branch.save(path, model)


def load_branch(path: str | Path) -> Branch:
    """Read a branch file (``branch.save``, ``gearctl continue --out``): :func:`gearctl.load`.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Branch
        The branch, ready to restart from (``start=branch``).

    Raises
    ------
    InputError
        When the file is not a gearctl file or holds another kind of result.
    """
    from gearctl.io import load

    result = load(path)
    if not isinstance(result, Branch):
        raise InputError(f"{path}: not a branch file (it holds a {type(result).__name__})")
    return result
