r"""Simulation over many excitation periods: stroboscopic samples, time series, RMS of the DTE.

One entry function, :func:`simulate`, and three integrators behind it:

``"rk4"`` (default)
    Classical fixed-step Runge--Kutta (Kutta 1901; Hairer, Norsett & Wanner 1993, *Solving
    Ordinary Differential Equations I*) in the compiled engine (:mod:`gearctl.engine`), which
    every other algorithm uses too: steps of :math:`h = T/N` in the local time :math:`t - kT`
    of each period (the forcing is :math:`T`-periodic), split exactly at the contacts,
    separations and jumps of the stiffness, so the order stays 4.
``"cvodes"``
    CasADi's adaptive SUNDIALS integrator (variable-order BDF; Hindmarsh et al. 2005, *ACM
    Trans. Math. Softw.* 31) at tolerances ``rtol``/``atol``.
``"scipy"``
    ``scipy.integrate.solve_ivp`` (DOP853, the explicit Runge--Kutta method of order 8 of
    Hairer, Norsett & Wanner 1993) on the compiled right-hand side, the
    reference the others are checked against.

The dead zone makes :math:`\dot x = f` only piecewise smooth (its Jacobian jumps
when the teeth separate or touch). A fixed-step scheme that steps across a switching
loses order there; the engine steps to it instead, so the RK4 error falls like
:math:`h^4` (``studies/integrator_accuracy.py`` measures it on ``wang2017``).

The transient of :math:`N` periods is discarded and :math:`M` periods are kept; the
stroboscopic (Poincare) samples are the states at :math:`t = (N + k)T`, :math:`k = 1..M`.
The RMS is :math:`\sqrt{\frac{1}{MT}\int y^2\,dt}` over the kept periods,
integrated as a quadrature alongside the state (exact to the integrator's
accuracy, not a sum over samples).
"""

import logging
import math
import re
import time
import warnings
from dataclasses import dataclass, field
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from gearctl import limits
from gearctl._validate import vector, whole
from gearctl.engine import along, engine
from gearctl.errors import InputError, NumericalError
from gearctl.results import Result

log = logging.getLogger(__name__)

METHODS = ("rk4", "cvodes", "scipy")
BLOWUP = 1e12
"""A state larger than this is a blow-up (the run is stopped with an error)."""


@dataclass(frozen=True)
class SimulationResult(Result):
    """Result of :func:`simulate`. Arrays are states x time.

    A simulation that blows up raises :class:`~gearctl.errors.NumericalError`, so every
    result is a finished run.

    Attributes
    ----------
    model : str
        Name of the model.
    params : dict
        The full parameter set used.
    x0 : ndarray, shape (n_states,)
        Initial state at ``t = 0``.
    period : float
        Excitation period :math:`T`.
    t : ndarray, shape (n_t,)
        Sample times of the kept periods, from :math:`NT` to :math:`(N+M)T`.
    x : ndarray, shape (n_states, n_t)
        States at ``t``.
    y : ndarray, shape (n_t,)
        The output (the DTE) at ``t``.
    poincare : ndarray, shape (n_states, M)
        Stroboscopic (Poincare) samples of the states at :math:`t = (N+k)T`, :math:`k = 1..M`.
    rms : float
        RMS of the output over the kept periods.
    y_range : tuple of float
        (min, max) of the output over the samples of the kept periods.
    method : str
        Integrator: ``"rk4"``, ``"cvodes"`` or ``"scipy"``.
    options : dict
        Its settings (``transient``, ``periods``, steps or tolerances).
    elapsed_s : float
        Wall time of the run.
    states : tuple of str
        Names of the states.

    Notes
    -----
    Files store ``poincare`` as one state vector per kept period (the transpose), and keep
    the 0.1 key ``x_range`` beside ``y_range``.
    """

    kind: ClassVar[str] = "simulation"

    model: str
    params: dict
    x0: np.ndarray
    period: float
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    poincare: np.ndarray
    rms: float
    y_range: tuple[float, ...]
    method: str
    options: dict
    elapsed_s: float
    states: tuple[str, ...] = field(default=())

    @property
    def x_range(self) -> tuple[float, ...]:
        """The output's range: the 0.1 name of :attr:`y_range`, kept for scripts."""
        return self.y_range

    def extra_dict(self) -> dict:
        """The documented file keys: ``poincare`` as M x n_states, and ``x_range``.

        Returns
        -------
        dict
            ``poincare`` (one state vector per kept period) and ``x_range``.
        """
        return {"poincare": self.poincare.T, "x_range": list(self.y_range)}

    @classmethod
    def from_dict(cls, data: dict) -> "SimulationResult":
        """Rebuild from :meth:`to_dict` output (``poincare`` is stored transposed).

        Parameters
        ----------
        data : dict
            The ``data`` member of a ``simulation.json`` file.

        Returns
        -------
        SimulationResult
            The result.
        """
        return super().from_dict({**data, "poincare": np.asarray(data["poincare"], float).T})


