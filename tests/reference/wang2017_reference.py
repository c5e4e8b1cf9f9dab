r"""Event-aware SciPy reference for ``wang2017``: stroboscopic samples, periods, orbits and monodromies.

The model (nondimensional spur-gear pair with backlash, ``models/wang2017.toml``)::

    x' = v
    v' = Fm + Fah Omega^2 cos(Omega t) - 2 zeta v - (1 + eps cos(Omega t)) f(x)
    f(x) = x - s b  with the region s = +1 (x > b), s = -1 (x < -b); f = 0 in the gap (s = 0).

Inside a region the field is analytic, so each smooth piece is integrated separately with
``solve_ivp`` (DOP853) and a *terminal* event on the region's boundary (:math:`x - b` for
:math:`s = +1`, :math:`x + b` for :math:`s = -1`, both for the gap, each with the direction
that leaves the region); at the event the integration restarts with the new region's field.
Every excitation period :math:`[kT, (k+1)T]`, :math:`T = 2\pi/\Omega`, is integrated on its
own, so the stroboscopic samples :math:`x(kT)` are step end points, not interpolants.

The field is continuous across a boundary, so the saltation matrix there is the identity and
the monodromy :math:`M = \partial x(T)/\partial x(0)` follows from the variational equation
:math:`\Phi' = A(t)\Phi`, :math:`A = [[0, 1], [-c (1 + \epsilon\cos\Omega t), -2\zeta]]`,
:math:`c = |s|`, integrated with the state through the same pieces.

This file is self-contained (NumPy and SciPy only) so the stored reference can be rebuilt
from ``tests/reference`` alone; ``benchmarks/peers/reference.py`` and the accuracy tests import it.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

DEFAULTS = {"zeta": 0.04, "eps": 0.08, "Fm": 0.05, "Fah": 0.05, "b": 1.0}
RTOL, ATOL = 1e-12, 1e-13


def _field(t, z, s, Omega, zeta, eps, Fm, Fah, b):
    """Right-hand side in region ``s``; with ``len(z) == 6`` also the variational part (row-major Phi)."""
    c = math.cos(Omega * t)
    k = 1.0 + eps * c
    a = abs(s)
    x, v = z[0], z[1]
    out = [v, Fm + Fah * Omega * Omega * c - 2.0 * zeta * v - k * a * (x - s * b)]
    if len(z) == 6:  # Phi' = A Phi, Phi = [[p0, p1], [p2, p3]]
        out += [z[4], z[5], -k * a * z[2] - 2.0 * zeta * z[4], -k * a * z[3] - 2.0 * zeta * z[5]]
    return np.array(out)


def region(x, b):
    """The region of position ``x``: +1 beyond ``b``, -1 below ``-b``, 0 in the gap."""
    return 1 if x > b else (-1 if x < -b else 0)


def _events(s, b):
    """Terminal events leaving region ``s`` and the region entered by each."""
    def upper(t, z, *args):
        return z[0] - b

    def lower(t, z, *args):
        return z[0] + b

    for g in (upper, lower):
        g.terminal = True
    if s == 1:
        upper.direction = -1
        return [upper], [0]
    if s == -1:
        lower.direction = 1
        return [lower], [0]
    upper.direction, lower.direction = 1, -1
    return [upper, lower], [1, -1]


def flow(z, t0, t1, s, p, rtol=RTOL, atol=ATOL):
    """Integrate ``z`` (state, or state + row-major 2x2 tangent) from ``t0`` to ``t1`` starting in region ``s``.

    Returns the end value and the region there. Each piece between contacts/separations is a
    separate ``solve_ivp`` call; the crossing is the event's root on DOP853's dense output.
    """
    args = (p["Omega"], p["zeta"], p["eps"], p["Fm"], p["Fah"], p["b"])
    z = np.asarray(z, dtype=float)
    t = t0
    while True:
        events, entered = _events(s, p["b"])
        sol = solve_ivp(_field, (t, t1), z, method="DOP853", rtol=rtol, atol=atol, events=events,
                        args=(s, *args))
        if sol.status == -1:
            raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
        hit = [i for i, te in enumerate(sol.t_events) if len(te)]
        if not hit:
            return sol.y[:, -1], s
        i = hit[0]
        t, z, s = sol.t_events[i][0], sol.y_events[i][0], entered[i]
        z[0] = p["b"] if events[i].__name__ == "upper" else -p["b"]  # exactly on the boundary


def simulate_samples(Omega, transient=300, periods=100, x0=(0.0, 0.0), params=None, rtol=RTOL, atol=ATOL):
    """Stroboscopic samples ``(2, periods)``: the state at :math:`t = kT`, k = transient+1 .. transient+periods."""
    p = dict(DEFAULTS, **(params or {}), Omega=Omega)
    T = 2 * math.pi / Omega
    z = np.asarray(x0, dtype=float)
    s = region(z[0], p["b"])
    out = np.empty((2, periods))
    for k in range(transient + periods):
        z, s = flow(z, k * T, (k + 1) * T, s, p, rtol, atol)
        if k >= transient:
            out[:, k - transient] = z
    return out


def detect_period(samples, max_period=32, tol=1e-6):
    r"""The period of samples ``(states, M)`` in excitation periods, by gearctl's rule.

    The smallest :math:`n \le` ``max_period`` with
    :math:`\max_k \|x_{k+n} - x_k\|_\infty \le` ``tol`` :math:`\cdot \max(1, \max|x|)`; None if there is none.
    """
    scale = tol * max(1.0, np.abs(samples).max())
    for n in range(1, max_period + 1):
        if np.abs(samples[:, n:] - samples[:, :-n]).max() <= scale:
            return n
    return None


def cycle_distance(a, b, period):
    r"""Largest difference of sample sequences ``a``, ``b`` ``(states, M)`` of a period-``n`` response, up to a shift.

    :math:`\min_{0 \le j < n} \max_{k \ge n} |a_{k-j} - b_k|`: which point of the n-cycle the
    response reaches at :math:`t = (N+1)T` is itself sensitive where the transient is chaotic
    (wang2017 at Omega = 1.64-1.77, before its P4 and P8 windows settle).
    """
    return min(np.abs(np.roll(a, j, axis=1)[:, period:] - b[:, period:]).max() for j in range(period))


def _sweep_one(args):
    return simulate_samples(*args)


def reference_sweep(values, transient=300, periods=100, rtol=RTOL, atol=ATOL, processes=1):
    """Samples ``(len(values), 2, periods)`` of fresh starts from rest, one value per task on ``processes``."""
    tasks = [(float(v), transient, periods, (0.0, 0.0), None, rtol, atol) for v in values]
    if processes == 1:
        return np.array([_sweep_one(a) for a in tasks])
    from multiprocessing import Pool

    with Pool(processes) as pool:
        return np.array(pool.map(_sweep_one, tasks, chunksize=1))


def monodromy(x0, Omega, params=None, rtol=RTOL, atol=ATOL):
    """``(x(T), M)``: the period map of ``x0`` (from t = 0) and its monodromy, by the variational equation."""
    p = dict(DEFAULTS, **(params or {}), Omega=Omega)
    z, _ = flow(np.r_[x0, 1.0, 0.0, 0.0, 1.0], 0.0, 2 * math.pi / Omega, region(x0[0], p["b"]), p, rtol, atol)
    return z[:2], z[2:].reshape(2, 2)


def periodic_orbit(guess, Omega, params=None, tol=1e-13, max_iter=20, rtol=RTOL, atol=ATOL):
    r"""Period-1 orbit by Newton on :math:`r(x_0) = x(T; x_0) - x_0`, :math:`x_0 \leftarrow x_0 - (M - I)^{-1} r`.

    Returns ``(x0, M, |r|)`` with the monodromy at the converged ``x0``.
    """
    x = np.asarray(guess, dtype=float)
    for _ in range(max_iter):
        xT, M = monodromy(x, Omega, params, rtol, atol)
        r = xT - x
        if np.abs(r).max() <= tol * max(1.0, np.abs(x).max()):
            return x, M, np.abs(r).max()
        x = x - np.linalg.solve(M - np.eye(2), r)
    raise RuntimeError(f"Newton did not converge at Omega = {Omega}: |r| = {np.abs(r).max():.2e}")
