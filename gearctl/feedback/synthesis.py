r"""The entry :func:`stabilise`: find the target, linearise, design, verify.

For the orbit-targeting methods (:data:`SAMPLED`) the steps are

1. the target orbit (:func:`gearctl.orbits.find_orbit` by shooting at the loop's own
   resolution, so that the design's :math:`\Phi` is the orbit's monodromy);
2. its period map linearised with the held actuation
   (:func:`~gearctl.feedback.linearised.linearise`);
3. the design, looked up in :data:`DESIGNS` (:mod:`gearctl.feedback.designs`,
   :mod:`gearctl.feedback.riccati`);
4. verification on the nonlinear loop: its monodromy
   (:func:`~gearctl.feedback.sampled.loop_monodromy`), a controlled run from 2 % of the orbit
   size off the target (OGY: from the chaotic attractor, waiting for the capture), the
   capture radius and the robustness (:mod:`gearctl.feedback.verify`).

For the laws of Wang et al. (2017, section 4) (:data:`~gearctl.feedback.laws.LAWS`) the
derived model is simulated from the zero state and the orbit it settles on is found and
analysed.
"""

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gearctl import limits
from gearctl._validate import whole
from gearctl.errors import InputError
from gearctl.feedback.controllers import HeldController, LawController
from gearctl.feedback.designs import (
    design_dlqr,
    design_ogy,
    design_place,
    design_pyragas,
    nakajima_count,
)
from gearctl.feedback.laws import FOURIER_HARMONICS, LAW_TEXT, LAWS, law_function, law_model
from gearctl.feedback.linearised import actuation_index, linearise
from gearctl.feedback.result import ControlResult, Gains
from gearctl.feedback.riccati import periodic_riccati
from gearctl.feedback.sampled import (
    SampledLaw,
    lifted_terms,
    loop_monodromy,
    pyragas_terms,
    run_loop,
)
from gearctl.feedback.verify import (
    CAPTURE_TOL,
    capture_radius,
    distance_to_orbit,
    orbit_scale,
    stochastic_deviation,
)
from gearctl.orbits.floquet import sorted_multipliers

log = logging.getLogger(__name__)

SAMPLED = ("dlqr", "place", "ogy", "periodic-lqr", "pyragas")
"""The orbit-targeting (sampled-loop) methods."""

METHODS = SAMPLED + LAWS
"""Every method of :func:`stabilise`."""

DEFAULT_GAIN = {
    "dlqr": 1.0,
    "place": 0.2,
    "ogy": 0.05,
    "periodic-lqr": 1.0,
    "pyragas": 1.0,
    "linear": 0.8,
    "nonlinear": 0.07,
    "periodic-signal": 1.5,
    "constant-load": 0.6,
    "phase": 1.2,
}
"""The ``gain`` of each method when none is given."""

_GAIN_MEANING = {
    "dlqr": "the input weight R",
    "periodic-lqr": "the input weight R",
    "ogy": "the bound on the parameter change",
    "pyragas": "the half-width of the gain grid",
}
PYRAGAS_MAX_GAIN = 1e6
"""Largest ``pyragas`` gain-grid half-width: beyond it the controlled run overflows."""
_DENSE_PERIODS = 60  # held periods simulated densely for the figures (holds = 1)


@dataclass(frozen=True)
class Design:
    """A sampled design: the law's terms and the gain matrix.

    Parameters
    ----------
    terms : tuple
        :attr:`~gearctl.feedback.sampled.SampledLaw.terms`.
    K : ndarray
        The gain matrix (lifted rows, or one row per hold).
    bound : float, optional
        Bound on the actuation.
    rule : {"clip", "wait"}, optional
        What happens beyond the bound.
    extra : dict, optional
        Method-specific entries of the gains (``riccati_P0``, ``design_spectral_radius``).
    """

    terms: tuple
    K: np.ndarray
    bound: float = math.inf
    rule: str = "clip"
    extra: dict = field(default_factory=dict)


def _dlqr(model, p, target, lin, gain):
    K = design_dlqr(lin, gain)
    return Design(lifted_terms(K), K)


def _place(model, p, target, lin, gain):
    K = design_place(lin, gain)
    return Design(lifted_terms(K), K)


def _ogy(model, p, target, lin, gain):
    K = design_ogy(lin)
    return Design(lifted_terms(K), K, bound=gain, rule="wait")


