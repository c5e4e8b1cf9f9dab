r"""What one swept value's kept periods say: period, Lyapunov spectrum, RMS, response class.

Period detection (:func:`detect_period`)
    With :math:`x_k` the stroboscopic samples :math:`x(kT)` of the kept periods
    (:math:`k = 1, \dots, M`), the response repeats every :math:`n` excitation periods when
    :math:`n` is the smallest lag :math:`1 \le n \le \min(n_{max}, M/2)` with

    .. math:: \max_k \|x_{k+n} - x_k\|_\infty \le \mathrm{tol}\cdot\max(1, \max_k \|x_k\|_\infty).

    The default tolerance :math:`10^{-6}` works because the integrator's error repeats
    identically every period, so a settled orbit repeats to round-off, while the points of a
    real period-:math:`n` orbit lie far more than that apart.

Lyapunov exponents (:func:`lyapunov_spectrum`)
    The QR method of Benettin et al. (1980) and Wolf et al. (1985): with :math:`M_k` the
    monodromy matrix of kept period :math:`k` (duration :math:`T_k`), the tangent basis is
    re-orthonormalised after every period, :math:`M_k Q_{k-1} = Q_k R_k`, and

    .. math:: \lambda_i = \frac{\sum_k \ln |R_k[i,i]|}{\sum_k T_k}

    in the model's time unit, largest first. For :math:`x'' + 2\zeta x' + k(t) f(x) = F(t)`
    the sum of the exponents is exactly :math:`-2\zeta` (Liouville's formula).
    The backlash's dead zone :math:`f(x)` is continuous and piecewise linear, so the
    saltation matrix at a contact or separation is the identity, and the tangent carried
    through the event-split RK4 steps (:mod:`gearctl.sweeps.executor`) is the tangent
    dynamics to the integrator's accuracy.

Finite-time uncertainty (:func:`finite_time_lyapunov`)
    An exponent from :math:`M` kept periods is a finite-time estimate. From the logarithms
    :math:`\ell_k = \ln|R_k[i,i]|` of each period (or of each segment of a few periods),
    the running estimate :math:`\lambda(m) = \sum_{k\le m}\ell_k / \sum_{k\le m}T_k` shows
    its convergence, and the standard error over :math:`B` contiguous blocks,
    :math:`s_B/\sqrt{B}` with :math:`s_B` the sample standard deviation of the block
    exponents (the batch-means estimate of a time average's error; Flyvbjerg & Petersen
    1989), its uncertainty, valid when a block is long compared with the correlation time of
    :math:`\ell_k`. The spread of :math:`\lambda(m)` over the last half of the run is a
    second, cruder measure.

RMS (:func:`rms_from_quadrature`)
    :math:`\sqrt{\int y^2\,dt / \sum_k T_k}` over the kept periods, from the quadrature of
    :math:`y^2` integrated alongside the state.

Classification (:func:`classify_response`)
    ``periodic`` when a period was found; otherwise by the largest exponent
    :math:`\lambda_1` against ``chaos_tol`` (default 0.002): ``chaotic`` when
    :math:`\lambda_1 > \mathrm{chaos\_tol}`, ``quasi-periodic`` when
    :math:`|\lambda_1| \le \mathrm{chaos\_tol}`, ``long-period`` when
    :math:`\lambda_1 < -\mathrm{chaos\_tol}` (a stable response with no period up to
    ``max_period`` at the tolerance: a longer period, a transient not yet settled, or, with
    noise, point clouds wider than the tolerance); ``failed`` when :math:`\lambda_1` is not
    finite. This classifies the long-run response of a simulation; the stability of a
    periodic orbit from its Floquet multipliers is :mod:`gearctl.orbits.floquet`.

References
----------
Benettin, G., Galgani, L., Giorgilli, A., Strelcyn, J.-M. (1980). Lyapunov characteristic
exponents for smooth dynamical systems and for Hamiltonian systems; a method for computing
all of them. Meccanica 15, 9-30.

Flyvbjerg, H., Petersen, H. G. (1989). Error estimates on averages of correlated data.
J. Chem. Phys. 91, 461-466.

Wolf, A., Swift, J. B., Swinney, H. L., Vastano, J. A. (1985). Determining Lyapunov
exponents from a time series. Physica D 16, 285-317.
"""

