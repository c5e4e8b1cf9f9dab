r"""The entry function :func:`basins`: the attractor each initial state of a grid settles on.

The grid spans two states of the model (the others share ``x0``), :math:`x_0` at
:math:`t = 0`. Its rows (over the second state) are cut into blocks of about
:data:`BLOCK_CELLS` cells; a block's cells are the lanes of the compiled engine and are settled
together (:func:`~gearctl.global_dynamics.settle.settle`: per-cell convergence, the periodic
attractors identified up to the cyclic shift and refined by shooting, the rest classified by
the largest Lyapunov exponent). The blocks run in order, each starting from the catalogue of
attractors the earlier ones found, so most cells stop as soon as they come near a known
attractor. After each block its labels and the catalogue entries it added are appended to the
checkpoint (:mod:`gearctl.global_dynamics.checkpoint`). The block size depends on the grid only,
so threads, dask tasks and resumed runs give the same labels.

References
----------
Nusse, H. E., Yorke, J. A. (1998). *Dynamics: Numerical Explorations*, 2nd ed., Springer
(basins of attraction computed cell by cell on a grid of initial states).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gearctl import limits
from gearctl._validate import vector, whole
from gearctl.errors import InputError
from gearctl.global_dynamics.catalogue import order
from gearctl.global_dynamics.checkpoint import BasinCheckpoint
from gearctl.global_dynamics.identify import Catalogue
from gearctl.global_dynamics.results import BasinResult
from gearctl.global_dynamics.settle import settle

BLOCK_CELLS = 256
"""Cells per block (whole rows, at least one): the unit of the checkpoint and of the progress."""

DEFAULT_STEPS = 144
"""RK4 steps per excitation period of the cells (the sweeps' default, :func:`gearctl.sweep`)."""

CHUNK = 8
"""Excitation periods per engine call between the convergence tests."""


def _positive(name, value):
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name}: expected a positive number, got {value!r}")
    return v


@dataclass
class _Setup:
    """The validated settings of a basin or catalogue run and its catalogue."""

    model: object
    p: np.ndarray
    u: np.ndarray
    steps: int
    options: dict
    catalogue: Catalogue

    @classmethod
    def build(
        cls, model, params, u, transient, periods, steps, max_period, period_tol, match_tol,
        capture_tol, chaos_tol, chunk=CHUNK,
    ) -> _Setup:  # fmt: skip
        p = model.parameter_values(params)
        uv = vector("u", u, len(model.inputs))
        steps = DEFAULT_STEPS if steps is None else whole("steps_per_period", steps, 2)
        options = {
            "transient": whole("transient", transient, 1),
            "periods": whole("periods", periods, 0),
            "steps_per_period": steps,
            "max_period": whole("max_period", max_period, 1),
            "period_tol": _positive("period_tol", period_tol),
            "match_tol": _positive("match_tol", match_tol),
            "capture_tol": _positive("capture_tol", capture_tol),
            "chaos_tol": _positive("chaos_tol", chaos_tol),
            "chunk": whole("chunk", chunk, 1),
        }
        limits.check("steps_per_period", "steps_per_period", steps)
        work = (options["transient"] + options["periods"]) * steps
        limits.check("rk4_steps", "transient", work, "(transient + periods) x steps_per_period")
        from gearctl.engine import engine

        engine(model)  # compiled (or loaded) before any clock starts
        cat = Catalogue(model, model.parameter_dict(p), uv, options["match_tol"])
        return cls(model, p, uv, steps, options, cat)

    def settle(self, ex, X0):
        """:func:`~gearctl.global_dynamics.settle.settle` of the states ``X0`` (cells, n)."""
        return settle(ex, self.catalogue, X0, self.p, self.u, self.options)


