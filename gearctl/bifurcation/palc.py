r"""Pseudo-arclength continuation (PALC) of periodic orbits in one parameter: :func:`continuation`.

A periodic orbit of period :math:`nT(p)` is a zero of the discretised boundary-value problem
:math:`r(w, \lambda) = 0` of :mod:`gearctl.orbits` (shooting or collocation, through the
protocol ``residual``, ``jacobian``, ``sensitivities``, ``orbit``, ``check`` only; this
package never asks which method it is), with :math:`\lambda` one model parameter and the
others fixed. The solutions form curves :math:`z(s) = (w(s), \lambda(s))`.

A step of length :math:`h` from the point :math:`z_k` with unit tangent :math:`t_k`
(:mod:`gearctl.bifurcation.problem`) predicts :math:`z_k + h t_k` (Euler predictor) and
corrects by Newton on

.. math:: r(z) = 0, \qquad \langle t_k, z - z_k\rangle = h

(Keller 1977, "Numerical solution of bifurcation and nonlinear eigenvalue problems", in
Rabinowitz (ed.), *Applications of Bifurcation Theory*, Academic Press, 359--384; Allgower &
Georg 1990, *Introduction to Numerical Continuation Methods*, Chs. 2 and 6). Folds are
ordinary points of this system; ``disc.valid`` rejects a corrected point whose switching
instants left their order. The step adapts
(:mod:`gearctl.bifurcation.options`): it is halved when Newton fails, when the tangent turns
by more than ``max_angle`` or when a Floquet multiplier moves by more than
``max_multiplier_change``, so a sharp turn or a fast-changing test function cannot be stepped
over, and grows by 1.5 after easy steps. A step that leaves the interval of the parameter is
corrected onto its end, :math:`\lambda = \lambda_{\text{end}}`. Between every two accepted
points the test functions are compared and their zeros located
(:mod:`gearctl.bifurcation.detection`); both points of a sign change always belong to one
discretisation, because a collocation mesh is refitted only after the comparison.
"""

import logging
import math
import time
from dataclasses import asdict

import numpy as np

from gearctl.bifurcation.branch import (
    FAILURES,
    Branch,
    BranchPoint,
    KeptOrbit,
    Restart,
    SpecialPoint,
)
from gearctl.bifurcation.detection import _detect, _distance
from gearctl.bifurcation.options import ContinuationOptions
from gearctl.bifurcation.problem import _Problem, _refit
from gearctl.errors import InputError

logger = logging.getLogger(__name__)


def continuation(
    model,
    param,
    values,
    params=None,
    *,
    method=None,
    multiple=1,
    start=None,
    u=None,
    options=None,
    progress=None,
) -> Branch:
    r"""Continue a branch of periodic orbits in ``param`` from ``values[0]`` towards ``values[1]``.

    Parameters
    ----------
    model : Model
        The model.
    param : str
        The continued parameter.
    values : (float, float)
        Start and stop: the branch starts at ``start`` and is followed (through folds) until
        the parameter leaves the interval between them.
    params : dict, optional
        Values of the other parameters, overriding the model's defaults (checked).
    method : Shooting, Collocation, HarmonicBalance or str, optional
        Default ``Shooting()`` (exact at the backlash); ``"harmonic"``: ``HarmonicBalance()``.
    multiple : int
        Period ``multiple`` x T.
    start : None, PeriodicOrbit, Branch or SpecialPoint
        ``None``: :func:`gearctl.orbits.find_orbit` at ``values[0]``. A ``PeriodicOrbit``:
        start from it. A ``Branch``: go on from its last point in its direction (restart). A
        ``PD`` :class:`~gearctl.bifurcation.branch.SpecialPoint`: switch to the
        period-doubled branch there (``multiple`` is taken as twice the point's).
    u : sequence, optional
        Constant inputs.
    options : ContinuationOptions, optional
        Step control, detection and location settings.
    progress : callable, optional
        ``progress(done, total)`` after each accepted point, in per mille (``total`` 1000):
        the larger of the fraction of the way from the first point to ``values[1]`` and the
        fraction of ``options.max_points`` used, never decreasing (a fold turns back).

    Returns
    -------
    Branch
        The branch; ``success`` is False when it ended on a failure (see its ``message``).

    Raises
    ------
    InputError
        A bad argument, naming it.
    NumericalError
        When no starting orbit is found (or no period-doubled orbit at a PD point).
    """
    started = time.perf_counter()
    opts = options or ContinuationOptions()
    if not isinstance(opts, ContinuationOptions):
        raise InputError("options: expected a ContinuationOptions")
    method = _method(method)
    lo, hi = _interval(model, param, values)
    uv = np.zeros(len(model.inputs)) if u is None else np.asarray(u, float).ravel()
    prob, first, h0 = _start(
        model, method, param, (lo, hi), dict(params or {}), multiple, start, uv, opts
    )
    walk = _Walk(prob, first, h0, opts)
    end_reason = walk.run((min(lo, hi), max(lo, hi)), progress, hi)
    logger.debug("%s branch in %s: %d points, %s", model.name, param, len(walk.points), end_reason)
    return walk.branch(end_reason, method, param, (lo, hi), started)