import math
from dataclasses import dataclass

import numpy as np

from gearctl.errors import InputError

KINDS = ("periodic", "long-period", "quasi-periodic", "chaotic", "failed")
"""The values of :attr:`SweepPoint.kind <gearctl.sweeps.SweepPoint.kind>`."""


def detect_period(poincare: np.ndarray, max_period: int = 32, tol: float = 1e-6) -> int | None:
    r"""The period of a sampled response as a multiple of the excitation period.

    Parameters
    ----------
    poincare : array_like, shape (n_states, M)
        Stroboscopic samples, one column per kept period.
    max_period : int
        Largest multiple tried (lags are also limited to ``M // 2``).
    tol : float
        Relative tolerance of the repetition (see the module notes).

    Returns
    -------
    int or None
        The smallest :math:`n` with :math:`\max_k\|x_{k+n}-x_k\|_\infty \le
        \mathrm{tol}\cdot\max(1, \max_k\|x_k\|_\infty)`, or ``None`` when no lag repeats
        (or a sample is not finite).
    """
    X = np.asarray(poincare, float)
    X = X.reshape(-1, X.shape[-1])
    if not np.isfinite(X).all():
        return None
    M = X.shape[1]
    lags = np.arange(1, min(int(max_period), M // 2) + 1)
    if not lags.size:
        return None
    scale = tol * max(1.0, float(np.abs(X).max(initial=0.0)))
    if float(np.abs(X[:, 1:] - X[:, :-1]).max()) <= scale:  # the common case first
        return 1
    k = np.arange(M)
    later = k[None, :] + lags[:, None]  # lags x samples: index k + n (masked past the end)
    gaps = np.abs(X[:, np.minimum(later, M - 1)] - X[:, None, :])
    gaps = np.where(later < M, gaps, 0.0).max(axis=(0, 2))  # max_k |x_{k+n} - x_k| per lag n
    found = np.flatnonzero(gaps <= scale)
    return int(lags[found[0]]) if found.size else None


def classify_response(multiple: int | None, lyapunov: float, chaos_tol: float = 2e-3) -> str:
    """The class of a long-run response, one of :data:`KINDS`.

    Parameters
    ----------
    multiple : int or None
        The period found by :func:`detect_period`, in excitation periods.
    lyapunov : float
        The largest Lyapunov exponent.
    chaos_tol : float
        Threshold on the exponent between chaotic, quasi-periodic and long-period.

    Returns
    -------
    str
        ``"periodic"`` when ``multiple`` is given, else ``"chaotic"``, ``"quasi-periodic"``,
        ``"long-period"`` by the exponent, or ``"failed"`` when it is not finite.
    """
    if multiple is not None:
        return "periodic"
    if not math.isfinite(lyapunov):
        return "failed"
    if lyapunov > chaos_tol:
        return "chaotic"
    return "quasi-periodic" if lyapunov >= -chaos_tol else "long-period"


def lyapunov_spectrum(log_sums: np.ndarray, durations: np.ndarray) -> np.ndarray:
    r"""Lyapunov exponents from the accumulated logarithms of the QR re-orthonormalisations.

    Parameters
    ----------
    log_sums : array_like, shape (n_states,)
        :math:`\sum_k \ln|R_k[i,i]|` over the kept periods.
    durations : array_like, shape (M,)
        The kept periods' durations :math:`T_k`.

    Returns
    -------
    ndarray, shape (n_states,)
        :math:`\lambda_i = \sum_k \ln|R_k[i,i]| / \sum_k T_k`, largest first.
    """
    return np.sort(np.ravel(log_sums) / float(np.sum(durations)))[::-1]


def rms_from_quadrature(quadrature: np.ndarray, durations: np.ndarray) -> float:
    r"""The RMS of the output over the kept periods from its quadratures.

    Parameters
    ----------
    quadrature : array_like, shape (M,)
        :math:`\int y^2\,dt` over each kept period.
    durations : array_like, shape (M,)
        The kept periods' durations :math:`T_k`.

    Returns
    -------
    float
        :math:`\sqrt{\sum_k \int y^2\,dt / \sum_k T_k}` (negative round-off clipped to 0).
    """
    return math.sqrt(max(float(np.sum(quadrature)), 0.0) / float(np.sum(durations)))


@dataclass(frozen=True)
class FiniteTimeLyapunov:
    """A Lyapunov exponent from a finite run, with its convergence and uncertainty.

    Attributes
    ----------
    value : float
        The exponent over the whole run, :math:`\\sum_k \\ell_k / \\sum_k T_k`.
    periods : int
        Number of segments (kept periods, or blocks of them) the run has.
    stderr : float
        Standard error from ``blocks`` contiguous blocks (NaN with fewer than 2 blocks).
    blocks : int
        Number of blocks behind ``stderr``.
    block_values : ndarray, shape (blocks,)
        The exponent of each block.
    spread : float
        ``max - min`` of the running estimate over the last half of the segments.
    running : ndarray, shape (periods,)
        The running estimate after each segment.
    time : ndarray, shape (periods,)
        The time at each segment's end (cumulative durations).
    """

    value: float
    periods: int
    stderr: float
    blocks: int
    block_values: np.ndarray
    spread: float
    running: np.ndarray
    time: np.ndarray


def finite_time_lyapunov(
    log_r: np.ndarray, durations: np.ndarray, blocks: int = 10
) -> FiniteTimeLyapunov:
    r"""A Lyapunov exponent with its running estimate and finite-time uncertainty.

    Parameters
    ----------
    log_r : array_like, shape (M,)
        :math:`\ell_k = \ln|R_k[i,i]|` of one exponent :math:`i` for each segment
        :math:`k` (a kept period, or a block of periods) of the QR method of Benettin et
        al. (1980), in time order.
    durations : array_like, shape (M,)
        Each segment's duration :math:`T_k`.
    blocks : int
        Number of contiguous blocks for the batch-means standard error (Flyvbjerg &
        Petersen 1989); the segments are split into ``blocks`` nearly equal groups.

    Returns
    -------
    FiniteTimeLyapunov
        ``value`` (the same number :func:`lyapunov_spectrum` gives for this exponent),
        ``stderr`` :math:`= s_B/\sqrt{B}` over the block exponents
        :math:`\sum_{k\in b}\ell_k/\sum_{k\in b}T_k`, ``spread`` of the running estimate over
        the last half, and the running estimate itself.

    Raises
    ------
    InputError
        (a ``ValueError``) When the arrays differ in length, are empty, or ``blocks`` exceeds the segments.
    """
    ell = np.ravel(np.asarray(log_r, float))
    T = np.ravel(np.asarray(durations, float))
    if ell.size != T.size or not ell.size:
        raise InputError(f"log_r and durations: {ell.size} and {T.size} segments (need equal, > 0)")
    blocks = int(blocks)
    if not 1 <= blocks <= ell.size:
        raise InputError(f"blocks = {blocks}: need 1 <= blocks <= {ell.size} segments")
    time = np.cumsum(T)
    running = np.cumsum(ell) / time
    parts = np.array_split(np.arange(ell.size), blocks)
    values = np.array([ell[b].sum() / T[b].sum() for b in parts])
    stderr = float(values.std(ddof=1) / math.sqrt(blocks)) if blocks > 1 else math.nan
    half = running[ell.size // 2 :]
    return FiniteTimeLyapunov(
        value=float(running[-1]),
        periods=int(ell.size),
        stderr=stderr,
        blocks=blocks,
        block_values=values,
        spread=float(half.max() - half.min()),
        running=running,
        time=time,
    )
