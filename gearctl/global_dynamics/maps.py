r"""Two-parameter maps of the response: period, largest Lyapunov exponent and DTE RMS per cell.

A map over :math:`(\lambda, \nu)` (``param`` and ``param2``, e.g. the mesh frequency
:math:`\Omega` and the load :math:`F_m`) is a set of one-parameter brute-force sweeps
(:func:`gearctl.sweeps.sweep`), one per row :math:`\nu_j`, computed as **one** sweep whose
chains are the rows: every cell is a lane of the compiled engine's calls
(:mod:`gearctl.engine`), the rows' cells of a round integrated together, so no Python runs per
cell. Each cell integrates ``transient`` excitation periods, then keeps ``periods`` more, and
records

* the period :math:`n \le` ``max_period`` of the stroboscopic samples
  (:func:`~gearctl.sweeps.detect_period`: the smallest lag with
  :math:`\max_k\|x_{k+n}-x_k\|_\infty \le \mathrm{tol}\cdot\max(1, \max_k\|x_k\|_\infty)`);
* the largest Lyapunov exponent :math:`\lambda_1 = \sum_k \ln|R_k[1,1]| / \sum_k T_k` by the QR
  method of Benettin et al. (1980) on the tangent carried through the same RK4 steps
  (:func:`~gearctl.sweeps.lyapunov_spectrum`);
* the RMS :math:`\sqrt{\int y^2\,dt / \sum_k T_k}` of the output (the DTE) over the kept
  periods (:func:`~gearctl.sweeps.rms_from_quadrature`);
* the response class (:func:`~gearctl.sweeps.classify_response`).

So each cell is the number the one-parameter sweep at that :math:`\nu_j` gives, exactly: the
same plan, the same engine lanes. Maps of this kind are the two-parameter pictures of Wang et
al. (2017) for the gear pair with backlash (period and exponent over mesh frequency and load).

Starts
    ``"fresh"``: every cell starts from the same initial state ``x0`` (cells independent: any
    batch of them is one round). ``"follow"``: along each row the final state of a cell is the
    initial state of the next (the sweep's ``"carry"`` start, a slow sweep up ``param``;
    after a failed cell the row restarts from ``x0``); the rows advance together, one cell
    of every row per round.

Period code
    :attr:`ParameterMap.period` holds :math:`n \ge 1` for a period-:math:`n` response,
    :data:`NOT_PERIODIC` (0) where no period up to ``max_period`` repeats (the cell's
    :attr:`~ParameterMap.kind` tells chaotic, quasi-periodic or long-period) and
    :data:`FAILED` (-1) where the integration blew up.

Curves
    :func:`map_curves` gives the fold (LP) and period-doubling (PD) curves of the period-1
    branch in the map's plane by the two-parameter continuation of
    :func:`gearctl.bifurcation.two_parameter` (the period-1 branch in ``param`` continued at
    each of a few values of ``param2``, its special points located and linked), to draw on the
    maps (:mod:`gearctl.plots.maps`).

Scale out: a 400 x 400 map on a Dask cluster
    The rows are checkpointed as they finish (one JSON line per cell, in the sweep's checkpoint
    format with the model's digest in the header, ``checkpoint=``), ``resume=True`` finishes an
    interrupted map with the numbers of an uninterrupted one, and ``scheduler=`` runs every
    round as tasks on a ``dask.distributed`` cluster with the same numbers as locally::

        dask scheduler                       # on the head node: prints tcp://HEAD:8786
        dask worker tcp://HEAD:8786          # on every node (one thread per core)
        gearctl map wang2017 --param Omega --values 0.5:2.5:400 \
            --param2 Fm --values2 0.02:0.2:400 --scheduler tcp://HEAD:8786 --out map400 --resume

    Each worker compiles the model's engine once (cached on its disk). Cost: wang2017 at the
    defaults (300 + 100 periods of 144 steps per cell) runs about 110 cells per second on one
    core of the development machine (measured on a 41 x 21 map), so the 160 000 cells of a
    400 x 400 map take about 25 core-minutes: about 25 min on one core, 1.5 min on a 16-core
    cluster (plus a few seconds per worker for the first compilation); ``--start follow``
    runs one cell per row per round, so it parallelises over the 400 rows only. Re-running
    the same command after an interruption continues from the checkpoint ``map.jsonl``.

References
----------
Benettin, G., Galgani, L., Giorgilli, A., Strelcyn, J.-M. (1980). Lyapunov characteristic
exponents for smooth dynamical systems and for Hamiltonian systems; a method for computing
all of them. Meccanica 15, 9-30.

Wang, J., Wang, H., Guo, L. (2017). Analysis of nonlinear dynamics and chaos control in gear
transmission system with stochastic perturbation. Mechanika.
"""