def _periodic_lqr(model, p, target, lin, gain):
    M = lin.G.shape[0]
    times = np.arange(M) * target.period / M
    P = periodic_riccati(model, target, times, R=gain)
    f = model.functions
    Ks = [np.array(f.jac_u(t, lin.x_ref[:, j], p, 0)).T @ P[j] / gain for j, t in enumerate(times)]
    return Design(
        tuple(((0, Kj),) for Kj in Ks), np.vstack(Ks), extra={"riccati_P0": P[0].tolist()}
    )


def _pyragas(model, p, target, lin, gain):
    count = nakajima_count(target.multipliers)
    if count % 2:
        raise InputError(
            f"pyragas: the target orbit has {count} real Floquet multiplier(s) above 1 (an odd "
            "number); delayed feedback cannot stabilise it in a forced system (Nakajima 1997) "
            "-- use dlqr, place or ogy"
        )
    K, rho = design_pyragas(lin, gain)
    return Design(pyragas_terms(K, lin.G.shape[0]), K, extra={"design_spectral_radius": rho})


DESIGNS: dict[str, Callable[..., Design]] = {
    "dlqr": _dlqr,
    "place": _place,
    "ogy": _ogy,
    "periodic-lqr": _periodic_lqr,
    "pyragas": _pyragas,
}
"""Design of each sampled method: ``(model, p, target, lin, gain) -> Design``."""


def _checked_gain(method, multiple, gain):
    if method not in METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if isinstance(multiple, bool) or not isinstance(multiple, int | np.integer) or multiple < 1:
        raise InputError(f"multiple: expected a whole number >= 1, got {multiple!r}")
    gain = DEFAULT_GAIN[method] if gain is None else float(gain)
    if not math.isfinite(gain):
        raise InputError(f"gain: expected a finite number, got {gain!r}")
    if method in _GAIN_MEANING and not gain > 0:
        raise InputError(f"{method}: gain ({_GAIN_MEANING[method]}) must be positive, got {gain!r}")
    if method == "pyragas" and gain > PYRAGAS_MAX_GAIN:
        raise InputError(
            f"pyragas: the gain-grid half-width (gain) must be at most {PYRAGAS_MAX_GAIN:g}, "
            f"got {gain!r}"
        )
    if method == "place" and not 0 <= gain < 1:
        raise InputError(f"place: the pole radius (gain) must be in [0, 1), got {gain!r}")
    return gain