def _finite(arr, what, model):
    a = np.asarray(arr, float)
    bad = ~np.isfinite(a) | (np.abs(a) > BLOWUP)
    if bad.any():
        raise NumericalError(
            f"numerical blow-up in {what} of model {model}: the state reached "
            f"{'NaN/inf' if not np.isfinite(a).all() else 'over 1e12'}; "
            "check the parameters (e.g. negative stiffness) or the step size"
        )
    return a


def _check_work(transient: int, periods: int, samples: int, steps: int) -> None:
    """Refuse a run beyond the limits of :mod:`gearctl.limits` (``steps`` 0: adaptive)."""
    longer = "transient" if transient > periods else "periods"
    limits.check(
        "simulation_samples",
        "periods" if periods >= samples else "samples_per_period",
        periods * samples + 1,
        "periods x samples_per_period + 1",
    )
    limits.check("simulation_periods", longer, transient + periods, "transient + periods")
    if steps:
        limits.check(
            "rk4_steps",
            longer if transient + periods >= steps else "steps_per_period",
            (transient + periods) * steps,
            "(transient + periods) x steps_per_period",
        )


def simulate(
    model: Any,
    params: dict | None = None,
    *,
    x0: Any = None,
    transient: int = 300,
    periods: int = 100,
    method: str = "rk4",
    steps_per_period: int = 512,
    samples_per_period: int = 64,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    u: Any = None,
    progress: Any = None,
) -> SimulationResult:
    r"""Integrate ``model`` over ``transient + periods`` excitation periods from ``x0`` at ``t = 0``.

    Parameters
    ----------
    model : Model
        The model.
    params : dict, optional
        Parameter values overriding the model's defaults (checked against the admissible ranges).
    x0 : sequence, optional
        Initial state; default the zero state (as in Wang et al. 2017).
    transient : int
        :math:`N`: periods discarded.
    periods : int
        :math:`M`: periods kept.
    method : {"rk4", "cvodes", "scipy"}
        The integrator.
    steps_per_period : int
        RK4 steps per excitation period (``rk4`` only); the error falls like :math:`h^4`, about 1e-10
        at the default 512 for ``wang2017``.
    samples_per_period : int
        Time-series samples per kept period (and the resolution of ``y_range``).
    rtol : float
        Relative tolerance of ``cvodes`` and ``scipy``.
    atol : float
        Absolute tolerance of ``cvodes`` and ``scipy``.
    u : sequence, optional
        Constant input values (default zero).
    progress : callable, optional
        ``progress(done, total)`` in periods of ``transient + periods``: for ``rk4`` between
        chunks of the engine's run (a long run is then split at whole periods, where the
        contact state is read again from the state: the same numbers unless the state lies
        exactly on a contact boundary at a period's end), for ``scipy`` as the integration
        passes each period; not for ``cvodes``.

    Returns
    -------
    SimulationResult
        The kept periods, their stroboscopic samples and the RMS of the output.

    Raises
    ------
    InputError
        Bad arguments, or work beyond a limit of :mod:`gearctl.limits`.
    NumericalError
        The solution blew up (overflow or NaN) or the integrator failed.
    """
    started = time.perf_counter()
    if method not in METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    transient = whole("transient", transient, 0)
    periods = whole("periods", periods, 1)
    samples_per_period = whole("samples_per_period", samples_per_period, 1)
    if method == "rk4":
        steps_per_period = whole("steps_per_period", steps_per_period, 1)
    _check_work(transient, periods, samples_per_period, steps_per_period if method == "rk4" else 0)
    p = model.parameter_values(params)
    x0 = model.state_vector(x0)
    uv = vector("u", u, len(model.inputs))
    T = model.excitation_period(p)
    if method == "rk4":
        xs, q = rk4_trajectory(
            model, p, x0, uv, transient, periods, steps_per_period, samples_per_period, progress
        )
        options = {"steps_per_period": steps_per_period}
    else:
        xs, q, options = _run_adaptive(
            model,
            p,
            x0,
            uv,
            T,
            transient,
            periods,
            samples_per_period,
            method,
            rtol,
            atol,
            progress,
        )
    xs = _finite(xs, "the simulation", model.name)
    t = T * (transient + np.arange(periods * samples_per_period + 1) / samples_per_period)
    y = along(model, "output", t.size, t, xs, p)[0].ravel()
    y = _finite(y, "the output", model.name)
    rms = math.sqrt(max(float(q), 0.0) / (periods * T))
    options.update(transient=transient, periods=periods, samples_per_period=samples_per_period)
    elapsed = time.perf_counter() - started
    log.debug(
        "simulate %s by %s: %d + %d periods in %.3f s",
        model.name,
        method,
        transient,
        periods,
        elapsed,
    )
    return SimulationResult(
        model=model.name,
        params=model.parameter_dict(p),
        x0=x0,
        period=T,
        t=t,
        x=xs,
        y=y,
        poincare=xs[:, samples_per_period::samples_per_period],
        rms=rms,
        y_range=(float(y.min()), float(y.max())),
        method=method,
        options=options,
        elapsed_s=elapsed,
        states=tuple(model.state_names),
    )