from __future__ import annotations

import dataclasses
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from gearctl import limits
from gearctl.errors import InputError, NumericalError
from gearctl.results import _REGISTRY, Result

if TYPE_CHECKING:
    from gearctl.bifurcation.curves import Curves

STARTS = ("fresh", "follow")
"""Values of ``start``: every cell from ``x0``, or carry the state along each row."""
NOT_PERIODIC = 0
"""The period code of a cell with no period up to ``max_period`` (see ``kind``)."""
FAILED = -1
"""The period code of a cell whose integration blew up."""
DEFAULT_STEPS = 144
"""RK4 steps per excitation period when ``steps_per_period`` is not given (the sweep's)."""


def _axis(name: str, axis) -> tuple[str, np.ndarray]:
    """``(parameter, values)`` checked: a name and at least two finite numbers."""
    try:
        pname, values = axis
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected (NAME, values), got {axis!r}") from None
    if not isinstance(pname, str):
        raise InputError(f"{name}: expected a parameter name, got {pname!r}")
    try:
        vals = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected numbers for {pname}, got {values!r}") from None
    which = "values" if name == "param" else "values2"
    if vals.size < 2:
        raise InputError(f"{which}: a map needs at least 2 values of {pname}, got {vals.size}")
    if not np.isfinite(vals).all():
        raise InputError(f"{which}: the values of {pname} must be finite")
    return pname, vals


def _trim(point):
    """A map's cell keeps only its last stroboscopic sample (the checkpoint stays small)."""
    return dataclasses.replace(point, poincare=point.poincare[:, -1:], dte=point.dte[-1:])