def _interval(model, param, values):
    """``values`` as two different finite floats, once ``param`` is known to be a parameter."""
    if param not in model.parameter_names:
        raise InputError(
            f"param: unknown parameter {param!r} of model {model.name}; "
            f"choose from {', '.join(model.parameter_names)}"
        )
    try:
        lo, hi = (float(v) for v in values)
    except (TypeError, ValueError):
        raise InputError(f"values: expected (start, stop), got {values!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo == hi:
        raise InputError(f"values: start and stop must be finite and differ, got {lo!r}, {hi!r}")
    return lo, hi


def _start(model, method, param, interval, params, multiple, start, u, opts):
    """The problem, its first point and first step for each kind of ``start``."""
    from gearctl.orbits import PeriodicOrbit, Trajectory, find_orbit

    lo, hi = interval
    index = model.parameter_names.index(param)
    direction, first_value, switch = (1.0 if hi > lo else -1.0), lo, None
    if isinstance(start, Branch):
        first_value, direction = float(start.restart.value), float(start.restart.direction)
        start = Trajectory(start.restart.t, start.restart.x)
    elif isinstance(start, SpecialPoint):
        if start.type != "PD":
            raise InputError(f"start: branch switching is at a PD point, got a {start.type} point")
        switch, first_value = start, start.value
    p = model.parameter_values({**params, param: first_value})
    if not min(lo, hi) - 1e-12 <= first_value <= max(lo, hi) + 1e-12:
        raise InputError(
            f"start: the starting value {param} = {first_value:g} lies outside [{lo:g}, {hi:g}]"
        )
    if switch is not None:
        from gearctl.bifurcation.switching import _switched_start

        p = model.parameter_values(
            {k: v for k, v in switch.params.items() if k in model.parameter_names}
        )
        p[index] = first_value
        return _switched_start(model, method, switch, index, p, u, opts)
    orbit = start
    if not isinstance(start, PeriodicOrbit):
        orbit = find_orbit(
            model,
            model.parameter_dict(p),
            method=method,
            multiple=multiple,
            u=u,
            guess=start,
            tol=opts.newton.tol,
        )
    prob = _Problem(model, orbit.discretisation, index, p, u, opts)
    z0 = np.r_[orbit.unknowns, first_value]
    e = np.zeros(z0.size)
    e[-1] = direction
    return prob, prob.evaluate(z0, e), opts.step


def _method(method):
    """``method`` as a discretisation object (``None`` and ``"shooting"``: ``Shooting()``)."""
    from gearctl.orbits import Collocation, HarmonicBalance, Shooting

    if method is None or method == "shooting":
        return Shooting()
    if method == "collocation":
        return Collocation()
    if method == "harmonic":
        return HarmonicBalance()
    if isinstance(method, (Shooting, Collocation, HarmonicBalance)):
        return method
    raise InputError(
        "method: expected 'shooting', 'collocation', 'harmonic', Shooting(...), "
        f"Collocation(...) or HarmonicBalance(...), got {method!r}"
    )


def _record(q, step):
    """The :class:`BranchPoint` of the converged point ``q``."""
    from gearctl.orbits.floquet import classify

    stability, n_unstable = classify(q.mu)
    return BranchPoint(
        value=float(q.z[-1]),
        y_max=float(q.y.max()),
        y_min=float(q.y.min()),
        dte=q.dte,
        stable=stability == "stable",
        n_unstable=n_unstable,
        multipliers=q.mu,
        step=float(step),
        iterations=int(q.iterations),
    )


def _predict_correct(prob, a, h, opts):
    """One predictor-corrector step of length ``h`` from ``a``: ``(b, iterations, failure)``."""
    W = prob.weights(a.z.size)
    z_pred = a.z + h * a.t
    z, its, ok = prob.correct(z_pred, W * a.t, W * a.t @ z_pred, a.lu)
    if not (ok and prob.disc.valid(z[:-1], prob.params(z[-1]))):
        return None, its, "Newton failed"
    b = prob.evaluate(z, a.t, its)
    cos = float(W @ (a.t * b.t))
    if (
        math.acos(min(1.0, max(-1.0, cos))) > opts.max_angle
        or _distance(a.mu, b.mu) > opts.max_multiplier_change
    ):
        return b, its, "step too small"
    return b, its, None


def _onto_bound(prob, a, b, bounds):
    """The point between ``a`` and ``b`` (outside ``bounds``) corrected onto the nearer bound."""
    lam = b.z[-1]
    edge = bounds[0] if lam < bounds[0] else bounds[1]
    s = (edge - a.z[-1]) / (lam - a.z[-1])
    e = np.zeros(a.z.size)
    e[-1] = 1.0
    z, its, ok = prob.correct(a.z + s * (b.z - a.z), e, edge, a.lu)
    if not ok:
        return None, its, "Newton failed"
    return prob.evaluate(z, a.t, its), its, None


class _Walk:
    """The state of one run along a branch: the current point, the step and the records."""

    def __init__(self, prob, first, h, opts):
        self.prob, self.first, self.a, self.h, self.opts = prob, first, first, h, opts
        self.points = [_record(first, 0.0)]
        self.orbits = [KeptOrbit(0, *first.orbit)]
        self.special = []

    def run(self, bounds, progress, target):
        """Step until the branch ends; the end reason. ``progress`` gets the per mille done
        (towards ``target`` or ``max_points``, whichever is nearer to the end)."""
        z0, done = self.first.z[-1], 0
        while len(self.points) < self.opts.max_points:
            reason = self.step(bounds)
            if reason is not None:
                if progress is not None:
                    progress(1000, 1000)
                return reason
            if progress is not None:
                way = (self.a.z[-1] - z0) / (target - z0) if target != z0 else 1.0
                used = len(self.points) / self.opts.max_points
                done = max(done, int(1000 * min(max(way, used, 0.0), 1.0)))
                progress(done, 1000)
        return "maximum number of points"

    def step(self, bounds):
        """Try one step; None to go on (accepted, or retried with half the step), else why it ends."""
        prob, a, opts = self.prob, self.a, self.opts
        b, its, fail = _predict_correct(prob, a, self.h, opts)
        finished = False
        if fail is None and not bounds[0] <= b.z[-1] <= bounds[1]:
            b, its, fail = _onto_bound(prob, a, b, bounds)
            finished = fail is None
        if fail is not None:
            self.h /= 2
            return fail if self.h < opts.min_step else None
        reason = self._closes(b)
        if reason is not None:
            self.points.append(_record(b, self.h))
            self.a = b
            return reason
        self.special += _detect(prob, a, b, len(self.points) - 1)
        W = prob.weights(a.z.size)
        easy = (
            its <= opts.newton.max_iter // 2
            and float(W @ (a.t * b.t)) > math.cos(opts.max_angle / 2)
            and _distance(a.mu, b.mu) < opts.max_multiplier_change / 2
        )
        if not finished and prob.disc.check(b.z[:-1], prob.params(b.z[-1]), prob.u) is not None:
            b = _refit(prob, b)  # the orbit's switchings or the mesh's balance changed
            if b is None:
                return "discretisation failed"
        self.points.append(_record(b, self.h))
        if len(self.points) % opts.keep_every == 0:
            self.orbits.append(KeptOrbit(len(self.points) - 1, *b.orbit))
        self.h = min(1.5 * self.h, opts.max_step) if easy else self.h
        self.a = b
        return "bound reached" if finished else None

    def _closes(self, b):
        """Whether the branch ends at ``b``: back on the parent branch, or a closed loop."""
        prob, first = self.prob, self.first
        if prob.parent is not None and prob.half_gap(b) < 0:
            return "back on the period-n branch"
        n = len(prob.model.states)  # x(0) and the parameter: the coordinates every mesh shares
        if (
            len(self.points) > 10
            and math.hypot(*(b.z[:n] - first.z[:n]), b.z[-1] - first.z[-1]) < self.h
        ):
            return "closed loop"
        return None

    def branch(self, end_reason, method, param, asked, started):
        """The :class:`Branch` of the run."""
        prob, a, model = self.prob, self.a, self.prob.model
        if self.orbits[-1].index != len(self.points) - 1:
            self.orbits.append(KeptOrbit(len(self.points) - 1, *a.orbit))
        success = end_reason not in FAILURES
        if not success:
            message = (
                f"the branch ended at {param} = {a.z[-1]:.8g}: {end_reason} "
                f"(step {self.h:.2e}); try a smaller min_step or another method"
            )
        elif end_reason == "back on the period-n branch":
            message = (
                f"the branch met the period-{prob.disc.multiple // 2} orbit it was switched "
                f"from at {param} = {a.z[-1]:.8g}"
            )
        else:
            message = "ok"
        tt, X = a.orbit
        return Branch(
            model=model.name,
            param=param,
            bounds=asked,
            params=model.parameter_dict(prob.params(self.first.z[-1])),
            method=method.name,
            method_options=dict(prob.disc.options),
            multiple=prob.disc.multiple,
            options={
                k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self.opts).items()
            },
            points=tuple(self.points),
            orbits=tuple(self.orbits),
            special_points=tuple(self.special),
            end_reason=end_reason,
            success=success,
            message=message,
            restart=Restart(float(a.z[-1]), float(np.sign(a.t[-1]) or 1.0), tt, X),
            newton_steps=prob.steps,
            elapsed_s=time.perf_counter() - started,
        )
