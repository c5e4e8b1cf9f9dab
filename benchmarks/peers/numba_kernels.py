r"""Hand-written Numba kernels for ``wang2017``: the Omega sweep and single-shooting orbits.

The model (``models/wang2017.toml``), in region :math:`s` (+1: :math:`x > b`, -1: :math:`x < -b`,
0: the gap)::

    x' = v
    v' = Fm + Fah Omega^2 cos(Omega t) - 2 zeta v - (1 + eps cos(Omega t)) |s| (x - s b)

Integrator: classical RK4 with ``N`` steps per period :math:`T = 2\pi/\Omega`, :math:`h = T/N`.
:math:`\cos\Omega t` at the stage times :math:`t_j, t_j + h/2, t_j + h` is the same every
period, so it is tabulated once per value (``2N + 1`` entries). A step is taken with the field
of the region where it starts; when its end lies in another region (:math:`x - b` or
:math:`x + b` changed sign) the step is redone: the crossing fraction :math:`\theta \in (0, 1)`
is the root of :math:`g(\theta) = x_{RK4}(\theta h) \mp b` (old field), found by a bracketed
secant iteration to :math:`|\Delta\theta| \le 10^{-15}`, then the step is the sub-step
:math:`\theta h` with the old field followed by :math:`(1 - \theta) h` with the new one (and
repeated if that one crosses again). The field is continuous, so the saltation matrix is the
identity and the tangent :math:`\Phi` is the variational RK4 of the same (sub-)steps,
:math:`\Phi' = A\Phi`, :math:`A = [[0, 1], [-|s|(1 + \epsilon\cos\Omega t), -2\zeta]]`.

Lyapunov exponents: over kept period :math:`k = 1..m`, :math:`\Phi_k Q_{k-1} = Q_k R_k` (Gram-Schmidt
QR) and :math:`\lambda_i = \sum_k \ln R_k[i, i] / (m T)`; their sum is :math:`-2\zeta` up to RK4's error.

Benchmark-only: Numba is the ``bench`` extra and never imported by ``gearctl``.
"""

import math

import numpy as np
from numba import njit, prange
from numba.extending import overload

DEFAULTS = (0.04, 0.08, 0.05, 0.05, 1.0)  # zeta, eps, Fm, Fah, b


@njit(cache=True)
def _region(x, b):
    return 1.0 if x > b else (-1.0 if x < -b else 0.0)


@njit(cache=True)
def _deriv(x, v, p0, p1, p2, p3, c, s, prm, Om2):
    """Field and variational field in region ``s`` with ``c = cos(Omega t)``; Phi = [[p0, p1], [p2, p3]]."""
    zeta, eps, Fm, Fah, b = prm
    ka = (1.0 + eps * c) * abs(s)
    return (
        v,
        Fm + Fah * Om2 * c - 2.0 * zeta * v - ka * (x - s * b),
        p2,
        p3,
        -ka * p0 - 2.0 * zeta * p2,
        -ka * p1 - 2.0 * zeta * p3,
    )


def _field(z, c, s, prm, Om2):
    """The field of ``z``: ``(x, v)`` alone or with the tangent ``(x, v, Phi00, Phi01, Phi10, Phi11)``."""


@overload(_field)
def _field_typed(z, c, s, prm, Om2):
    if len(z) == 2:  # the state alone: no tangent to carry

        def field(z, c, s, prm, Om2):
            zeta, eps, Fm, Fah, b = prm
            return (
                z[1],
                Fm + Fah * Om2 * c - 2.0 * zeta * z[1] - (1.0 + eps * c) * abs(s) * (z[0] - s * b),
            )

        return field
    return lambda z, c, s, prm, Om2: _deriv(*z, c, s, prm, Om2)


def _axpy(z, a, k):
    """``z + a k`` for tuples of 2 or 6."""


@overload(_axpy)
def _axpy_typed(z, a, k):
    if len(z) == 2:
        return lambda z, a, k: (z[0] + a * k[0], z[1] + a * k[1])
    return lambda z, a, k: (
        z[0] + a * k[0],
        z[1] + a * k[1],
        z[2] + a * k[2],
        z[3] + a * k[3],
        z[4] + a * k[4],
        z[5] + a * k[5],
    )


