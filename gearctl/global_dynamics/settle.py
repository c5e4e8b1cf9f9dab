r"""Integrate a batch of initial states until each has settled on an attractor, and label it.

All cells of the batch start at :math:`t = 0` and advance together, ``chunk`` excitation
periods per engine call (:meth:`gearctl.sweeps.executor.LocalExecutor.samples`, local
threads or dask tasks). After every call, for the cells still open:

1. a cell that diverged (:func:`~gearctl.global_dynamics.cells.diverged`) is labelled
   divergent;
2. a cell whose last sample lies on a stable catalogued periodic attractor (to
   ``match_tol``), or has been captured by one (within ``capture_tol`` of it at two
   consecutive tests, the distance shrinking by :data:`~gearctl.global_dynamics.identify.CONTRACTION`;
   :mod:`~gearctl.global_dynamics.identify`), takes its label;
3. a cell whose samples repeat every :math:`n \le` ``max_period`` periods
   (:func:`~gearctl.global_dynamics.cells.recurrence`) gives a cycle, merged with the
   catalogue or refined by shooting into a new attractor.

The cells still open after ``transient`` periods are integrated ``periods`` more with the
tangent, and classified by their largest Lyapunov exponent
(:mod:`gearctl.global_dynamics.identify`); a positive exponent whose state grows with it is
divergence, not chaos (:func:`~gearctl.global_dynamics.cells.running_away`). The labels depend only on the batch and the
catalogue it starts from, never on how the lanes are split over threads or tasks.
"""

from __future__ import annotations

import numpy as np

from gearctl.global_dynamics.cells import diverged, recurrence, running_away
from gearctl.global_dynamics.identify import CONTRACTION, Catalogue
from gearctl.sweeps.analysis import classify_response, detect_period, lyapunov_spectrum

NOT_SETTLED = -1
"""The label of a cell that settled on nothing."""


def settle(
    ex, cat: Catalogue, X0: np.ndarray, p: np.ndarray, u: np.ndarray, options: dict
) -> tuple[np.ndarray, np.ndarray]:
    """Labels of a batch of initial states (catalogue indices, -1 not settled).

    Parameters
    ----------
    ex : LocalExecutor or DaskExecutor
        Where the lanes run (:mod:`gearctl.sweeps.executor`).
    cat : Catalogue
        The attractors known so far; new ones are added to it.
    X0 : ndarray, shape (cells, n_states)
        The initial states at :math:`t = 0`.
    p : ndarray, shape (n_params,)
        The parameters.
    u : ndarray, shape (n_inputs,)
        The inputs.
    options : dict
        ``transient``, ``periods``, ``chunk``, ``max_period``, ``period_tol``, ``capture_tol``,
        ``chaos_tol``.

    Returns
    -------
    labels : ndarray of int, shape (cells,)
        Catalogue index of each cell's attractor, -1 where it settled on nothing.
    periods_run : ndarray of int, shape (cells,)
        Excitation periods integrated per cell.
    """
    o = options
    cells, n = X0.shape
    labels = np.full(cells, NOT_SETTLED, int)
    ran = np.zeros(cells, int)
    H = 2 * int(o["max_period"]) + 2
    history = np.full((cells, H, n), np.nan)
    open_ = np.arange(cells)
    x = np.asarray(X0, float).copy()
    near = np.full(cells, -1, int)  # the nearest stable attractor at the last test
    dist = np.full(cells, np.inf)  # and the distance to it
    have = 0
    while open_.size and have < o["transient"]:
        k = int(min(o["chunk"], o["transient"] - have))
        S, status = ex.samples(x[open_].T, p, u, k)
        have += k
        ran[open_] = have
        history[open_] = np.concatenate([history[open_], S], axis=1)[:, -H:]
        x[open_] = S[:, -1]
        decided = np.zeros(open_.size, bool)
        bad = diverged(S, status)
        if bad.any():
            labels[open_[bad]] = cat.divergent()
        failed = (np.asarray(status) == 2) & ~bad  # the engine gave up (too many events): -1
        decided |= bad | failed
        live = ~decided
        hit = np.full(open_.size, -1, int)
        c = open_[live]
        owner, d = cat.nearest(x[c])
        on = d <= cat.match_tol
        captured = (owner == near[c]) & (d <= o["capture_tol"]) & (d <= CONTRACTION * dist[c])
        hit[live] = np.where(on | captured, owner, -1)
        near[c], dist[c] = owner, d
        labels[open_[hit >= 0]] = hit[hit >= 0]
        decided |= hit >= 0
        live = ~decided
        periods = np.zeros(open_.size, int)
        periods[live] = recurrence(history[open_[live]], have, o["max_period"], o["period_tol"])
        for j in np.flatnonzero(periods):  # few: each new cycle is refined once, then matched
            labels[open_[j]] = cat.cycle(history[open_[j], H - periods[j] :])
        decided |= periods > 0
        open_ = open_[~decided]
    if open_.size and o["periods"] >= 2:
        _classify(ex, cat, x, open_, labels, p, u, o)
        ran[open_] += o["periods"]
    return labels, ran


def _classify(ex, cat, x, open_, labels, p, u, o) -> None:
    """The Lyapunov window of the cells still open, and their labels (in place)."""
    K, n_p = int(o["periods"]), len(p)
    C = open_.size
    Pk = np.broadcast_to(np.asarray(p, float)[:, None], (n_p, C * K))
    X, _, L = ex.run(x[open_].T, np.zeros((n_p, 0)), np.ascontiguousarray(Pk), u)
    T = np.full(K, cat.model.excitation_period(p))
    for j, c in enumerate(open_):
        W = X[:, j * K : (j + 1) * K]
        if not np.isfinite(W).all() or diverged(W.T[None], np.zeros(1))[0]:
            labels[c] = cat.divergent()
            continue
        hit = int(cat.match(W[:, -1][None])[0])
        if hit >= 0:
            labels[c] = hit
            continue
        m = detect_period(W, o["max_period"], o["period_tol"])
        if m is not None:
            labels[c] = cat.cycle(W[:, K - m :].T)
            continue
        lam = float(lyapunov_spectrum(L[:, j], T)[0])
        if lam > o["chaos_tol"] and running_away(W.T, T[0], lam):
            labels[c] = cat.divergent()  # unbounded, not chaotic
            continue
        kind = classify_response(None, lam, o["chaos_tol"])
        period = None
        if kind == "long-period":
            period = detect_period(W, K // 2, o["period_tol"])
            if period is None:
                continue  # stable but still converging: not settled
        if kind == "failed":
            continue
        labels[c] = cat.cloud(kind, W.T, lam, period)
