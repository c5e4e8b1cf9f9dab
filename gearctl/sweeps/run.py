"""The entry function :func:`sweep`: plan the columns, execute them round by round, record the points.

For every round of columns (:mod:`gearctl.sweeps.schedule`) the executor
(:mod:`gearctl.sweeps.executor`) integrates the transient and the kept periods in the
compiled engine; the output and the period of every kept period come from the model's
mapped Functions, and :mod:`gearctl.sweeps.analysis` turns each column's samples,
quadratures and QR logarithms into a :class:`~gearctl.sweeps.SweepPoint`. Each round's
points are appended to the checkpoint (:mod:`gearctl.sweeps.checkpoint`) before the next
round starts, and ``progress(done, total)`` is called after it.
"""

from __future__ import annotations

import dataclasses
import logging
import os
import time
from collections.abc import Callable

import numpy as np

from gearctl import limits
from gearctl._validate import whole
from gearctl.engine import along
from gearctl.errors import InputError
from gearctl.simulation import BLOWUP
from gearctl.sweeps.analysis import (
    classify_response,
    detect_period,
    lyapunov_spectrum,
    rms_from_quadrature,
)
from gearctl.sweeps.checkpoint import Checkpoint
from gearctl.sweeps.executor import make_executor
from gearctl.sweeps.points import SweepPoint, SweepResult
from gearctl.sweeps.schedule import Column, SweepPlan

log = logging.getLogger(__name__)


