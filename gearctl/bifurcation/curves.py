r"""Two-parameter curves of folds and period doublings: :func:`two_parameter`, :class:`Curves`.

A fold or period-doubling curve in :math:`(\lambda, \nu)` is the set where the test function
of :mod:`gearctl.bifurcation.detection` vanishes, :math:`\psi(\lambda, \nu) = 0`. Instead of
continuing the extended (minimally augmented) system in both parameters (Kuznetsov 2004,
*Elements of Applied Bifurcation Theory*, 3rd ed., Sect. 10.4; Govaerts 2000, *Numerical
Methods for Bifurcations of Dynamical Equilibria*), the curves are computed as **a sequence of
one-parameter locations**: for each value :math:`\nu_j` of the second parameter the branch is
continued in the first and its special points located (to ``locate_tol``), then the points of
one type are linked into curves by nearest neighbour. Each point of a curve is therefore a
located zero of its test function, not an interpolation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from gearctl.bifurcation.branch import Branch
from gearctl.bifurcation.palc import _method, continuation
from gearctl.errors import InputError, NumericalError
from gearctl.results import Result


@dataclass(frozen=True)
class Curve(Result):
    """One curve of special points of one type in the plane of two parameters.

    Attributes
    ----------
    type : str
        ``"LP"``, ``"PD"`` or ``"NS"``.
    points : ndarray
        Shape (k, 2): ``(value, value2)`` of each located point, in the order of ``values2``.
    y_max : ndarray
        Shape (k,): the largest output of the orbit at each point.
    """

    type: str
    points: np.ndarray
    y_max: np.ndarray

    @property
    def x_max(self) -> np.ndarray:
        """0.1 name of ``y_max``, kept for scripts."""
        return self.y_max

    def extra_dict(self) -> dict[str, Any]:
        """The 0.1 key ``x_max`` (documented JSON).

        Returns
        -------
        dict
            ``{"x_max": y_max}``.
        """
        return {"x_max": self.y_max}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Curve:
        """Rebuild the curve from :meth:`to_dict` output, or from a 0.1 file.

        Parameters
        ----------
        data : dict
            Its JSON members.

        Returns
        -------
        Curve
            The curve.
        """
        data = {"y_max": data.get("x_max"), **data}
        return super().from_dict(data)


@dataclass(frozen=True)
class Curves(Result):
    """Result of :func:`two_parameter`: curves of special points in (param, param2).

    Attributes
    ----------
    param, param2 : str
        The continued parameter and the second one.
    values2 : ndarray
        The values of the second parameter.
    curves : tuple of Curve
        Each point a located special point of the branch at that ``value2``.
    branches : tuple of Branch or None
        The one-parameter branch at each ``value2`` (None where it failed).
    message : str
        ``"ok"``, or which values of ``param2`` failed and why.
    """

    kind: ClassVar[str] = "curves"

    param: str
    param2: str
    values2: np.ndarray
    curves: tuple[Curve, ...]
    branches: tuple[Branch | None, ...]
    message: str

    @property
    def params(self) -> dict:
        """The parameters of the first branch computed (``param2`` varies along the curves)."""
        return next((b.params for b in self.branches if b is not None), {})

    @property
    def options(self) -> dict:
        """The continuation options of the first branch computed."""
        return next((b.options for b in self.branches if b is not None), {})


def _link(curves, branch, i, v2, width, types):
    """Add the located special points of ``branch`` (at ``values2[i] = v2``) to ``curves``.

    A point joins the open curve of its type (one with a point at ``i - 1``) whose last point is
    nearest in ``param``, within ``width``; otherwise it starts a new curve.
    """
    for s in branch.special_points:
        if s.type not in types or not s.located:
            continue
        open_ = [c for c in curves if c["type"] == s.type and c["last"] == i - 1]
        near = min(open_, key=lambda c: abs(c["points"][-1][0] - s.value), default=None)
        if near is not None and abs(near["points"][-1][0] - s.value) <= width:
            near["points"].append((s.value, v2))
            near["y_max"].append(s.y_max)
            near["last"] = i
        else:
            curves.append(
                {"type": s.type, "points": [(s.value, v2)], "y_max": [s.y_max], "last": i}
            )


def _branch_at(model, param, values, params, guess, method, multiple, u, options):
    """The starting orbit at ``values[0]`` (from ``guess``) and the branch from it."""
    from gearctl.orbits import find_orbit

    orbit = find_orbit(
        model,
        {**params, param: values[0]},
        method=_method(method),
        multiple=multiple,
        guess=guess,
        u=u,
    )
    branch = continuation(
        model,
        param,
        values,
        params,
        method=method,
        multiple=multiple,
        start=orbit,
        u=u,
        options=options,
    )
    return orbit, branch


def two_parameter(
    model,
    param,
    values,
    param2,
    values2,
    params=None,
    *,
    method=None,
    multiple=1,
    u=None,
    options=None,
    types=("LP", "PD"),
    progress=None,
) -> Curves:
    r"""Curves of folds and period doublings in ``(param, param2)`` by one-parameter locations.

    For each value of ``param2`` (in the given order) the branch in ``param`` over ``values`` is
    continued, starting from the previous value's starting orbit, and its special points are
    located; points of one type are linked into curves by nearest ``param`` value (a point
    joins the curve whose last point is nearest, within 10 % of the interval; otherwise it
    starts a new curve).

    Parameters
    ----------
    model : Model
        The model.
    param : str
        The continued parameter.
    values : (float, float)
        Start and stop of each branch.
    param2 : str
        The second parameter.
    values2 : sequence of float
        Its values (at least two).
    params : dict, optional
        Values of the other parameters, overriding the model's defaults.
    method : Shooting, Collocation or str, optional
        The discretisation (default ``Shooting()``).
    multiple : int
        Orbits of period ``multiple`` x T.
    u : sequence, optional
        Constant inputs.
    options : ContinuationOptions, optional
        Settings of every branch.
    types : tuple of str
        Special point types to collect.
    progress : callable, optional
        ``progress(done, total)`` over the values of ``param2``.

    Returns
    -------
    Curves
        The curves and the branches; ``message`` names the values that failed.
    """
    if param2 not in model.parameter_names or param2 == param:
        raise InputError(
            f"param2: expected a parameter of model {model.name} other than {param!r}, "
            f"got {param2!r}"
        )
    values2 = np.asarray(values2, float).ravel()
    if values2.size < 2:
        raise InputError("values2: give at least two values of the second parameter")
    params = dict(params or {})
    width = 0.1 * abs(values[1] - values[0])
    curves, branches, guess, failed = [], [], None, []
    for i, v2 in enumerate(values2):
        where = {**params, param2: float(v2)}
        try:
            orbit, branch = _branch_at(
                model, param, values, where, guess, method, multiple, u, options
            )
        except NumericalError as exc:
            failed.append(f"{param2} = {v2:g}: {exc}")
            branches.append(None)
            if progress is not None:
                progress(i + 1, values2.size)
            continue
        guess = orbit
        branches.append(branch)
        _link(curves, branch, i, float(v2), width, types)
        if progress is not None:
            progress(i + 1, values2.size)
    return Curves(
        param=param,
        param2=param2,
        values2=values2,
        curves=tuple(
            Curve(type=c["type"], points=np.array(c["points"]), y_max=np.array(c["y_max"]))
            for c in curves
        ),
        branches=tuple(branches),
        message="ok" if not failed else "some values failed: " + "; ".join(failed),
    )