def _grid(model, grid):
    """The two ``(name, values)`` pairs, checked: two different states, two or more finite values."""
    try:
        pairs = [(name, values) for name, values in grid]
    except (TypeError, ValueError):
        raise InputError(
            "grid: expected two (state name, values) pairs, e.g. (('x', xs), ('v', vs))"
        ) from None
    if len(pairs) != 2:
        raise InputError(f"grid: expected two (state name, values) pairs, got {len(pairs)}")
    out = []
    for name, values in pairs:
        if name not in model.state_names:
            raise InputError(
                f"grid: {name!r} is not a state of model {model.name} "
                f"(states: {', '.join(model.state_names)})"
            )
        try:
            v = np.asarray(values, float)
        except (TypeError, ValueError):
            raise InputError(f"grid: {name} needs numbers, got {values!r}") from None
        if v.ndim != 1 or v.size < 2:
            raise InputError(
                f"grid: {name} needs a sequence of two or more values, got shape {v.shape}"
            )
        if not np.isfinite(v).all():
            raise InputError(
                f"grid: {name} has a value that is not finite: {v[~np.isfinite(v)][0]}"
            )
        out.append((str(name), v))
    if out[0][0] == out[1][0]:
        raise InputError(f"grid: the two states must differ, got {out[0][0]!r} twice")
    return tuple(out)