@njit(cache=True)
def _rk4(z, c0, cm, c1, h, s, prm, Om2):
    r"""One RK4 step of length ``h`` of ``z = (x, v)`` or ``(x, v, Phi00, Phi01, Phi10, Phi11)`` in region ``s``.

    ``c0, cm, c1`` are :math:`\cos\Omega t` at the step's start, middle and end.
    """
    k1 = _field(z, c0, s, prm, Om2)
    k2 = _field(_axpy(z, 0.5 * h, k1), cm, s, prm, Om2)
    k3 = _field(_axpy(z, 0.5 * h, k2), cm, s, prm, Om2)
    k4 = _field(_axpy(z, h, k3), c1, s, prm, Om2)
    return _axpy(z, h / 6.0, _axpy(_axpy(k1, 2.0, k2), 1.0, _axpy(k4, 2.0, k3)))


@njit(cache=True)
def _substep(z, tau, h, s, prm, Omega):
    """RK4 step of length ``h`` from phase time ``tau`` (cosines evaluated, not tabulated)."""
    return _rk4(
        z,
        math.cos(Omega * tau),
        math.cos(Omega * (tau + 0.5 * h)),
        math.cos(Omega * (tau + h)),
        h,
        s,
        prm,
        Omega * Omega,
    )


@njit(cache=True)
def _crossing(z, tau, h, s, bound, prm, Omega):
    r"""Fraction :math:`\theta` of the step where :math:`x_{RK4}(\theta h) = ` ``bound`` (field of region ``s``)."""
    lo, hi = 0.0, 1.0  # the bracket; g(lo) has the sign of glo
    glo = z[0] - bound
    if (
        glo == 0.0
    ):  # starts on the boundary (an initial state there, or just set to it): leaves at once
        return 0.0
    a, ga, th, gt = (
        lo,
        glo,
        hi,
        _substep(z, tau, h, s, prm, Omega)[0] - bound,
    )  # the secant's last two
    for _ in range(60):
        new = th - gt * (th - a) / (gt - ga) if gt != ga else 0.5 * (lo + hi)
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        gn = _substep(z, tau, new * h, s, prm, Omega)[0] - bound
        if (gn < 0.0) == (glo < 0.0):
            lo = new
        else:
            hi = new
        done = abs(new - th) <= 1e-15 or gn == 0.0
        a, ga, th, gt = th, gt, new, gn
        if done:
            break
    return th


@njit(cache=True)
def _step(z, tau, h, c0, cm, c1, s, prm, Omega):
    """One grid step with contact/separation located; returns the new ``z`` and region."""
    b = prm[4]
    new = _rk4(z, c0, cm, c1, h, s, prm, Omega * Omega)
    rest = h
    while _region(new[0], b) != s:
        bound = s * b if s != 0.0 else math.copysign(b, new[0])
        th = _crossing(z, tau, rest, s, bound, prm, Omega)
        z = _substep(z, tau, th * rest, s, prm, Omega)
        z = (bound,) + z[1:]
        s = 0.0 if s != 0.0 else math.copysign(1.0, bound)
        tau, rest = tau + th * rest, (1.0 - th) * rest
        new = _substep(z, tau, rest, s, prm, Omega)
    return new, s


