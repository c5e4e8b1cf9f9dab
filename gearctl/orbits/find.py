r"""The entry function :func:`find_orbit`: a periodic orbit by shooting or collocation, and its Floquet analysis.

Find :math:`x(t)` with :math:`\dot x = f(t, x, p, u)` and :math:`x(nT) = x(0)`, where
:math:`T(p)` is the excitation period and ``multiple`` :math:`n \ge 1` selects subharmonic
orbits. The forcing fixes the period and the phase, so unlike an autonomous orbit this
boundary-value problem needs no phase condition and no unknown period: the stroboscopic
map is the Poincare map, and the monodromy :math:`M = \partial x(nT)/\partial x(0)` has no
trivial multiplier (Nayfeh & Balachandran 1995, *Applied Nonlinear Dynamics*).

The method (:class:`~gearctl.orbits.shooting.Shooting` or
:class:`~gearctl.orbits.collocation.Collocation`) discretises the problem from each initial
guess (:mod:`gearctl.orbits.guesses`) in turn; :func:`gearctl.orbits.newton.newton` solves
:math:`r(w) = 0`; while the discretisation no longer fits the converged orbit
(``disc.check``) it is refitted (``disc.refit``) and the solve repeated, at most
:data:`REFITS` times.

An orbit of period :math:`nT` may be one of shorter period traversed several times: then
:math:`x(mT) = x(0)` for a divisor :math:`m < n` (the period-1 orbit solves the period-3
problem too). :func:`minimal_multiple` finds the smallest such :math:`m`, stored as
``PeriodicOrbit.minimal_multiple``. The clock of ``elapsed_s`` starts once the model's
compiled engine is built or loaded (:func:`gearctl.engine.engine`), so a first compilation
is not counted as search time.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np

from gearctl import limits
from gearctl._validate import vector, whole
from gearctl.errors import InputError, NumericalError
from gearctl.orbits.collocation import Collocation
from gearctl.orbits.floquet import floquet
from gearctl.orbits.guesses import guesses
from gearctl.orbits.harmonic import HarmonicBalance
from gearctl.orbits.newton import AtParameters, NewtonOptions, NewtonResult, newton
from gearctl.orbits.orbit import PeriodicOrbit
from gearctl.orbits.protocol import Trajectory, along_times
from gearctl.orbits.shooting import Shooting

METHODS = ("shooting", "collocation", "harmonic")
"""The names ``find_orbit(method=...)`` accepts for the default settings of each method."""

REFITS = 6
"""Refits of a discretisation to its own solution before giving up (2-3 usually settle it)."""

MINIMAL_PERIOD_TOL = 1e-6
r"""Floor of the relative tolerance of :func:`minimal_multiple` on :math:`\|x(mT) - x(0)\|_\infty`."""

_BRIDGE_STEPS = 8
"""RK4 steps from the orbit's last stored time before :math:`mT` to :math:`mT` (collocation)."""


def resolve_method(method: Any) -> Shooting | Collocation | HarmonicBalance:
    """The method object for the ``method`` argument of :func:`find_orbit`.

    Parameters
    ----------
    method : None, str, Shooting, Collocation or HarmonicBalance
        ``None`` or ``"shooting"``: ``Shooting()``; ``"collocation"``: ``Collocation()``;
        ``"harmonic"``: ``HarmonicBalance()``.

    Returns
    -------
    Shooting, Collocation or HarmonicBalance
        The method.

    Raises
    ------
    InputError
        For anything else.
    """
    if method is None or method == "shooting":
        return Shooting()
    if method == "collocation":
        return Collocation()
    if method == "harmonic":
        return HarmonicBalance()
    if not isinstance(method, Shooting | Collocation | HarmonicBalance):
        raise InputError(
            "method: expected 'shooting', 'collocation', 'harmonic', Shooting(...), "
            f"Collocation(...) or HarmonicBalance(...), got {method!r}"
        )
    return method


def _solve(disc, w0, p, u, options):
    """Newton on ``disc`` from ``w0``, refitting the discretisation while it objects to the orbit.

    Returns ``(disc, result, iterations)``: the last discretisation, Newton's last result there
    (``success=False`` with the objection when refits ran out) and the iterations summed."""
    iterations = 0
    for refits in range(REFITS + 1):
        result = newton(AtParameters(disc, p, u), w0, options)
        iterations += result.iterations
        problem = disc.check(result.w, p, u) if result.success else None
        if problem is not None:
            result = NewtonResult(result.w, result.residual, result.iterations, False, problem)
        if problem is None or refits == REFITS:
            break
        disc, w0 = disc.refit(result.w, p, u)
    return disc, result, iterations