def parameter_map(
    model,
    param,
    param2,
    params: dict | None = None,
    *,
    start: str = "fresh",
    x0=None,
    transient: int = 300,
    periods: int = 100,
    steps_per_period: int | None = None,
    max_period: int = 32,
    period_tol: float = 1e-6,
    chaos_tol: float = 2e-3,
    workers: int = 1,
    scheduler=None,
    checkpoint=None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> ParameterMap:
    r"""The period, largest Lyapunov exponent, DTE RMS and class of the response over two parameters.

    Every cell is the point the one-parameter :func:`~gearctl.sweeps.sweep` of ``param`` at
    that value of ``param2`` gives with the same settings (``start="fresh"``: its ``fresh``
    start; ``"follow"``: its ``carry`` start, direction ``up``); see :mod:`gearctl.global_dynamics.maps`.

    Parameters
    ----------
    model : Model or str
        The model (or a built-in model's name or model file).
    param : tuple of (str, sequence of float)
        The first parameter and its values: the columns of the map, the direction followed
        with ``start="follow"``.
    param2 : tuple of (str, sequence of float)
        The second parameter and its values: the rows.
    params : dict, optional
        Values of the other parameters overriding the model's defaults.
    start : {"fresh", "follow"}
        Every cell from ``x0``, or each row's cells in turn from the previous cell's final
        state.
    x0 : sequence of float, optional
        The initial state (default the zero state).
    transient : int
        Excitation periods discarded per cell.
    periods : int
        Excitation periods kept per cell (period detection, exponent, RMS).
    steps_per_period : int, optional
        RK4 steps per excitation period, each split exactly at the contacts (default 144,
        the sweep's: within 1e-7 of an event-aware DOP853 reference on ``wang2017``).
    max_period : int
        Largest period multiple detected.
    period_tol : float
        Tolerance of the period detection (:func:`~gearctl.sweeps.detect_period`).
    chaos_tol : float
        Threshold of :func:`~gearctl.sweeps.classify_response`.
    workers : int
        Local threads.
    scheduler : str or distributed.Client, optional
        Run on a dask cluster instead (the same numbers).
    checkpoint : str or Path, optional
        JSON-lines file receiving every finished cell (the sweep's format, its header naming
        both parameters and their values).
    resume : bool
        Reuse the finished cells found in ``checkpoint``.
    progress : callable, optional
        ``progress(done, total)`` in cells, before the first round and after each.

    Returns
    -------
    ParameterMap
        Arrays of shape ``(len(values2), len(values))``; ``success`` is ``False`` (with a
        ``message``) when some cells blew up.

    Raises
    ------
    InputError
        Unknown parameter, the same parameter twice, fewer than two values of either, values
        out of range, bad settings, more cells than the limit ``map_cells``
        (:mod:`gearctl.limits`), or a checkpoint of another map with ``resume``.
    NumericalError
        When a dask cluster is lost mid-run (the finished cells are in the checkpoint).

    Examples
    --------
    >>> from gearctl.global_dynamics import parameter_map
    >>> m = parameter_map("wang2017", ("Omega", [1.0, 1.5]), ("Fm", [0.05, 0.1]))  # doctest: +SKIP
    >>> m.period  # doctest: +SKIP
    array([[1, 2],
           [1, 1]])
    """
    from gearctl.sweeps.run import execute
    from gearctl.sweeps.schedule import SweepPlan

    started = time.perf_counter()
    if isinstance(model, str | Path):
        from gearctl.model.files import load_model

        model = load_model(model)
    if start not in STARTS:
        raise InputError(f"start: expected one of {', '.join(STARTS)}, got {start!r}")
    name, values = _axis("param", param)
    name2, values2 = _axis("param2", param2)
    limits.check("map_cells", "values2", values.size * values2.size, "values x values2 cells")
    if x0 is not None and np.ndim(x0) != 1:
        raise InputError("x0: a map starts from one initial state (one number per state)")
    options = dict(
        transient=transient,
        periods=periods,
        steps_per_period=DEFAULT_STEPS if steps_per_period is None else steps_per_period,
        start="fresh" if start == "fresh" else "carry",
        direction="up",
        seed=0,
        max_period=max_period,
        period_tol=period_tol,
        chaos_tol=chaos_tol,
    )
    plan = SweepPlan.build(model, name, values, params, x0, options, None, rows=(name2, values2))
    res = execute(
        plan,
        workers=workers,
        scheduler=scheduler,
        checkpoint=checkpoint,
        resume=resume,
        progress=progress,
        trim=_trim,
        started=started,
    )
    shape = (values2.size, values.size)
    cells = np.array(res.points, dtype=object).reshape(shape)  # by row (start), then value
    period = np.array(
        [[FAILED if not q.success else (q.multiple or NOT_PERIODIC) for q in r] for r in cells],
        dtype=int,
    )
    failed = int((period == FAILED).sum())
    message = "ok"
    if failed:
        first = next(q for q in res.points if not q.success)
        message = f"{failed} of {period.size} cells failed: {first.message}"
    return ParameterMap(
        model=model.name,
        param=name,
        values=values,
        param2=name2,
        values2=values2,
        params={k: v for k, v in res.params.items() if k not in (name, name2)},
        x0=plan.x0[0].copy(),
        start=start,
        options={**res.options, "start": start},
        period=period,
        lyapunov=np.array([[q.lyapunov for q in r] for r in cells], dtype=float),
        rms=np.array([[q.rms for q in r] for r in cells], dtype=float),
        kind=np.array([[q.kind for q in r] for r in cells], dtype=str),
        elapsed_s=time.perf_counter() - started,
        computed=res.computed,
        reused=res.reused,
        success=not failed,
        message=message,
    )


@dataclass(frozen=True)
class ParameterMap(Result):
    """Result of :func:`parameter_map`: the response over a grid of two parameters.

    The arrays have shape ``(len(values2), len(values))``: rows over ``param2``, columns
    over ``param`` (``period[j, i]`` is the cell ``param = values[i]``,
    ``param2 = values2[j]``).

    Attributes
    ----------
    model : str
        Name of the model.
    param, param2 : str
        The parameters of the columns and of the rows.
    values, values2 : ndarray
        Their values.
    params : dict
        The other parameters' values.
    x0 : ndarray, shape (n_states,)
        The initial state (of every cell with ``fresh``, of every row with ``follow``).
    start : str
        ``"fresh"`` or ``"follow"``.
    options : dict
        The settings that define the numbers (transient, periods, steps_per_period,
        max_period, period_tol, chaos_tol, start).
    period : ndarray of int
        The period in excitation periods; :data:`NOT_PERIODIC` (0) where none up to
        ``max_period`` was found, :data:`FAILED` (-1) where the integration blew up.
    lyapunov : ndarray
        The largest Lyapunov exponent (NaN where failed).
    rms : ndarray
        The RMS of the output (the DTE) over the kept periods (NaN where failed).
    kind : ndarray of str
        The response class, one of :data:`gearctl.sweeps.KINDS`; on the class, the file
        kind ``"map"`` is :attr:`file_kind`.
    elapsed_s : float
        Wall time of the run.
    computed, reused : int
        Cells computed in this run and read back from the checkpoint.
    curves : tuple of Curve
        LP and PD curves in ``(param, param2)`` attached by :meth:`with_curves` (else empty).
    curves_message : str
        ``"ok"``, or where their continuation failed (empty without curves).
    success : bool
        ``False`` when some cells failed.
    message : str
        ``"ok"``, or how many cells failed and the first one's message.
    """

    file_kind = "map"

    model: str
    param: str
    values: np.ndarray
    param2: str
    values2: np.ndarray
    params: dict
    x0: np.ndarray
    start: str
    options: dict
    period: np.ndarray
    lyapunov: np.ndarray
    rms: np.ndarray
    elapsed_s: float
    kind: np.ndarray  # after the fields without a default: it inherits Result.kind's ("")
    computed: int = 0
    reused: int = 0
    curves: tuple = field(default=())
    curves_message: str = ""
    success: bool = True
    message: str = "ok"

    @property
    def shape(self) -> tuple[int, int]:
        """``(len(values2), len(values))``."""
        return self.period.shape

    @property
    def cells_per_s(self) -> float:
        """Cells computed per second of wall time in this run."""
        return self.computed / self.elapsed_s if self.elapsed_s > 0 else float("nan")

    def classes(self) -> dict[str, int]:
        """How many cells have each response: ``P1``, ``P2``, ..., and the other kinds.

        Returns
        -------
        dict
            Label -> number of cells, periods first (ascending), then ``chaotic``,
            ``quasi-periodic``, ``long-period``, ``failed``.
        """
        count = Counter(
            f"P{p}" if p > 0 else str(k) for p, k in zip(self.period.ravel(), self.kind.ravel())
        )
        periods = sorted((k for k in count if k.startswith("P")), key=lambda k: int(k[1:]))
        return {k: count[k] for k in [*periods, *(k for k in count if not k.startswith("P"))]}

    def summary(self) -> dict[str, Any]:
        """The map in a few plain numbers.

        Returns
        -------
        dict
            Model, parameters and their ranges, shape, start, cell counts per class, the
            range of the largest exponent, elapsed time and cells per second, success.
        """
        lyap = self.lyapunov[np.isfinite(self.lyapunov)]
        return {
            "model": self.model,
            "param": self.param,
            "range": [float(self.values[0]), float(self.values[-1]), int(self.values.size)],
            "param2": self.param2,
            "range2": [float(self.values2[0]), float(self.values2[-1]), int(self.values2.size)],
            "start": self.start,
            "cells": int(self.period.size),
            "classes": self.classes(),
            "lyapunov_range": [float(lyap.min()), float(lyap.max())] if lyap.size else None,
            "elapsed_s": float(self.elapsed_s),
            "computed": int(self.computed),
            "reused": int(self.reused),
            "cells_per_s": float(self.cells_per_s),
            "success": bool(self.success),
            "message": self.message,
        }

    def with_curves(self, curves) -> ParameterMap:
        """The map with the LP and PD curves of :func:`map_curves` attached.

        Parameters
        ----------
        curves : Curves
            The result of :func:`map_curves` (or :func:`gearctl.bifurcation.two_parameter`).

        Returns
        -------
        ParameterMap
            A copy with ``curves`` and ``curves_message`` set.
        """
        return dataclasses.replace(
            self, curves=tuple(curves.curves), curves_message=str(curves.message)
        )

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON values (the ``map.json`` data).

        Returns
        -------
        dict
            Arrays as nested lists (rows over ``values2``), NaN as ``null``; each curve as
            ``{"type", "points": [[param, param2], ...], "y_max"}``.
        """
        out = super().to_dict()
        out["curves"] = [
            {"type": c.type, "points": np.asarray(c.points).tolist(), "y_max": c.y_max.tolist()}
            for c in self.curves
        ]
        from gearctl.io import jsonable

        return jsonable(out)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ParameterMap:
        """Rebuild a map from :meth:`to_dict` output (``map.json``'s data).

        Parameters
        ----------
        data : dict
            The data.

        Returns
        -------
        ParameterMap
            The map (``period`` as int, ``kind`` as str arrays).
        """
        from gearctl.bifurcation.curves import Curve

        fields = {f.name for f in dataclasses.fields(cls)}
        d = {k: v for k, v in data.items() if k in fields}
        for k in ("values", "values2", "x0"):
            d[k] = np.array(d[k], dtype=float)
        d["lyapunov"] = np.array(d["lyapunov"], dtype=float)  # null -> NaN
        d["rms"] = np.array(d["rms"], dtype=float)
        d["period"] = np.array(d["period"], dtype=int)
        d["kind"] = np.array(d["kind"], dtype=str)
        d["curves"] = tuple(
            Curve(
                type=c["type"],
                points=np.array(c["points"], dtype=float).reshape(-1, 2),
                y_max=np.array(c.get("y_max") or [], dtype=float),
            )
            for c in d.get("curves", ())
        )
        return cls(**d)

    def save(self, path, model=None) -> Path:
        """Write the map as a self-describing JSON file (kind ``"map"``; :func:`gearctl.load` reads it).

        Parameters
        ----------
        path : str or Path
            The file to write.
        model : Model, optional
            The model; its citation and source go into the header.

        Returns
        -------
        Path
            The file written.
        """
        import types

        from gearctl.io import header, write_json

        who = model if model is not None else types.SimpleNamespace(name=self.model, meta={})
        params = {
            **self.params,
            self.param: self.values.tolist(),
            self.param2: self.values2.tolist(),
        }
        head = header(self.file_kind, who, params, self.options)
        return write_json(path, {"gearctl": head, "data": self.to_dict()})


_REGISTRY[ParameterMap.file_kind] = ParameterMap  # gearctl.load: the field "kind" is per cell


def map_curves(
    model,
    param,
    param2,
    params: dict | None = None,
    *,
    at: float | None = None,
    samples: int | None = None,
    steps_per_period: int = 256,
    progress: Callable[[int, int], None] | None = None,
) -> Curves:
    r"""The fold (LP) and period-doubling (PD) curves of the period-1 branch over a map's plane.

    The period-1 branch in ``param`` is continued over the map's range (from its last value
    to its first) at the value ``at`` of ``param2`` (default its first value), its special
    points located, and again at ``samples`` values of ``param2`` spread over the map's range
    on each side of ``at``, each branch started from the previous one's orbit
    (:func:`gearctl.bifurcation.two_parameter`: each curve point is a located zero of the
    fold or period-doubling test function, Kuznetsov 2004). Where a continuation fails the
    curves keep what was found and ``message`` says where.

    Parameters
    ----------
    model : Model or str
        The model.
    param, param2 : tuple of (str, sequence of float)
        As in :func:`parameter_map` (only the ranges are used).
    params : dict, optional
        The other parameters.
    at : float, optional
        The value of ``param2`` where the curves start (default ``values2[0]``).
    samples : int, optional
        Values of ``param2`` (at least 2) over the map's range at which the points are
        located (default ``len(values2)``, at most 21).
    steps_per_period : int
        RK4 steps per period of the shooting.
    progress : callable, optional
        ``progress(done, total)`` over the values of ``param2``.

    Returns
    -------
    Curves
        The curves (``Curves.message`` ``"ok"`` or which values of ``param2`` failed).

    Raises
    ------
    InputError
        Bad parameters or ``samples`` below 2.
    NumericalError
        When no period-1 orbit is found at ``at`` (nothing to continue).

    References
    ----------
    Kuznetsov, Y. A. (2004). Elements of Applied Bifurcation Theory, 3rd ed. Springer.
    """
    from gearctl._validate import whole
    from gearctl.bifurcation import two_parameter
    from gearctl.bifurcation.curves import Curve, Curves
    from gearctl.orbits import Shooting

    if isinstance(model, str | Path):
        from gearctl.model.files import load_model

        model = load_model(model)
    name, values = _axis("param", param)
    name2, values2 = _axis("param2", param2)
    samples = whole("samples", min(values2.size, 21) if samples is None else samples, 2)
    lo, hi = float(values2.min()), float(values2.max())
    at = float(values2[0]) if at is None else float(at)
    if not lo <= at <= hi:
        raise InputError(f"at: {at:g} lies outside the map's {name2} range [{lo:g}, {hi:g}]")
    grid = np.linspace(lo, hi, samples)
    up = np.unique(np.r_[at, grid[grid > at]])
    down = np.unique(np.r_[at, grid[grid < at]])[::-1]
    legs = [leg for leg in (up, down) if leg.size >= 2]
    if not legs:
        legs = [np.array([at, hi if hi > at else lo])]
    interval = (float(values[-1]), float(values[0]))
    found, messages, branches = [], [], []
    total = sum(leg.size for leg in legs)
    for n, leg in enumerate(legs):
        before = sum(g.size for g in legs[:n])

        def part(done, _n, before=before):
            if progress is not None:
                progress(before + done, total)

        res = two_parameter(
            model,
            name,
            interval,
            name2,
            leg,
            params,
            method=Shooting(steps_per_period=steps_per_period),
            progress=part,
        )
        if all(b is None for b in res.branches):
            messages.append(res.message)
            continue
        found += list(res.curves)
        branches += list(res.branches)
        if res.message != "ok":
            messages.append(res.message)
    if not branches:
        raise NumericalError(f"curves: no period-1 branch found at {name2} = {at:g}: {messages[0]}")
    curves = tuple(Curve(type=c.type, points=c.points, y_max=c.y_max) for c in found)
    return Curves(
        param=name,
        param2=name2,
        values2=np.r_[tuple(legs)],
        curves=curves,
        branches=tuple(branches),
        message="ok" if not messages else "; ".join(messages),
    )