def rk4_trajectory(
    model: Any,
    p: np.ndarray,
    x0: np.ndarray,
    u: np.ndarray,
    transient: int,
    periods: int,
    steps: int,
    samples: int,
    progress: Any = None,
) -> tuple[np.ndarray, float]:
    r"""The engine's RK4 run that :func:`simulate` makes: a transient, then sampled periods.

    Parameters
    ----------
    model : Model
        The model.
    p : ndarray
        The full parameter vector (model order).
    x0 : ndarray
        The state at ``t = 0``.
    u : ndarray
        The constant inputs.
    transient : int
        Periods run first and discarded.
    periods : int
        Periods kept.
    steps : int
        RK4 steps per excitation period; a multiple of ``samples``.
    samples : int
        Samples per kept period.
    progress : callable, optional
        ``progress(done, total)`` in periods, called between chunks of the run (see
        :data:`CHUNK_STEPS`). The run is split whether or not it is given, so a long run
        answers Ctrl-C within one chunk and its numbers do not depend on the bar.

    Returns
    -------
    X : ndarray, shape (n_states, periods * samples + 1)
        The states at the samples, the kept periods' start first.
    q : float
        :math:`\int y^2\,dt` over the kept periods.

    Raises
    ------
    InputError
        When ``steps`` is not a multiple of ``samples``.
    NumericalError
        When the transient blows up.
    """
    if steps % samples:
        raise InputError(
            f"steps_per_period ({steps}) must be a multiple of samples_per_period ({samples})"
        )
    eng = engine(model)
    total = transient + periods
    chunk = max(1, CHUNK_STEPS // steps)  # periods per call: Ctrl-C and progress between calls
    x = x0
    if progress is not None:
        progress(0, total)
    for k in range(0, transient, chunk):
        n = min(chunk, transient - k)
        run = eng.run(
            x[None], p[None], u[None], steps_per_period=steps, count=n * steps, k0=k * steps
        )
        x = _finite(run.x[0], "the transient", model.name)
        if progress is not None:
            progress(k + n, total)
    kept, quads = [x[:, None]], []
    for k in range(transient, total, chunk):
        n = min(chunk, total - k)
        run = eng.run(
            x[None],
            p[None],
            u[None],
            steps_per_period=steps,
            count=n * steps,
            k0=k * steps,
            every=steps // samples,
        )
        x = run.x[0]
        kept.append(run.samples[0].T)
        quads.append(run.quad[0])
        if progress is not None:
            progress(k + n, total)
    # one sum over all periods' quadratures, in order: the same float as one run's
    return np.hstack(kept), float(np.concatenate(quads).sum())


CHUNK_STEPS = 1_000_000
"""RK4 steps per engine call of :func:`rk4_trajectory` (0.1 to 0.2 s for ``wang2017``):
progress is reported and Ctrl-C is answered between calls, never inside the engine's loop."""


CVODES_MIN_STEP = 1e-16
"""The smallest ``cvodes`` step, relative to the period; a smaller one stops the run."""


def _cvodes_reason(exc):
    """The CVODES return flag (e.g. ``CV_ERR_FAILURE``) of a CasADi error, on one line."""
    text = str(exc)
    flag = re.search(r'returned "(\w+)"', text)
    if flag:
        return f"CVODES returned {flag.group(1)}"
    last = " ".join(text.split())
    return last if len(last) <= 200 else last[:197] + "..."


def _run_adaptive(model, p, x0, u, T, transient, periods, samples, method, rtol, atol, progress):
    f = model.functions
    n = len(model.states)
    t_keep = T * (transient + np.arange(periods * samples + 1) / samples)
    if method == "cvodes":
        s = model.symbolic
        dae = {
            "t": s.t,
            "x": s.state,
            "p": ca.vertcat(s.param, s.input),
            "ode": s.rhs_expr,
            "quad": s.output_expr**2,
        }
        # The step limits stop a blow-up instead of letting CVODES crawl on at t + h == t (a
        # state near overflow made it take 10**7 steps of 1e-40 and print a warning per step):
        # a step below CVODES_MIN_STEP * T fails the run. Such a step is below the rounding level of
        # t >= T, so no run that makes progress is changed by it (1e-12 changed the first step). The
        # per-evaluation and SUNDIALS warnings are silenced: the failure becomes one error.
        opts = {
            "abstol": atol,
            "reltol": rtol,
            "max_num_steps": 10**7,
            "quad_err_con": True,
            "min_step_size": CVODES_MIN_STEP * T,
            "show_eval_warnings": False,
            "disable_internal_warnings": True,
        }
        try:
            if transient:
                F = ca.integrator("transient", "cvodes", dae, 0.0, t_keep[0], opts)
                x0 = np.array(F(x0=x0, p=np.r_[p, u])["xf"]).ravel()
                x0 = _finite(x0, "the transient", model.name)
            F = ca.integrator("kept", "cvodes", dae, t_keep[0], t_keep[1:], opts)
            out = F(x0=x0, p=np.r_[p, u])
        except RuntimeError as exc:
            raise NumericalError(
                f"cvodes failed on model {model.name}: {_cvodes_reason(exc)}; the state "
                "probably blew up: check the parameters (e.g. a huge load or negative stiffness)"
            ) from None
        xs = np.hstack([np.asarray(x0, float)[:, None], np.array(out["xf"])])
        return xs, float(np.array(out["qf"])[0, -1]), {"rtol": rtol, "atol": atol}
    from scipy.integrate import solve_ivp

    total = transient + periods
    passed = [0, 0.0]  # periods reported, and when (perf_counter)
    if progress is not None:
        progress(0, total)

    def rhs(t, z):
        if progress is not None and t >= (passed[0] + 1) * T:  # a period passed: report it
            now = time.perf_counter()
            if now - passed[1] > 0.1:  # at most ten redraws a second
                passed[:] = min(int(t / T), total), now
                progress(passed[0], total)
        return np.r_[np.array(f.rhs(t, z[:n], p, u)).ravel(), float(f.output(t, z[:n], p)) ** 2]

    def blowup(t, z):  # a terminal event: the state left |x| <= BLOWUP (the quadrature aside)
        return BLOWUP - np.max(np.abs(z[:n])) if np.isfinite(z[:n]).all() else -1.0

    blowup.terminal = True

    def solve(span, z0, **kw):
        # NumPy's overflow warnings on the way to a failure are replaced by the one error below.
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            sol = solve_ivp(
                rhs, span, z0, method="DOP853", rtol=rtol, atol=atol, events=blowup, **kw
            )
        if sol.status == 1:
            raise NumericalError(
                f"numerical blow-up in scipy on model {model.name}: the state reached "
                f"over 1e12 at t = {sol.t[-1]:.6g}; check the parameters (e.g. a huge load "
                "or negative stiffness)"
            )
        if not sol.success:
            raise NumericalError(f"scipy failed on model {model.name}: {sol.message}")
        return sol

    z0 = np.r_[x0, 0.0]
    if transient:
        sol = solve((0.0, t_keep[0]), z0)
        z0 = np.r_[sol.y[:n, -1], 0.0]
    sol = solve((t_keep[0], t_keep[-1]), z0, t_eval=t_keep)
    if progress is not None:
        progress(total, total)
    return sol.y[:n], float(sol.y[n, -1]), {"rtol": rtol, "atol": atol}