def _check_work(model, method, multiple, steps, transient):
    """Refuse an orbit beyond the limits of :mod:`gearctl.limits`, before any simulation."""
    limits.check("orbit_steps", "multiple", multiple * steps, "multiple x steps_per_period")
    if isinstance(method, Shooting):
        unknowns = multiple * method.segments * len(model.states)
        limits.check("orbit_unknowns", "multiple", unknowns, "multiple x segments x states")
    if isinstance(transient, int) and not isinstance(transient, bool):
        work = (transient + multiple) * steps
        limits.check("rk4_steps", "transient", work, "(transient + multiple) x steps_per_period")


def find_orbit(
    model: Any,
    params: dict | None = None,
    *,
    method: Any = None,
    multiple: int = 1,
    guess: Any = None,
    u: Any = None,
    tol: float = 1e-12,
    max_iter: int = 40,
    transient: int = 200,
    throw: bool = True,
) -> PeriodicOrbit:
    r"""Find a periodic orbit of period ``multiple`` x T and its Floquet multipliers.

    Parameters
    ----------
    model : Model
        The model.
    params : dict, optional
        Parameter values overriding the model's defaults (checked).
    method : Shooting, Collocation or HarmonicBalance, optional
        Default ``Shooting()``; ``"shooting"``/``"collocation"``/``"harmonic"`` select the
        defaults.
    multiple : int
        :math:`n` in the period :math:`nT` (subharmonic orbits).
    guess : None, state sequence, PeriodicOrbit or Trajectory
        ``None``: simulate ``transient`` periods from the zero state, start from the
        closest :math:`n`-period return of the attractor and, if that fails, from the
        mean of its stroboscopic samples (the unstable period-1 orbit inside a
        period-2 attractor). A state (one number per state, model order): one :math:`nT`
        simulation from it, the way to an unstable orbit that no attractor comes near
        (the saddle between two stable orbits after a fold). A previous
        orbit (other parameters, or a divisor of ``multiple``): its time-scaled,
        repeated path.
    u : sequence, optional
        Constant inputs (default zero).
    tol : float
        Newton's tolerance on :math:`\|r\|_\infty` (checked by
        :class:`gearctl.orbits.newton.NewtonOptions`).
    max_iter : int
        Newton's iteration limit per solve.
    transient : int
        Periods simulated before the attractor is sampled (``guess=None``).
    throw : bool
        Raise :class:`NumericalError` when Newton fails (default); otherwise return
        the last iterate with ``success=False`` and Newton's message.

    Returns
    -------
    PeriodicOrbit
        The orbit, its monodromy, sensitivities and Floquet analysis, and its
        ``minimal_multiple`` (:func:`minimal_multiple`; the orbit and its multipliers stay
        those of the :math:`nT` map asked for, the :math:`n/m`-th powers of the minimal
        orbit's).

    Raises
    ------
    InputError
        Bad arguments, or work beyond a limit of :mod:`gearctl.limits`.
    NumericalError
        No orbit found (with ``throw``), or the guess simulation blew up.
    """
    method = resolve_method(method)
    multiple = whole("multiple", multiple, 1)
    p = model.parameter_values(params)
    uv = vector("u", u, len(model.inputs))
    if guess is not None and not isinstance(guess, PeriodicOrbit | Trajectory):
        guess = vector("guess", guess, len(model.states))
    options = NewtonOptions(tol=tol, max_iter=max_iter)
    iterations, result, disc = 0, None, None
    steps = method.steps_per_period if isinstance(method, Shooting) else 256
    _check_work(model, method, multiple, steps, transient)
    if isinstance(method, Shooting) or not isinstance(guess, PeriodicOrbit | Trajectory):
        from gearctl.engine import engine

        engine(model)  # compiled (or loaded) before the clock starts: not search time
    started = time.perf_counter()
    for trajectory in guesses(model, p, uv, multiple, guess, transient, steps):
        disc, w0 = method.discretise(model, multiple, trajectory, p, uv)
        disc, result, spent = _solve(disc, w0, p, uv, options)
        iterations += spent
        if result.success:
            break
    if not result.success and throw:
        raise NumericalError(
            f"no periodic orbit of period {multiple}T found for model {model.name} by "
            f"{method.name}: {result.message}"
        )
    orbit = _orbit(model, method, multiple, disc, result, p, uv, iterations, started)
    if not orbit.success:
        return orbit
    m = minimal_multiple(model, orbit, p, uv, tol)
    return dataclasses.replace(orbit, minimal_multiple=m, elapsed_s=time.perf_counter() - started)