def sweep(
    model,
    param: str,
    values,
    params: dict | None = None,
    *,
    direction: str = "up",
    start: str = "carry",
    x0=None,
    transient: int = 300,
    periods: int = 100,
    steps_per_period: int = 144,
    stochastic=None,
    seed: int = 0,
    max_period: int = 32,
    period_tol: float = 1e-6,
    chaos_tol: float = 2e-3,
    workers: int | None = None,
    scheduler=None,
    checkpoint=None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    r"""Sweep parameter ``param`` of ``model`` over ``values`` (see :mod:`gearctl.sweeps`).

    Parameters
    ----------
    model : Model
        The model.
    param : str
        The swept parameter.
    values : sequence of float
        Its values, in sweep order for ``up`` (``down`` runs them reversed).
    params : dict, optional
        Values of the other parameters overriding the model's defaults.
    direction : {"up", "down", "both"}
        Sweep direction(s).
    start : {"carry", "fresh"}
        Carry each value's final state into the next, or start every value from ``x0``.
    x0 : sequence or 2-D sequence, optional
        One initial state or several (rows); default the zero state.
    transient : int
        Excitation periods discarded per value.
    periods : int
        Excitation periods kept per value (samples, RMS, Lyapunov exponents).
    steps_per_period : int
        RK4 steps per excitation period, each split exactly at the contacts
        (:mod:`gearctl.engine`). The default 144 keeps the stroboscopic samples of
        ``wang2017`` within 1e-7 of an event-aware DOP853 reference over Omega = 0.5..2.5
        (the error falls like :math:`h^4`); raise it for slower or stiffer models.
    stochastic : dict or "model", optional
        ``{name: (sigma, bound)}`` or ``{name: {"sigma": s, "bound": b}}``; ``"model"``
        takes the model file's ``[stochastic]`` table.
    seed : int
        Seed of the perturbations.
    max_period : int
        Largest period multiple detected (:func:`~gearctl.sweeps.detect_period`).
    period_tol : float
        Tolerance of the period detection.
    chaos_tol : float
        Threshold of :func:`~gearctl.sweeps.classify_response`.
    workers : int, optional
        Local threads (default: every core).
    scheduler : str or distributed.Client, optional
        Run on a dask cluster instead.
    checkpoint : str or Path, optional
        JSON-lines file receiving each finished value.
    resume : bool
        Reuse the finished values found in ``checkpoint``.
    progress : callable, optional
        ``progress(done, total)`` before the first round and after each round.

    Returns
    -------
    SweepResult
        The points; ``success`` is ``False`` (with a ``message``) when some values blew up.

    Raises
    ------
    InputError
        Bad arguments, work beyond a limit of :mod:`gearctl.limits`, or a checkpoint of a
        different sweep with ``resume``.
    """
    started = time.perf_counter()
    options = dict(
        transient=transient,
        periods=periods,
        steps_per_period=steps_per_period,
        start=start,
        direction=direction,
        seed=seed,
        max_period=max_period,
        period_tol=period_tol,
        chaos_tol=chaos_tol,
    )
    if hasattr(values, "__len__"):
        limits.check("sweep_values", "values", len(values))
    plan = SweepPlan.build(model, param, values, params, x0, options, stochastic)
    return execute(
        plan,
        workers=workers,
        scheduler=scheduler,
        checkpoint=checkpoint,
        resume=resume,
        progress=progress,
        started=started,
    )


def execute(
    plan: SweepPlan,
    *,
    workers: int | None = None,
    scheduler=None,
    checkpoint=None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    trim: Callable[[SweepPoint], SweepPoint] | None = None,
    started: float | None = None,
) -> SweepResult:
    """Run a planned sweep (the second half of :func:`sweep`, shared with the two-parameter map).

    Parameters
    ----------
    plan : SweepPlan
        What to compute.
    workers, scheduler, checkpoint, resume, progress
        As in :func:`sweep`.
    trim : callable, optional
        ``trim(point)`` replaces each computed point before it is recorded and checkpointed
        (a map keeps only its last samples); it must keep ``final``, ``success`` and the
        numbers the caller reads.
    started : float, optional
        ``time.perf_counter()`` at the start of the call (default now).

    Returns
    -------
    SweepResult
        As :func:`sweep`'s.

    Raises
    ------
    InputError
        Work beyond a limit of :mod:`gearctl.limits`, or a checkpoint of a different sweep
        with ``resume``.
    """
    started = time.perf_counter() if started is None else started
    model, param = plan.model, plan.param
    o, points = plan.options, len(plan.x0) * len(plan.directions) * len(plan.values)
    arg = "periods" if o.periods > points else "values"
    limits.check("simulation_samples", arg, points * o.periods, "points x periods")
    arg, work = "transient" if o.transient > o.periods else "periods", o.transient + o.periods
    limits.check("rk4_steps", arg, work * o.steps_per_period, "(transient + periods) x steps")
    workers = whole("workers", workers if workers is not None else (os.cpu_count() or 1), 1)
    if resume and checkpoint is None:
        raise InputError("resume=True needs checkpoint= (the file of the finished values)")
    store = Checkpoint(checkpoint, plan.fingerprint(), resume) if checkpoint is not None else None
    try:
        done = dict(store.points) if store is not None else {}
        reused = len(done)
        computed = _execute(plan, done, store, workers, scheduler, progress, trim)
    finally:
        if store is not None:
            store.close()
    log.debug("%s sweep of %s: %d values computed, %d reused", model.name, param, computed, reused)
    return _result(plan, done, computed, reused, time.perf_counter() - started)


def _execute(plan, done, store, workers, scheduler, progress, trim=None) -> int:
    """Compute every pending column round by round into ``done``; the number computed."""
    total = len(plan.chains) * len(plan.values)
    left = len(plan.pending(done))
    if progress is not None:
        progress(total - left, total)
    if not left:
        return 0
    computed = 0
    with make_executor(plan.model, plan.options.steps_per_period, workers, scheduler) as ex:
        for batch in plan.rounds(done, ex.batch()):
            new = _round(plan, ex, batch)
            if trim is not None:
                new = {k: trim(q) for k, q in new.items()}
            done.update(new)
            if store is not None:
                store.append(new)
            computed += len(new)
            if progress is not None:
                progress(total - left + computed, total)
    return computed


def _round(plan: SweepPlan, ex, batch: list[Column]) -> dict:
    """Integrate one round of columns and analyse each: its points by ``(chain, start, index)``."""
    N, K = plan.options.transient, plan.options.periods
    P = [plan.parameters(c, s, i) for c, s, i, _ in batch]
    X0 = np.array([x for *_, x in batch]).T
    Pt = np.hstack([p[:, :N] for p in P])
    Pk = np.hstack([p[:, N:] for p in P])
    X, Q, L = ex.run(X0, Pt, Pk, np.zeros(len(plan.model.inputs)))
    Y = along(plan.model, "output", X.shape[1], 0.0, X, Pk)[0].ravel()
    T = along(plan.model, "period", X.shape[1], Pk)[0].ravel()
    out = {}
    for j, (c, s, i, _) in enumerate(batch):
        kept = slice(j * K, (j + 1) * K)
        out[c, s, i] = _point(plan, c, s, i, X[:, kept], Q[0, kept], L[:, j], Y[kept], T[kept])
    return out


def _point(plan, chain, s, i, X, Q, L, y, T) -> SweepPoint:
    """The point of one column from its samples ``X``, quadratures ``Q``, QR logs ``L``, DTE ``y``, periods ``T``."""
    value = float(plan.values[i])
    direction = "up" if chain == "fresh" else chain
    if not (np.isfinite(X).all() and np.isfinite(L).all() and np.abs(X).max() < BLOWUP):
        n, K = X.shape
        log.debug("blow-up at %s = %g (chain %s, initial state %d)", plan.param, value, chain, s)
        return SweepPoint(
            value=value,
            direction=direction,
            start=s,
            poincare=np.full((n, K), np.nan),
            dte=np.full(K, np.nan),
            rms=np.nan,
            multiple=None,
            exponents=np.full(n, np.nan),
            final=np.full(n, np.nan),
            kind="failed",
            success=False,
            message=f"blow-up at {plan.param} = {value:g} (state over 1e12 or NaN)",
        )
    opts = plan.options
    exponents = lyapunov_spectrum(L, T)
    multiple = detect_period(X, opts.max_period, opts.period_tol)
    kind = classify_response(multiple, float(exponents[0]), opts.chaos_tol)
    rms = rms_from_quadrature(Q, T)
    return SweepPoint(value, direction, s, X, y, rms, multiple, exponents, X[:, -1].copy(), kind)


def _result(plan: SweepPlan, done: dict, computed: int, reused: int, elapsed: float) -> SweepResult:
    """Gather the points by initial state and direction into the result."""
    fresh = plan.options.start == "fresh"
    points = []
    for s in range(len(plan.x0)):
        for d in plan.directions:
            for i in plan.order(d):
                q = done["fresh" if fresh else d, s, i]
                points.append(q if q.direction == d else dataclasses.replace(q, direction=d))
    failed = [q for q in points if not q.success]
    message = (
        f"{len(failed)} of {len(points)} points failed: {failed[0].message}" if failed else "ok"
    )
    return SweepResult(
        model=plan.model.name,
        param=plan.param,
        values=plan.values,
        params=plan.model.parameter_dict(plan.base),
        x0=plan.x0,
        options=plan.options.as_dict(),
        points=tuple(points),
        computed=computed,
        reused=reused,
        elapsed_s=elapsed,
        states=tuple(plan.model.state_names),
        success=not failed,
        message=message,
    )
