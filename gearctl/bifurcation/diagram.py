"""A bifurcation study in one call: a continued branch, optionally its period-doubling
cascade, the two-parameter curves of its special points and a brute-force sweep to compare.

The branch is followed by pseudo-arclength continuation (:func:`gearctl.continuation`);
``switch="PD"`` switches at each period doubling onto the doubled branch and estimates
Feigenbaum's ratios :math:`\\delta_k = (\\lambda_k - \\lambda_{k-1})/(\\lambda_{k+1} - \\lambda_k)`
(:func:`gearctl.bifurcation.cascade`); ``param2`` follows the LP and PD points in a second
parameter (:func:`gearctl.bifurcation.two_parameter`), by default over its value ±25 % in
11 values; ``sweep`` adds a brute-force sweep (:func:`gearctl.sweep`, both directions) over
the same interval.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from gearctl.bifurcation.branch import Branch
from gearctl.bifurcation.curves import Curves, two_parameter
from gearctl.bifurcation.palc import continuation
from gearctl.bifurcation.switching import Cascade, cascade
from gearctl.errors import InputError
from gearctl.results import Result
from gearctl.sweeps.points import SweepResult

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BifurcationStudy(Result):
    """Result of :func:`study`.

    Attributes
    ----------
    model : str
        Model name.
    param : str
        The continued parameter.
    params : dict
        The full parameter set of the first branch.
    branches : tuple of Branch
        The continued branch first, then the period-doubled ones of the cascade.
    cascade : Cascade or None
        The cascade (``switch="PD"``), else None.
    curves : Curves or None
        The two-parameter curves (``param2`` given), else None.
    sweep : SweepResult or None
        The brute-force sweep (``sweep > 0``), else None.
    """

    model: str
    param: str
    params: dict
    branches: tuple[Branch, ...]
    cascade: Cascade | None = None
    curves: Curves | None = None
    sweep: SweepResult | None = None

    @property
    def branch(self) -> Branch:
        """The continued branch (the first of :attr:`branches`)."""
        return self.branches[0]


def _check_name(model, what: str, name: str) -> None:
    if name not in model.parameter_names:
        raise InputError(
            f"{what}: unknown parameter {name!r}; choose from {', '.join(model.parameter_names)}"
        )


def default_values2(model, param2: str, params: dict | None = None) -> list[float]:
    """The default values of the second parameter: its value ±25 %, 11 values.

    Parameters
    ----------
    model : Model
        The model.
    param2 : str
        The second parameter.
    params : dict, optional
        Parameter values overriding the model's defaults.

    Returns
    -------
    list of float
        The 11 values.
    """
    v2 = model.parameter_dict(model.parameter_values(params))[param2]
    if v2 == 0:
        raise InputError(f"values2: {param2} is 0 here; give its values")
    return np.linspace(0.75 * v2, 1.25 * v2, 11).tolist()


def _stages(progress, shares):
    """``stage(k)``: the ``progress`` callable of stage ``k`` of work ``shares[k]``."""
    from gearctl.progress import part

    total = sum(shares)
    return lambda k: part(progress, sum(shares[:k]), shares[k], total)


def study(
    model,
    param: str,
    values: Sequence[float],
    params: dict | None = None,
    *,
    method: Any = None,
    multiple: int = 1,
    options: Any = None,
    switch: str | None = None,
    levels: int = 3,
    param2: str | None = None,
    values2: Sequence[float] | None = None,
    sweep: int = 0,
    progress: Any = None,
) -> BifurcationStudy:
    """Continue periodic orbits in ``param``, with the optional cascade, curves and sweep.

    Parameters
    ----------
    model : Model
        The model.
    param : str
        The continued parameter.
    values : (float, float)
        ``(start, stop)``: start at ``start``, follow the branch until it leaves the interval.
    params : dict, optional
        Parameter values overriding the model's defaults.
    method : Shooting or Collocation, optional
        The orbit discretisation (default shooting).
    multiple : int
        Orbits of period ``multiple`` T.
    options : ContinuationOptions, optional
        Step control and limits of the continuation.
    switch : {None, "PD"}
        ``"PD"``: switch at the period doublings onto the doubled branches (a cascade).
    levels : int
        With ``switch="PD"``: the number of cascade levels.
    param2 : str, optional
        A second parameter: follow the LP and PD points in (``param``, ``param2``).
    values2 : sequence of float, optional
        Values of ``param2`` (default :func:`default_values2`: ±25 %, 11 values).
    sweep : int
        Number of values of a brute-force sweep over the interval (0: none).
    progress : callable, optional
        ``progress(done, total)`` over the whole study, in per mille of a branch's work:
        the branch counts 1, the cascade ``levels``, the curves one per value of ``param2``
        and the sweep 1 (:func:`gearctl.progress.part`).

    Returns
    -------
    BifurcationStudy
        The branches, cascade, curves and sweep.
    """
    _check_name(model, "param", param)
    if param2 is not None:
        _check_name(model, "param2", param2)
    if switch not in (None, "PD"):
        raise InputError(f"switch: expected None or 'PD', got {switch!r}")
    values2 = default_values2(model, param2, params) if param2 and values2 is None else values2
    common = {"method": method, "options": options}
    shares = [1, levels if switch == "PD" else 0, len(values2) if param2 else 0, int(sweep > 0)]
    stage = _stages(progress, shares)
    branch = continuation(
        model, param, values, params, multiple=multiple, progress=stage(0), **common
    )
    log.info("branch in %s: %d points, end: %s", param, len(branch.points), branch.end_reason)
    casc = None
    if switch == "PD":  # the cascade reports when it ends
        casc = cascade(model, param, values, params, levels=levels, start=branch, **common)
        if progress is not None:
            stage(1)(1, 1)
    curves = None
    if param2:
        curves = two_parameter(
            model,
            param,
            values,
            param2,
            values2,
            params,
            multiple=multiple,
            progress=stage(2),
            **common,
        )
    brute = None
    if sweep:
        from gearctl.sweeps import sweep as brute_force

        grid = np.linspace(min(values), max(values), sweep)
        brute = brute_force(
            model,
            param,
            grid,
            params,
            direction="both",
            transient=200,
            periods=32,
            progress=stage(3),
        )
    branches = tuple(casc.branches) if casc is not None else (branch,)
    return BifurcationStudy(
        model=model.name,
        param=param,
        params=dict(branch.params),
        branches=branches,
        cascade=casc,
        curves=curves,
        sweep=brute,
    )