def basins(
    model,
    params: dict | None = None,
    grid=None,
    x0=None,
    transient: int = 200,
    periods: int = 64,
    steps_per_period: int | None = None,
    workers: int = 1,
    scheduler=None,
    checkpoint=None,
    resume: bool = False,
    *,
    u=None,
    max_period: int = 32,
    period_tol: float = 1e-6,
    match_tol: float = 1e-5,
    capture_tol: float = 1e-2,
    chaos_tol: float = 2e-3,
    progress: Callable[[int, int], None] | None = None,
) -> BasinResult:
    r"""The basins of attraction of ``model`` over a grid of initial states (module notes).

    Parameters
    ----------
    model : Model
        The model.
    params : dict, optional
        Parameter values overriding the model's defaults.
    grid : sequence of two (str, array_like)
        ``(("x", xs), ("v", vs))``: two different states and their values (two or more each).
    x0 : sequence, optional
        The state of every cell at :math:`t = 0` outside the two grid states (default zero).
    transient : int
        Most excitation periods a cell may take to settle on a periodic attractor; the cells
        are tested after every :data:`CHUNK` periods and stop once settled.
    periods : int
        Periods of the Lyapunov window of the cells not settled after ``transient``
        (0: no window, such cells are not settled).
    steps_per_period : int, optional
        RK4 steps per excitation period of the cells (default :data:`DEFAULT_STEPS`); the
        refinement always uses :func:`gearctl.find_orbit`'s shooting (256 steps).
    workers : int
        Local threads over the lanes.
    scheduler : str or distributed.Client, optional
        Run the integration on a dask cluster (the same labels).
    checkpoint : str or Path, optional
        JSON-lines file receiving each finished block.
    resume : bool
        Reuse the finished blocks found in ``checkpoint``.
    u : sequence, optional
        Constant inputs (default zero).
    max_period : int
        Largest period :math:`n` recognised by recurrence (:mod:`~gearctl.global_dynamics.cells`).
    period_tol : float
        Relative tolerance of the recurrence (:func:`gearctl.sweeps.detect_period`'s).
    match_tol : float
        Relative tolerance of a match with a catalogued attractor
        (:mod:`~gearctl.global_dynamics.identify`).
    capture_tol : float
        Relative distance within which a cell converging to a stable catalogued attractor is
        captured by it (:mod:`~gearctl.global_dynamics.identify`: at two consecutive tests,
        the distance shrinking by half).
    chaos_tol : float
        Threshold on the largest exponent (:func:`gearctl.sweeps.classify_response`).
    progress : callable, optional
        ``progress(done, total)`` in cells, before the first block and after each.

    Returns
    -------
    BasinResult
        The grid, the attractors (:class:`~gearctl.global_dynamics.Attractor`) and the label of
        every cell; ``success`` is ``False`` when some cells settled on nothing.

    Raises
    ------
    InputError
        A bad grid or option, work beyond a limit of :mod:`gearctl.limits`, or a checkpoint of
        a different run with ``resume``.
    NumericalError
        When a dask cluster is lost mid-run (the finished blocks are in the checkpoint).
    """
    if grid is None:
        raise InputError(
            "grid: expected two (state name, values) pairs, e.g. (('x', xs), ('v', vs))"
        )
    (n1, v1), (n2, v2) = _grid(model, grid)
    limits.check("basin_cells", "grid", v1.size * v2.size, "values1 x values2")
    workers = whole("workers", workers, 1)
    setup = _Setup.build(
        model, params, u, transient, periods, steps_per_period, max_period, period_tol,
        match_tol, capture_tol, chaos_tol,
    )  # fmt: skip
    base = model.state_vector(np.zeros(len(model.states)) if x0 is None else x0)
    i1, i2 = model.state_names.index(n1), model.state_names.index(n2)
    if resume and checkpoint is None:
        raise InputError("resume=True needs checkpoint= (the file of the finished blocks)")
    rows = max(1, BLOCK_CELLS // v1.size)
    blocks = [range(a, min(a + rows, v2.size)) for a in range(0, v2.size, rows)]
    started = time.perf_counter()
    store = None
    if checkpoint is not None:
        store = BasinCheckpoint(checkpoint, _fingerprint(setup, (n1, v1), (n2, v2), base), resume)
    labels = np.full((v2.size, v1.size), -1, int)
    ran = np.zeros((v2.size, v1.size), int)
    cat, total, computed, reused = setup.catalogue, v1.size * v2.size, 0, 0
    try:
        done = dict(store.points) if store is not None else {}
        if progress is not None:
            progress(0, total)
        ex = None
        try:
            for b, rows_b in enumerate(blocks):
                if b in done:
                    got, r, entries = done[b]
                    for i, e in entries:
                        cat.put(i, e)
                    reused += len(got)
                else:
                    if ex is None:
                        from gearctl.sweeps.executor import make_executor

                        ex = make_executor(model, setup.steps, workers, scheduler)
                    X0 = np.tile(base, (len(rows_b) * v1.size, 1))
                    X0[:, i1] = np.tile(v1, len(rows_b))
                    X0[:, i2] = np.repeat(v2[list(rows_b)], v1.size)
                    cat.touched.clear()
                    got, r = setup.settle(ex, X0)
                    computed += len(got)
                    if store is not None:
                        changed = [(i, cat.entries[i]) for i in sorted(cat.touched)]
                        store.append({b: (got, r, changed)})
                labels[rows_b.start : rows_b.stop] = np.reshape(got, (len(rows_b), v1.size))
                ran[rows_b.start : rows_b.stop] = np.reshape(r, (len(rows_b), v1.size))
                if progress is not None:
                    progress(computed + reused, total)
        finally:
            if ex is not None:
                ex.close()
    finally:
        if store is not None:
            store.close()
    found, labels = order(cat, labels)
    unsettled = int((labels < 0).sum())
    message = (
        f"{unsettled} of {total} cells settled on nothing within transient + periods"
        if unsettled
        else "ok"
    )
    return BasinResult(
        model=model.name,
        params=model.parameter_dict(setup.p),
        grid=((n1, v1), (n2, v2)),
        x0=base,
        options=dict(setup.options),
        attractors=found,
        labels=labels,
        periods_run=ran,
        elapsed_s=time.perf_counter() - started,
        computed=computed,
        reused=reused,
        states=tuple(model.state_names),
        success=not unsettled,
        message=message,
    )


def _fingerprint(setup: _Setup, g1, g2, base) -> dict:
    """What defines the numbers of a basin run (the checkpoint's header)."""
    from gearctl import __version__
    from gearctl.sweeps.schedule import model_digest

    return {
        "model": setup.model.name,
        "model_hash": model_digest(setup.model),
        "version": __version__,
        "params": setup.model.parameter_dict(setup.p),
        "grid": [[g1[0], g1[1].tolist()], [g2[0], g2[1].tolist()]],
        "x0": base.tolist(),
        "u": setup.u.tolist(),
        "options": {**setup.options, "block_cells": BLOCK_CELLS},
    }