def stabilise(
    model: Any,
    params: dict | None = None,
    method: str = "dlqr",
    *,
    multiple: int = 1,
    gain: float | None = None,
    holds: int | None = None,
    actuation: str | None = None,
    guess: Any = None,
    phase: float = 0.0,
    periods: int = 60,
    steps_per_period: int = 256,
    seed: int = 1,
    capture: bool = True,
    robustness: bool = True,
    progress: Any = None,
) -> ControlResult:
    r"""Design a controller and verify it on the nonlinear system.

    Parameters
    ----------
    model : Model
        The model (one input).
    params : dict, optional
        Parameter values overriding the model's defaults.
    method : str, optional
        One of :data:`METHODS` (see :mod:`gearctl.feedback`).
    multiple : int, optional
        Period multiple :math:`n` of the target orbit (``phase``: the divisor :math:`q` of the
        signal frequency).
    gain : float, optional
        ``dlqr``/``periodic-lqr``: input weight :math:`R`; ``place``: pole radius; ``ogy``:
        bound :math:`\delta p_{\max}`; ``pyragas``: half-width of the gain grid; the laws of
        Wang et al. (2017): their amplitude (:math:`g`, :math:`k`, :math:`k`, :math:`F`,
        :math:`k`). Default :data:`DEFAULT_GAIN`.
    holds : int, optional
        Holds per excitation period (default 1; ``periodic-lqr`` and ``pyragas`` 32).
    actuation : str, optional
        ``"u"`` or a parameter name; default ``u``, for ``ogy`` the mean load ``Fm``.
    guess : optional
        Initial guess of the target orbit (as :func:`~gearctl.orbits.find_orbit` takes it).
    phase : float, optional
        :math:`\varphi` of the ``phase`` method, radians.
    periods : int, optional
        Length of the controlled run, in orbit periods (OGY: 20 times more, to wait for the
        capture; the laws: after 300 periods of transient).
    steps_per_period : int, optional
        RK4 steps per excitation period of the sampled loops.
    seed : int, optional
        Seed of the stochastic perturbations of the robustness run.
    capture : bool, optional
        Compute the capture radius (sampled loops except OGY).
    robustness : bool, optional
        Run the loop under the model's stochastic perturbations (sampled loops).
    progress : callable, optional
        ``progress(done, total)`` over the stages: target, design, controlled run, capture
        radius, robustness (the laws: uncontrolled run, controlled run, orbit).

    Returns
    -------
    ControlResult
        The target, the multipliers, the verification and the controller.

    Raises
    ------
    InputError
        For an unknown method, a bad ``multiple``, ``gain``, ``holds`` or ``actuation``, or
        ``pyragas`` on an orbit it cannot stabilise (Nakajima 1997).
    """
    started = time.perf_counter()
    gain = _checked_gain(method, multiple, gain)
    periods = whole("periods", periods, 1)
    # OGY runs 20 times longer, the laws add their transient: the run is checked before any work
    limits.check(
        "simulation_periods", "periods", 20 * periods + _LAW_TRANSIENT, "the controlled run"
    )
    if holds is not None:
        holds = whole("holds", holds, 1)
    p = model.parameter_values(params)
    if method in LAWS:
        return _stabilise_law(
            model, params, p, method, multiple, gain, float(phase), periods, started, progress
        )
    return _stabilise_sampled(
        model,
        params,
        p,
        method,
        gain,
        multiple=multiple,
        holds=holds or (32 if method in ("periodic-lqr", "pyragas") else 1),
        actuation=actuation or ("Fm" if method == "ogy" else "u"),
        guess=guess,
        periods=periods,
        steps=steps_per_period,
        seed=seed,
        capture=capture,
        robustness=robustness,
        started=started,
        progress=progress,
    )


def _stabilise_sampled(
    model,
    params,
    p,
    method,
    gain,
    *,
    multiple,
    holds,
    actuation,
    guess,
    periods,
    steps,
    seed,
    capture,
    robustness,
    started,
    progress=None,
):
    """Target -> linearise -> design -> verify, for the methods of :data:`SAMPLED`."""
    from gearctl.progress import counter

    advance = counter(progress, 5)
    if method != "ogy" and actuation != "u":
        raise InputError(
            f"{method}: the actuation is the model's input u (a parameter is OGY's actuation)"
        )
    if method == "ogy" and holds != 1:
        raise InputError("ogy: the parameter is changed once per orbit period (holds = 1)")
    actuation_index(model, actuation)  # before the orbit search: a model without it fails at once
    target, lin = _linearised_target(model, params, multiple, guess, holds, actuation, steps)
    advance()
    log.debug(
        "%s: target of period %g, |mu| max %.4g",
        method,
        target.period,
        max(abs(target.multipliers)),
    )
    design = DESIGNS[method](model, p, target, lin, gain)
    law = SampledLaw(design.terms, lin, design.bound, design.rule)
    advance()
    opts = {
        "holds": holds,
        "actuation": actuation,
        "gain": gain,
        "periods": periods * 20 if method == "ogy" else periods,
        "steps_per_period": steps,
        "multiple": multiple,
    }
    uncontrolled, X, A = _controlled_run(model, params, p, method, target, law, opts)
    log.debug("%s: controlled run of %d periods done", method, opts["periods"])
    advance()
    radius = capture_radius(model, p, law, target, steps) if capture and method != "ogy" else None
    advance()
    deviation = (
        stochastic_deviation(model, p, law, target, periods, steps, seed) if robustness else {}
    )
    advance()
    return _sampled_result(
        model,
        p,
        method,
        target,
        law,
        design,
        opts,
        (uncontrolled, X, A),
        radius,
        deviation,
        started,
    )


def _linearised_target(model, params, multiple, guess, holds, actuation, steps):
    """The target at the loop's own resolution (its Phi is then the monodromy), linearised."""
    from gearctl.orbits import Shooting, find_orbit

    target = find_orbit(
        model, params, multiple=multiple, guess=guess, method=Shooting(steps_per_period=steps)
    )
    return target, linearise(
        model, target, holds=holds, actuation=actuation, steps_per_period=steps
    )