@njit(cache=True)
def _period(z, s, table, h, prm, Omega):
    """One excitation period of ``N = len(table) // 2`` steps from phase 0."""
    for j in range(len(table) // 2):
        z, s = _step(z, j * h, h, table[2 * j], table[2 * j + 1], table[2 * j + 2], s, prm, Omega)
    return z, s


@njit(cache=True)
def _table(Omega, N):
    h = 2.0 * math.pi / Omega / N
    return np.cos(Omega * 0.5 * h * np.arange(2 * N + 1)), h


def _sweep(values, N, transient, periods, prm):
    samples = np.empty((len(values), 2, periods))
    exponents = np.empty((len(values), 2))
    for i in prange(len(values)):
        Omega = values[i]
        table, h = _table(Omega, N)
        z, s = (0.0, 0.0, 1.0, 0.0, 0.0, 1.0), 0.0
        for _ in range(transient):
            z, s = _period(z, s, table, h, prm, Omega)
        z = (z[0], z[1], 1.0, 0.0, 0.0, 1.0)
        l1 = l2 = 0.0
        for k in range(periods):
            z, s = _period(z, s, table, h, prm, Omega)
            r11 = math.hypot(
                z[2], z[4]
            )  # Gram-Schmidt QR of Phi; Q = (q1, q2) restarts the tangent
            q10, q11 = z[2] / r11, z[4] / r11
            r12 = q10 * z[3] + q11 * z[5]
            u0, u1 = z[3] - r12 * q10, z[5] - r12 * q11
            r22 = math.hypot(u0, u1)
            l1 += math.log(r11)
            l2 += math.log(r22)
            z = (z[0], z[1], q10, u0 / r22, q11, u1 / r22)
            samples[i, 0, k], samples[i, 1, k] = z[0], z[1]
        exponents[i, 0], exponents[i, 1] = l1 / (periods * N * h), l2 / (periods * N * h)
    return samples, exponents


_sweep_serial = njit(cache=True)(_sweep)
_sweep_parallel = njit(cache=True, parallel=True)(_sweep)


def sweep(values, N=128, transient=300, periods=100, params=DEFAULTS, parallel=False):
    r"""Omega sweep from rest: stroboscopic samples and Lyapunov exponents.

    Parameters
    ----------
    values : array_like
        The Omega values.
    N : int
        RK4 steps per excitation period.
    transient, periods : int
        Periods discarded and kept. The tangent is carried through the transient too (reset at
        its end): skipping it there saved nothing measurable (the 6-vector step vectorises).
    params : tuple
        ``(zeta, eps, Fm, Fah, b)``.
    parallel : bool
        ``prange`` over the values on Numba's threads (default one thread).

    Returns
    -------
    samples : ndarray, shape (len(values), 2, periods)
        :math:`(x, v)(kT)`, k = transient+1 .. transient+periods.
    exponents : ndarray, shape (len(values), 2)
        Lyapunov exponents (per unit time), largest first.
    """
    kernel = _sweep_parallel if parallel else _sweep_serial
    return kernel(np.asarray(values, dtype=float), N, transient, periods, tuple(map(float, params)))


@njit(cache=True)
def _newton(x, table, h, tol, max_iter, prm, Omega, n=1):
    """Newton on the ``n``-period map from ``x``: the fixed point, its monodromy, the iterations (-1: failed)."""
    M = np.eye(2)
    for it in range(max_iter + 1):
        zT, s = (x[0], x[1], 1.0, 0.0, 0.0, 1.0), _region(x[0], prm[4])
        for _ in range(n):
            zT, s = _period(zT, s, table, h, prm, Omega)
        M = np.array([[zT[2], zT[3]], [zT[4], zT[5]]])
        r = np.array([zT[0] - x[0], zT[1] - x[1]])
        if np.abs(r).max() <= tol * max(1.0, np.abs(x).max()):
            return x, M, it
        x = x - np.linalg.solve(M - np.eye(2), r)
        if not np.isfinite(x).all():
            break
    return x, M, -1


@njit(cache=True)
def _shoot(Omega, N, transient, samples, tol, max_iter, prm):
    table, h = _table(Omega, N)
    z, s = (0.0, 0.0, 1.0, 0.0, 0.0, 1.0), 0.0
    for _ in range(transient):
        z, s = _period(z, s, table, h, prm, Omega)
    S = np.empty((samples + 1, 2))
    S[0] = z[0], z[1]
    for k in range(samples):
        z, s = _period(z, s, table, h, prm, Omega)
        S[k + 1] = z[0], z[1]
    gaps = np.maximum(np.abs(S[1:, 0] - S[:-1, 0]), np.abs(S[1:, 1] - S[:-1, 1]))
    k = np.argmin(gaps)
    x, M, it = _newton(S[k].copy(), table, h, tol, max_iter, prm, Omega)
    if it < 0 and gaps[k] > 1e-6:
        mean = np.array([S[:, 0].mean(), S[:, 1].mean()])
        x, M, it = _newton(mean, table, h, tol, max_iter, prm, Omega)
    return x, M, it


def shoot(Omega, N=256, transient=200, samples=40, tol=1e-12, max_iter=40, params=DEFAULTS):
    r"""Period-1 orbit by single shooting: Newton on :math:`r(x_0) = P(x_0) - x_0`, :math:`P` the RK4 period map.

    :math:`x_0 \leftarrow x_0 - (M - I)^{-1} r` with :math:`M = \partial P/\partial x_0` from the tangent
    of the same event-aware steps. Guesses as gearctl's ``find_orbit``: after ``transient``
    periods from rest, the one of the next ``samples`` stroboscopic samples closest to its
    successor; if Newton fails from there and that return gap exceeds 1e-6, the samples' mean
    (the unstable P1 orbit inside a P2 or chaotic attractor).

    Returns
    -------
    x0 : ndarray, shape (2,)
    monodromy : ndarray, shape (2, 2)
    iterations : int
        Newton iterations; -1 when the residual did not reach ``tol`` (relative to max(1, |x0|)).
    """
    return _shoot(float(Omega), N, transient, samples, tol, max_iter, tuple(map(float, params)))


@njit(cache=True)
def _recurrence(S, k, max_period, scale):
    r"""Smallest :math:`n \le` ``max_period`` whose last whole cycle repeats the one before it.

    :math:`\max_{k-n < m \le k} \|S_m - S_{m-n}\|_\infty \le` ``scale`` (tested on the newest sample
    first, so a lag is rejected by one comparison); 0 when no lag repeats.
    """
    for n in range(1, min(max_period, (k + 1) // 2) + 1):
        m = k
        while m > k - n and max(abs(S[m, 0] - S[m - n, 0]), abs(S[m, 1] - S[m - n, 1])) <= scale:
            m -= 1
        if m == k - n:
            return n
    return 0


def _settle(xs, vs, Omega, N, transient, periods, max_period, tol, prm):
    """Every cell: ``transient`` periods, then up to ``periods`` kept ones until its samples recur."""
    table, h = _table(Omega, N)
    nx, cells = len(xs), len(xs) * len(vs)
    S = np.empty((cells, periods, 2))
    found = np.zeros(cells, np.int64)  # the period; 0 not settled, -1 diverged
    used = np.zeros(cells, np.int64)  # kept periods integrated
    for c in prange(cells):
        z = (xs[c % nx], vs[c // nx])
        s = _region(z[0], prm[4])
        for _ in range(transient):
            z, s = _period(z, s, table, h, prm, Omega)
        big = 1.0
        for k in range(periods):
            z, s = _period(z, s, table, h, prm, Omega)
            S[c, k, 0], S[c, k, 1] = z
            used[c] = k + 1
            a = max(abs(z[0]), abs(z[1]))
            if not a < 1e8:  # NaN too
                found[c] = -1
                break
            big = max(big, a)
            n = _recurrence(S[c], k, max_period, tol * big)
            if n:
                found[c] = n
                break
    return S, found, used


_settle_serial = njit(cache=True)(_settle)
_settle_parallel = njit(cache=True, parallel=True)(_settle)


@njit(cache=True)
def _cycle_distance(A, B, n):
    r""":math:`\min_j \max_i \|A_i - B_{(i+j) \bmod n}\|_\infty`: two n-cycles up to the shift."""
    best = np.inf
    for j in range(n):
        d = 0.0
        for i in range(n):
            q = (i + j) % n
            d = max(d, abs(A[i, 0] - B[q, 0]), abs(A[i, 1] - B[q, 1]))
        best = min(best, d)
    return best


@njit(cache=True)
def _cluster(S, found, used, merge_tol, Omega, N, prm):
    """Cells into attractors (same period, cycles within ``merge_tol`` up to the shift), each refined
    by Newton on its n-period map from the cycle point of its first cell."""
    cells, max_period = len(found), max(1, found.max())
    labels = np.full(cells, -1)
    reps = np.empty((cells, max_period, 2))
    period = np.zeros(cells, np.int64)
    count = np.zeros(cells, np.int64)
    na = 0
    for c in range(cells):
        n = found[c]
        if n <= 0:
            continue
        cyc = S[c, used[c] - n : used[c]]
        scale = merge_tol * max(1.0, np.abs(cyc).max())
        for a in range(na):
            if period[a] == n and _cycle_distance(cyc, reps[a], n) <= scale:
                labels[c] = a
                break
        if labels[c] < 0:
            reps[na, :n], period[na], labels[c] = cyc, n, na
            na += 1
        count[labels[c]] += 1
    table, h = _table(Omega, N)
    points = np.full((na, max_period, 2), np.nan)
    monodromy = np.empty((na, 2, 2))
    converged = np.zeros(na, np.bool_)
    for a in range(na):
        n = period[a]
        x, M, it = _newton(reps[a, 0].copy(), table, h, 1e-12, 40, prm, Omega, n)
        converged[a], monodromy[a] = it >= 0, M
        z, s = (x[0], x[1]), _region(x[0], prm[4])
        for i in range(n):
            points[a, i] = z
            z, s = _period(z, s, table, h, prm, Omega)
    return labels, period[:na], count[:na], points, monodromy, converged


def basins(
    xs,
    vs,
    Omega,
    N=144,
    transient=200,
    periods=64,
    max_period=32,
    tol=1e-6,
    merge_tol=1e-3,
    shoot_N=None,
    params=DEFAULTS,
    parallel=False,
):
    r"""Basins of attraction on the grid of initial states :math:`(x, v) \in` ``xs`` :math:`\times` ``vs``.

    Every cell starts at phase 0, runs ``transient`` periods, then up to ``periods`` more, and stops
    at the first kept sample :math:`k` where, for the smallest :math:`n \le` ``max_period``, the last
    :math:`n` samples repeat the :math:`n` before them: :math:`\max_{k-n<m\le k}\|x_m - x_{m-n}\|_\infty
    \le` ``tol`` :math:`\max(1, \max_{m \le k}\|x_m\|_\infty)` (gearctl's ``detect_period`` test on
    the samples so far). Settled cells are merged into attractors when their periods agree and their
    last cycles are within ``merge_tol`` (relative) up to the cyclic shift, in cell order; each
    attractor is then refined by Newton on :math:`P^n` with ``shoot_N`` steps (default ``N``) from
    its first cell's cycle point.

    Returns
    -------
    dict
        ``labels`` (len(vs), len(xs)): index into the attractors, -1 not settled or diverged;
        ``settled`` (len(vs), len(xs)): the period found, 0 not settled, -1 diverged;
        ``used`` (len(vs), len(xs)): kept periods integrated; ``steps``: RK4 grid steps over all
        cells; ``period``, ``count``: per attractor; ``points`` (attractors, max_period, 2): the
        refined cycle at phase 0 (NaN past the period); ``monodromy``, ``multipliers``,
        ``converged``: Newton's.
    """
    xs, vs = np.asarray(xs, dtype=float), np.asarray(vs, dtype=float)
    prm = tuple(map(float, params))
    settle = _settle_parallel if parallel else _settle_serial
    S, found, used = settle(xs, vs, float(Omega), N, transient, periods, max_period, tol, prm)
    labels, period, count, points, M, converged = _cluster(
        S, found, used, merge_tol, float(Omega), shoot_N or N, prm
    )
    shape = (len(vs), len(xs))
    return {
        "labels": labels.reshape(shape),
        "settled": found.reshape(shape),
        "used": used.reshape(shape),
        "steps": int((transient + used).sum()) * N,
        "period": period,
        "count": count,
        "points": points,
        "monodromy": M,
        "multipliers": [np.linalg.eigvals(m) for m in M],
        "converged": converged,
    }