def _state_at(model, orbit, time_, p, u):
    """:math:`x` at ``time_`` on the orbit: its stored state there, else RK4 from the last
    stored time before it (split at the stiffness' jumps in time)."""
    t, X = orbit.t, orbit.x
    j = int(np.searchsorted(t, time_, side="right")) - 1
    scale = max(1.0, abs(time_))
    if abs(t[j] - time_) <= 1e-12 * scale:
        return X[:, j]
    if j + 1 < t.size and abs(t[j + 1] - time_) <= 1e-12 * scale:
        return X[:, j + 1]
    T = model.excitation_period(p)
    k = np.floor(t[j] / T)
    jumps = [k * T + s for s in model.jump_times(p)] + [
        (k + 1) * T + s for s in model.jump_times(p)
    ]
    edges = [t[j], *sorted(s for s in jumps if t[j] < s < time_), time_]
    x, f = X[:, j].astype(float), model.functions.rhs
    for a, b in zip(edges[:-1], edges[1:]):
        h = (b - a) / _BRIDGE_STEPS
        for i in range(_BRIDGE_STEPS):
            s = a + i * h
            k1 = np.asarray(f(s, x, p, u), float).ravel()
            k2 = np.asarray(f(s + h / 2, x + h / 2 * k1, p, u), float).ravel()
            k3 = np.asarray(f(s + h / 2, x + h / 2 * k2, p, u), float).ravel()
            k4 = np.asarray(f(s + h, x + h * k3, p, u), float).ravel()
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def minimal_multiple(
    model: Any, orbit: PeriodicOrbit, p: Any = None, u: Any = None, tol: float = 1e-12
) -> int:
    r"""The minimal period of ``orbit`` in excitation periods: the smallest divisor :math:`m`
    of its multiple :math:`n` with :math:`x(mT) = x(0)`.

    A solution of the :math:`T`-periodic forced system that returns to its state at
    :math:`t = 0` after :math:`mT` repeats from there, so its minimal period is :math:`mT`
    for the smallest such :math:`m`, a divisor of :math:`n` (Nayfeh & Balachandran 1995,
    *Applied Nonlinear Dynamics*, sec. 2.3). :math:`x(mT)` is the orbit's own stored state
    at :math:`mT` (the shooting grid holds every :math:`kT`) or, between collocation nodes,
    a few RK4 steps from the last node before it. The return counts when

    .. math:: \|x(mT) - x(0)\|_\infty \le \max(10^{-6}, \sqrt{\mathrm{tol}})\,\max(1, \|x\|_\infty),

    :math:`\sqrt{\mathrm{tol}}` of Newton's residual tolerance (1e-6 at the default 1e-12):
    far above the orbit's own discretisation error (1e-9 for shooting at 256 steps, 1e-10
    for collocation), far below the distance of a true :math:`nT` orbit from the orbit it
    bifurcated from, which grows like :math:`\sqrt{|\mu - \mu_c|}` and stays under
    :math:`10^{-6}` only within about :math:`10^{-12}` of the bifurcation value.

    Parameters
    ----------
    model : Model
        The model the orbit was found on.
    orbit : PeriodicOrbit
        The orbit (of period ``orbit.multiple`` T).
    p : array_like, optional
        The full parameter vector (default ``orbit.params``).
    u : array_like, optional
        The constant inputs (default zero).
    tol : float
        Newton's tolerance the orbit was found with.

    Returns
    -------
    int
        :math:`m`, a divisor of ``orbit.multiple`` (that multiple itself when no shorter
        period closes).
    """
    n = int(orbit.multiple)
    if n == 1:
        return 1
    p = model.parameter_values(orbit.params) if p is None else np.asarray(p, float)
    u = vector("u", u, len(model.inputs))
    T = model.excitation_period(p)
    x0 = np.asarray(orbit.state0, float)
    bound = max(MINIMAL_PERIOD_TOL, math.sqrt(tol)) * max(1.0, float(np.abs(orbit.x).max()))
    for m in range(1, n):
        if n % m == 0 and np.abs(_state_at(model, orbit, m * T, p, u) - x0).max() <= bound:
            return m
    return n


def _orbit(model, method, multiple, disc, result, p, u, iterations, started):
    """The :class:`PeriodicOrbit` of Newton's ``result`` on ``disc``."""
    w = result.w
    t, X = disc.orbit(w, p, u)
    y = along_times(model, "output", t, X, p)[0].ravel()
    M, Mp, Mu = disc.sensitivities(w, p, u)
    Tn = disc.period(p)
    K = getattr(disc, "K", 0)
    return PeriodicOrbit(
        model=model.name,
        params=model.parameter_dict(p),
        method=method.name,
        options=dict(disc.options),
        multiple=multiple,
        period=Tn,
        state0=disc.state0(w),
        t=t,
        x=X,
        y=y,
        y_range=(float(y.min()), float(y.max())),
        monodromy=np.asarray(M, float),
        dxT_dp=np.asarray(Mp, float),
        dxT_du=np.asarray(Mu, float),
        floquet=floquet(M, Tn, disc.trace_integral(w, p, u)),
        residual=float(result.residual),
        iterations=int(iterations),
        switching_times=tuple(float(v) for v in (w[len(w) - K :] if K else [])),
        success=bool(result.success),
        message=result.message,
        elapsed_s=time.perf_counter() - started,
        states=tuple(model.state_names),
        unknowns=w,
        discretisation=disc,
    )