def _controlled_run(model, params, p, method, target, law, opts):
    """The uncontrolled attractor and the controlled run (OGY: from the attractor)."""
    from gearctl.simulation import simulate

    steps, multiple = opts["steps_per_period"], opts["multiple"]
    uncontrolled = simulate(
        model, params, transient=200, periods=max(50, 4 * multiple), steps_per_period=steps
    )
    if method == "ogy":
        x0 = uncontrolled.poincare[:, -1]
    else:  # 2 % of the orbit size off the target, in the first two states
        n = len(model.states)
        x0 = (
            target.state0 + 0.02 * orbit_scale(target) * np.array([1.0, -1.0] + [0.0] * (n - 2))[:n]
        )
    X, A = run_loop(model, p, law, x0, opts["periods"], steps)
    return uncontrolled, X[:, 0, :], A[0]


def _dense_path(model, p, actuation, X, A, steps):
    """The first held periods, each simulated alone densely (figures; one hold per period)."""
    from gearctl.simulation import simulate

    paths = []
    for j in range(min(A.size, _DENSE_PERIODS)):
        over = model.parameter_dict(p)
        if actuation != "u":
            over[actuation] += float(A[j])
        sim = simulate(
            model,
            over,
            x0=X[:, j],
            transient=0,
            periods=1,
            u=[A[j]] if actuation == "u" else None,
            steps_per_period=steps,
        )
        paths.append(sim.x)
    return np.hstack(paths)


def _sampled_gains(model, p, law, design, target, opts, captured_at):
    lin, M = law.lin, law.lin.G.shape[0]
    extra = dict(design.extra)
    if captured_at is not None and law.rule == "wait":
        extra["periods_to_capture"] = int(captured_at)
    data = {
        "kind": "sampled",
        "holds_per_period": opts["holds"],
        "multiple": opts["multiple"],
        "hold_length": target.period / M,
        "actuation": opts["actuation"],
        "bound": None if math.isinf(law.bound) else law.bound,
        "rule": law.rule,
        "terms": law.gains(),
        "x_ref": lin.x_ref[:, :M].tolist(),
        "K": np.asarray(design.K).tolist(),
        "Phi": lin.Phi.tolist(),
        "Gamma": lin.Gamma.tolist(),
        **extra,
    }
    return Gains(data, model=model.name, params=model.parameter_dict(p), options=dict(opts))


def _sampled_result(model, p, method, target, law, design, opts, runs, radius, deviation, started):
    """The :class:`ControlResult` of a sampled loop: its multipliers and the run's verdict."""
    lin, M, steps = law.lin, law.lin.G.shape[0], opts["steps_per_period"]
    uncontrolled, X, A = runs
    closed_mu = sorted_multipliers(loop_monodromy(law))
    lifted = method in ("dlqr", "place", "ogy")
    design_mu = sorted_multipliers(lin.Phi - lin.Gamma @ design.K) if lifted else closed_mu
    strobe = X[:, ::M]
    dist = np.linalg.norm(strobe - target.state0[:, None], axis=0)
    final_distance = float(dist[-1])
    captured_at = next((k for k in range(dist.size) if np.all(dist[k:] < 1e-6)), None)
    scale = orbit_scale(target)
    stabilized = bool(np.abs(closed_mu).max() < 1 and final_distance < CAPTURE_TOL * (1 + scale))
    run = {
        "t": np.arange(X.shape[1]) * target.period / M,
        "x": X,
        "u": A,
        "strobe": strobe,
        "hold": target.period / M,
        "uncontrolled": uncontrolled,
    }
    if opts["holds"] == 1:
        run["dense"] = _dense_path(model, p, opts["actuation"], X, A, steps)
    msg = (
        "stabilised"
        if stabilized
        else f"not stabilised: max |closed-loop multiplier| = {np.abs(closed_mu).max():.3g}, "
        f"final distance {final_distance:.2e}"
    )
    return ControlResult(
        method=method,
        model=model.name,
        params=model.parameter_dict(p),
        target=target,
        open_loop_multipliers=target.multipliers,
        closed_loop_multipliers=closed_mu,
        design_multipliers=design_mu,
        stabilized=stabilized,
        final_distance=final_distance,
        control_rms=float(np.sqrt(np.mean(A**2))),
        control_max=float(np.abs(A).max()),
        gains=_sampled_gains(model, p, law, design, target, opts, captured_at),
        capture_radius=radius,
        robustness=deviation,
        run=run,
        law=HeldController(law),
        statespace=lin.statespace(),
        message=msg,
        elapsed_s=time.perf_counter() - started,
        options=opts,
    )


