r"""Per-cell convergence tests on the stroboscopic samples of many trajectories at once.

The cells of a basin grid advance together, as lanes of the compiled engine
(:mod:`gearctl.engine`), a chunk of excitation periods per call; between calls these
vectorised tests decide which cells have settled, so a settled cell stops early and Python
never runs inside a period.

Recurrence (:func:`recurrence`)
    With :math:`x_k` the last samples :math:`x(kT)` of a cell, the cell repeats every
    :math:`n` periods when, over its last :math:`2n + 2` samples,

    .. math:: \max_k \|x_{k+n} - x_k\|_\infty \le \mathrm{tol}\cdot\max(1, \max_k\|x_k\|_\infty),

    the criterion of :func:`gearctl.sweeps.detect_period` on a window of two cycles and two
    samples more; the smallest such :math:`n \le n_{max}` is its period.

Divergence (:func:`diverged`)
    A sample that is not finite or above :data:`gearctl.simulation.BLOWUP` (1e12), or an
    engine blow-up status.

Running away (:func:`running_away`)
    A cell still growing slowly after the transient (a weakly unstable response, far from
    the blow-up level) has a positive largest Lyapunov exponent :math:`\lambda_1` like a
    chaotic one, but its state grows with its tangent: over a window of samples
    :math:`x_k = x(t_k)`, :math:`t_k = kT`, the least-squares slope

    .. math:: s = \frac{\sum_k (t_k - \bar t)(\ell_k - \bar\ell)}{\sum_k (t_k - \bar t)^2},
              \qquad \ell_k = \ln\|x_k\|_\infty,

    is at least :math:`\lambda_1 / 2` and :math:`e^{s (t_{K-1} - t_0)} \ge 2`: the state at
    least doubles. A chaotic attractor is bounded, its slope only noise (below
    :math:`2\cdot10^{-3}` for the ``wang2017`` chaos, :math:`\lambda_1 \approx 0.1`).
"""

from __future__ import annotations

import numpy as np

from gearctl.simulation import BLOWUP


def recurrence(history: np.ndarray, have: int, max_period: int, tol: float) -> np.ndarray:
    r"""The period of each cell's recent samples, 0 where none repeats.

    Parameters
    ----------
    history : ndarray, shape (cells, H, n_states)
        The last ``H`` samples of each cell, oldest first.
    have : int
        How many of them are filled (the last ``have``).
    max_period : int
        Largest period :math:`n_{max}` tried (each needs :math:`2n + 2` samples).
    tol : float
        Relative tolerance of the repetition (see the module notes).

    Returns
    -------
    ndarray of int, shape (cells,)
        The smallest :math:`n` that repeats, 0 where none does.
    """
    cells, H, _ = history.shape
    found = np.zeros(cells, int)
    for n in range(1, int(max_period) + 1):
        w = 2 * n + 2
        if w > min(have, H):
            break
        open_ = found == 0
        if not open_.any():
            break
        win = history[open_, H - w :]
        scale = tol * np.maximum(1.0, np.abs(win).max(axis=(1, 2)))
        gaps = np.abs(win[:, n:] - win[:, :-n]).max(axis=(1, 2))
        hit = np.flatnonzero(open_)[gaps <= scale]
        found[hit] = n
    return found


def diverged(samples: np.ndarray, status: np.ndarray) -> np.ndarray:
    """Which cells diverged in a chunk.

    Parameters
    ----------
    samples : ndarray, shape (cells, k, n_states)
        The chunk's samples.
    status : ndarray, shape (cells,)
        The engine's status (1: blow-up).

    Returns
    -------
    ndarray of bool, shape (cells,)
        True where a sample is not finite or above 1e12, or the engine reported a blow-up.
    """
    bad = ~np.isfinite(samples).all(axis=(1, 2))
    with np.errstate(invalid="ignore"):
        big = (np.abs(np.nan_to_num(samples, nan=0.0)) > BLOWUP).any(axis=(1, 2))
    return bad | big | (np.asarray(status) == 1)


def running_away(window: np.ndarray, period: float, rate: float) -> bool:
    r"""Whether a window of samples grows with its largest Lyapunov exponent (module notes).

    Parameters
    ----------
    window : ndarray, shape (K, n_states)
        Consecutive samples :math:`x(kT)`, :math:`K \ge 2`.
    period : float
        :math:`T`.
    rate : float
        The window's largest exponent :math:`\lambda_1` (positive).

    Returns
    -------
    bool
        True when the slope :math:`s` of :math:`\ln\|x_k\|_\infty` is at least
        :math:`\lambda_1 / 2` and the state at least doubles over the window.
    """
    ell = np.log(np.maximum(np.abs(window).max(axis=1), np.finfo(float).tiny))
    t = period * np.arange(len(window))
    t = t - t.mean()
    s = float(t @ (ell - ell.mean()) / (t @ t))
    return s >= rate / 2 and s * (t[-1] - t[0]) >= np.log(2.0)