_LAW_TRANSIENT = 300  # periods before the laws' orbit is looked for


def _settled_orbit(controlled, over, tail, method, reference):
    """The period the controlled run settles on (None: none up to 32) and its orbit."""
    from gearctl.orbits import find_orbit
    from gearctl.sweeps import detect_period

    period = detect_period(tail) if method != "linear" else 1
    if period is None:
        target = find_orbit(controlled, over, multiple=1, guess=tail[:, -1], throw=False)
        return period, target
    # the linear law keeps the reference orbit; otherwise the last sample is checked against it
    guess = reference if method == "linear" else tail[:, 0]
    return period, find_orbit(controlled, over, multiple=period, guess=guess, throw=False)


def _stabilise_law(
    model, params, p, method, multiple, gain, phase, periods, started, progress=None
):
    """The laws of Wang et al. (2017): simulate the derived model from zero, find its orbit."""
    from gearctl.orbits import find_orbit
    from gearctl.progress import counter
    from gearctl.simulation import simulate

    advance = counter(progress, 3)
    reference = find_orbit(model, params, multiple=multiple) if method == "linear" else None
    controlled = law_model(model, method, gain, reference=reference, multiple=multiple, phase=phase)
    pc = np.r_[p, [gain] + ([phase] if method == "phase" else [])]
    over = controlled.parameter_dict(pc)
    uncontrolled = simulate(model, params, transient=200, periods=max(50, 4 * multiple))
    advance()
    sim = simulate(controlled, over, transient=0, periods=_LAW_TRANSIENT + periods)
    advance()
    period, target = _settled_orbit(
        controlled, over, sim.poincare[:, _LAW_TRANSIENT:], method, reference
    )
    advance()
    n_open = period * (multiple if method == "phase" else 1) if period else 1
    open_orbit = reference or find_orbit(model, params, multiple=n_open, throw=False)
    lf = law_function(controlled)
    u = np.array(lf.map(sim.t.size)(sim.t[None, :], sim.x, pc)).ravel()
    last = sim.poincare[:, -1]
    final_distance = distance_to_orbit(last, target, controlled, pc) if target.success else math.inf
    stabilized = bool(
        target.success and target.stable and final_distance < 1e-6 * (1 + np.ptp(target.x))
    )
    if method == "linear" and target.success:  # the distance to the reference orbit itself
        final_distance = distance_to_orbit(last, reference, model, p)
        stabilized = bool(target.stable and final_distance < 1e-4)
    message = (
        "the controlled system settles on no period up to 32 (still chaotic or quasi-periodic)"
        if period is None
        else ""
    )
    options = {"gain": gain, "multiple": multiple, "periods": _LAW_TRANSIENT + periods}
    data = {
        "kind": "law",
        "law": LAW_TEXT[method],
        "gain": gain,
        "multiple": multiple,
        **({"phi": phase} if method == "phase" else {}),
        **({"reference_fourier_harmonics": FOURIER_HARMONICS} if method == "linear" else {}),
    }
    return ControlResult(
        method=method,
        model=model.name,
        params=over,
        target=target,
        open_loop_multipliers=(
            open_orbit.multipliers if open_orbit.success else np.array([], complex)
        ),
        closed_loop_multipliers=target.multipliers,
        design_multipliers=np.array([], complex),
        stabilized=stabilized,
        final_distance=float(final_distance),
        control_rms=float(np.sqrt(np.mean(u**2))),
        control_max=float(np.abs(u).max()),
        gains=Gains(data, model=model.name, params=over, options=options),
        capture_radius=None,
        robustness={},
        run={
            "t": sim.t,
            "x": sim.x,
            "u": u,
            "strobe": sim.poincare,
            "uncontrolled": uncontrolled,
            "detected_period": period,
        },
        law=LawController(lf, pc),
        message=message or ("stabilised" if stabilized else target.message),
        elapsed_s=time.perf_counter() - started,
        options=options,
    )
