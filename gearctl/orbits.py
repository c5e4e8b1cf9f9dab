r"""Periodic orbits of the forced gear models, by shooting or collocation, with exact monodromy matrices.

The problem
-----------
Find :math:`x(t)` with :math:`\dot x = f(t, x, p, u)` and :math:`x(nT) = x(0)`, where
:math:`T(p)` is the excitation period and ``multiple`` :math:`n \ge 1` selects
subharmonic orbits. The forcing fixes the period and the phase, so unlike an
autonomous orbit this boundary-value problem needs **no phase condition** and no
unknown period: the stroboscopic map is the Poincare map, and the monodromy
:math:`M = \partial x(nT)/\partial x(0)` has no trivial multiplier.

One entry function, :func:`find_orbit`, with the method as an object:

:class:`Shooting` ``(segments=1, steps_per_period=256)``
    Single or multiple shooting on the engine's RK4 (:mod:`gearctl.engine`: each step split
    exactly at the contact/separation instants and at the jumps of the stiffness in time).
    Each segment's end state and its derivatives with respect to the start state, the
    parameters and the inputs come from the tangent carried through the same steps. For
    the continuous dead-zone field the saltation matrix at a switching is the identity, so
    these derivatives are the monodromy of the true flow up to the integration error.
:class:`Collocation` ``(intervals=60, degree=4, points="legendre", split_at_switches=True)``
    Orthogonal collocation of degree ``d`` on ``intervals`` mesh intervals over
    :math:`[0, nT]`, the interpolating polynomial through the interval's start and
    its ``d`` Gauss--Legendre (or Radau) points. The dead zone's kinks would reduce
    collocation to low order, so the mesh is **split at the contact/separation
    instants** :math:`\tau_k`: they are unknowns, fixed by
    :math:`g_{c_k}(\tau_k, x(\tau_k)) = 0` (the model's switching functions), found
    from the initial guess and refined with the solution by Newton; inside a segment
    the field is smooth and Gauss collocation keeps its order :math:`2d` at the mesh
    points. If the converged orbit crosses a switching surface where the mesh does
    not expect it, the mesh is rebuilt from that orbit and the solve repeated. With
    ``split_at_switches=False`` (or a smooth model) the mesh is uniform.

The shared protocol
-------------------
Both methods produce a :class:`Discretisation`; continuation, Floquet analysis and
control code use only these members and never branch on the method::

    disc.period(p)                  -> nT, the orbit's period
    disc.residual(w, p, u)          -> r        (F(w, p) = 0 defines the orbit)
    disc.jacobian(w, p, u)          -> (dr/dw, dr/dp, dr/du); wrt_params=False: (dr/dw, None, None)
                                       (dr/dw: dense for shooting, SciPy sparse for collocation)
    disc.state0(w)                  -> x(0)
    disc.orbit(w, p, u)             -> (t, X)   states x time over [0, nT]
    disc.sensitivities(w, p, u)     -> (M, dx(nT)/dp, dx(nT)/du) of the nT map from x(0)
    disc.trace_integral(w, p, u)    -> integral of tr df/dx along the orbit (Liouville)
    disc.check(w, p, u)             -> None, or why the discretisation no longer fits the orbit
    disc.newton_step(w, p, u)       -> (r, -J^-1 r)  (one fused call where it pays)
    method.discretise(model, multiple, guess, p, u) -> (disc, w0)

``w`` is a flat vector of the discretisation's unknowns; ``p`` the full parameter
vector (model order) and ``u`` the constant inputs. The Jacobians are exact (AD).
:func:`newton` solves :math:`r(w) = 0` for any discretisation.
"""

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np
from gearctl.codegen import buffered
from gearctl.engine import Segments
from gearctl.errors import InputError, NumericalError
from gearctl.floquet import floquet
from gearctl.simulation import simulate

METHODS = ("shooting", "collocation")


def _whole(name, value, low):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise InputError(f"{name}: expected a whole number >= {low}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class Trajectory:
    """A guess or a solution on :math:`[0, nT]`: times ``t`` and states ``x`` (states x time)."""

    t: np.ndarray
    x: np.ndarray

    def at(self, times):
        """States at ``times`` by linear interpolation (states x times)."""
        return np.vstack([np.interp(times, self.t, xi) for xi in self.x])


class Discretisation:
    """The protocol every periodic-orbit discretisation implements (see the module docstring)."""

    model = None
    multiple = 1
    options = {}

    def period(self, p):
        return self.multiple * self.model.excitation_period(p)

    def residual(self, w, p, u):
        raise NotImplementedError

    def jacobian(self, w, p, u, wrt_params=True):
        raise NotImplementedError

    def state0(self, w):
        return np.asarray(w[: len(self.model.states)], float)

    def orbit(self, w, p, u):
        raise NotImplementedError

    def sensitivities(self, w, p, u):
        raise NotImplementedError

    def trace_integral(self, w, p, u):
        raise NotImplementedError

    def check(self, w, p, u):
        return None

    def newton_step(self, w, p, u):
        """``(r, dw)``: the residual at ``w`` and the Newton correction :math:`-J^{-1}r`."""
        raise NotImplementedError


@lru_cache(maxsize=64)
def _along(model, what, count):
    """The trace of df/dx, the switching functions or the output of ``model``, mapped over ``count`` points."""
    s, f = model.symbolic, model.functions
    if what == "trace":
        fn = ca.Function("trace", [s.t, s.state, s.param, s.input], [ca.trace(ca.jacobian(s.rhs_expr, s.state))])
    else:
        fn = {"switches": f.switches, "output": f.output}[what]
    return fn.map(count)


def _on(model, what, t, *args):
    """The outputs of :func:`_along` at the times ``t`` (1-D) and the states, parameters (, inputs) ``args``."""
    t = np.asarray(t, float)
    return buffered(_along(model, what, t.size))(t, *args)


# -- shooting ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Shooting:
    """Single (``segments=1``) or multiple shooting, ``segments`` per excitation period.

    Parameters
    ----------
    segments : int
        Shooting segments per excitation period; must divide ``steps_per_period``.
    steps_per_period : int
        Step-aligned RK4 steps per excitation period (accuracy ~1e-9 at 256, see
        ``studies/integrator_accuracy.md``).
    """

    segments: int = 1
    steps_per_period: int = 256
    name = "shooting"

    def __post_init__(self):
        _whole("Shooting segments", self.segments, 1)
        _whole("Shooting steps_per_period", self.steps_per_period, 2)
        if self.steps_per_period % self.segments:
            raise InputError(f"Shooting: segments ({self.segments}) must divide steps_per_period "
                             f"({self.steps_per_period})")

    def discretise(self, model, multiple, guess, p, u):
        disc = ShootingProblem(model, multiple, self.segments, self.steps_per_period)
        starts = guess.at(disc.segment_times(p)[:-1])
        return disc, starts.T.ravel()


class ShootingProblem(Discretisation):
    r"""Multiple shooting: unknowns :math:`w = (s_0, \dots, s_{m-1})`, the states at the segment starts;
    residual :math:`r_j = \varphi_j(s_j) - s_{j+1}` (:math:`s_m = s_0`), :math:`m` = segments x multiple.
    The monodromy is the product of the segment Jacobians :math:`G_{m-1}\cdots G_0`."""

    def __init__(self, model, multiple, segments, steps_per_period):
        self.model, self.multiple = model, multiple
        self.n, self.m = len(model.states), segments * multiple
        self.length = steps_per_period // segments
        self.steps_per_period = steps_per_period
        self.options = {"segments": segments, "steps_per_period": steps_per_period}
        seg = Segments(model, steps_per_period, self.length)
        self._end, self._jac, self._sens, self._path = seg.end, seg.jac, seg.sens, seg.path
        self._last = {}
        self._k0 = (np.arange(self.m) % segments) * self.length
        self._shift = np.kron(np.eye(self.m, k=1) + np.eye(self.m, k=1 - self.m), np.eye(self.n))

    def segment_times(self, p):
        return np.arange(self.m + 1) * self.length * self.model.excitation_period(p) / self.steps_per_period

    def _starts(self, w):
        return np.asarray(w, float).reshape(self.m, self.n).T

    def _periodic(self, G):
        r"""Dense :math:`\partial r/\partial w`: the segment Jacobians on the diagonal, minus the cyclic shift
        (segments x states unknowns: small)."""
        J = -self._shift.copy()
        for j in range(self.m):
            J[j * self.n:(j + 1) * self.n, j * self.n:(j + 1) * self.n] += G[:, j * self.n:(j + 1) * self.n]
        return J

    def _call(self, f, w, p, u):
        """``f`` at ``(w, p, u)``, remembered per function for the last point: continuation and
        :func:`find_orbit` ask for the Jacobian and the sensitivities (or the path twice) at one point."""
        key = (np.asarray(w, float).tobytes(), np.asarray(p, float).tobytes(), np.asarray(u, float).tobytes())
        last = self._last.get(id(f))
        if last is None or last[0] != key:
            last = self._last[id(f)] = key, f(self._starts(w), self._k0, p, u)
        return last[1]

    def _gap(self, xe, w):
        r""":math:`r_j = \varphi_j(s_j) - s_{j+1}` from the segment ends ``xe``."""
        return (xe - np.roll(self._starts(w), -1, axis=1)).T.ravel()

    def residual(self, w, p, u):
        xe, = self._call(self._end, w, p, u)
        return self._gap(xe, w)

    def newton_step(self, w, p, u):
        """Dense: the system has only segments x states unknowns."""
        xe, G = self._call(self._jac, w, p, u)
        r = self._gap(xe, w)
        return r, -np.linalg.solve(self._periodic(G), r)

    def jacobian(self, w, p, u, wrt_params=True):
        if not wrt_params:
            _, G = self._call(self._jac, w, p, u)
            return self._periodic(G), None, None
        _, G, Gp, Gu = self._call(self._sens, w, p, u)
        return (self._periodic(G),
                np.vstack(np.split(Gp, self.m, axis=1)), np.vstack(np.split(Gu, self.m, axis=1)))

    def orbit(self, w, p, u):
        X, = self._call(self._path, w, p, u)
        X = np.hstack([self._starts(w)[:, :1], X])
        return self.segment_times(p)[-1] * np.arange(X.shape[1]) / (X.shape[1] - 1), X

    def sensitivities(self, w, p, u):
        _, G, Gp, Gu = (np.split(a, self.m, axis=1) for a in self._call(self._sens, w, p, u))
        M, Mp, Mu = np.eye(self.n), np.zeros_like(Gp[0]), np.zeros_like(Gu[0])
        for Gj, Gpj, Guj in zip(G, Gp, Gu):
            M, Mp, Mu = Gj @ M, Gj @ Mp + Gpj, Gj @ Mu + Guj
        return M, Mp, Mu

    def trace_integral(self, w, p, u):
        t, X = self.orbit(w, p, u)
        tr = _on(self.model, "trace", t, X, p, u)[0].ravel()
        h = t[1] - t[0]
        if (t.size - 1) % 2 == 0:  # composite Simpson on the step grid, O(h^4) like the steps
            return float(h / 3 * (tr[0] + tr[-1] + 4 * tr[1:-1:2].sum() + 2 * tr[2:-1:2].sum()))
        return float(np.trapezoid(tr, t))


# -- collocation -------------------------------------------------------------------------------------------
@lru_cache(maxsize=32)
def collocation_coefficients(degree, points):
    r"""Collocation nodes :math:`c_0 = 0 < c_1..c_d`, derivative matrix ``C`` (``C[r, j]`` =
    :math:`L_r'(c_j)`), end weights ``D`` (:math:`L_r(1)`) and quadrature weights ``B``
    (:math:`\int_0^1 L_r`) of the Lagrange basis through the nodes."""
    c = np.r_[0.0, ca.collocation_points(degree, points)]
    C, D, B = np.zeros((degree + 1, degree + 1)), np.zeros(degree + 1), np.zeros(degree + 1)
    for r in range(degree + 1):
        L = np.poly1d([1.0])
        for j in range(degree + 1):
            if j != r:
                L *= np.poly1d([1.0, -c[j]]) / (c[r] - c[j])
        D[r], B[r] = L(1.0), np.polyint(L)(1.0)
        C[r] = np.polyder(L)(c)
    return c, C, D, B


@dataclass(frozen=True)
class Collocation:
    """Orthogonal collocation on a mesh split at the backlash switching instants.

    Parameters
    ----------
    intervals : int
        Mesh intervals over the whole orbit :math:`[0, nT]` (distributed over the
        smooth segments in proportion to their length, at least one each).
    degree : int
        Collocation degree :math:`d` (1..9); Gauss--Legendre is of order :math:`2d`
        at the mesh points on smooth segments.
    points : {"legendre", "radau"}
    split_at_switches : bool
        Put mesh points at the contact/separation instants, found with the solution.
    """

    intervals: int = 60
    degree: int = 4
    points: str = "legendre"
    split_at_switches: bool = True
    name = "collocation"

    def __post_init__(self):
        _whole("Collocation intervals", self.intervals, 1)
        _whole("Collocation degree", self.degree, 1)
        if self.degree > 9:
            raise InputError(f"Collocation degree: at most 9, got {self.degree}")
        if self.points not in ("legendre", "radau"):
            raise InputError(f"Collocation points: expected 'legendre' or 'radau', got {self.points!r}")

    def discretise(self, model, multiple, guess, p, u):
        Tn = multiple * model.excitation_period(p)
        events = _events(model, guess, p, u) if self.split_at_switches else []
        bounds = np.r_[0.0, [e[0] for e in events], Tn]
        counts = _allocate(self.intervals, np.diff(bounds))
        disc = CollocationProblem(model, multiple, self, counts, tuple(e[1] for e in events))
        t_nodes = disc.node_times(bounds)
        X = guess.at(t_nodes.ravel()).reshape(disc.n, *t_nodes.shape)
        w0 = np.r_[X.transpose(1, 2, 0).ravel(), bounds[1:-1]]
        return disc, w0


def _events(model, guess, p, u):
    """Sign changes of the switching functions along ``guess``: [(time, component)], sorted, merged."""
    f = model.functions.switches
    if f.size1_out(0) == 0:
        return []
    g = _on(model, "switches", guess.t, guess.x, p, u)[0]
    events = []
    for c, gc in enumerate(g):
        nz = np.nonzero(gc)[0]  # a sample exactly on the surface (a mesh point placed there) is skipped over
        for i, j in zip(nz[:-1], nz[1:]):
            if gc[i] * gc[j] < 0:
                t, dt = guess.t[i], guess.t[j] - guess.t[i]
                events.append((guess.t[i + 1] if j > i + 1 else t + gc[i] / (gc[i] - gc[j]) * dt, c))
    events.sort()
    merged = []
    span = guess.t[-1] - guess.t[0]
    for e in events:  # coincident surfaces (b = 0): one mesh point serves both
        if not merged or e[0] - merged[-1][0] > 1e-9 * span:
            merged.append(e)
    return merged


def _allocate(total, lengths):
    """Whole numbers >= 1 summing to max(total, len) in proportion to ``lengths`` (largest remainders)."""
    k = len(lengths)
    total = max(total, k)
    share = np.asarray(lengths) / np.sum(lengths) * (total - k)
    counts = 1 + np.floor(share).astype(int)
    for i in np.argsort(share - np.floor(share))[::-1][: total - counts.sum()]:
        counts[i] += 1
    return tuple(int(c) for c in counts)


@lru_cache(maxsize=32)
def _collocation_functions(model, multiple, degree, points, counts, components):
    """Residual and Jacobians of the collocation equations for one mesh layout (built once per layout)."""
    n, d, N, K = len(model.states), degree, sum(counts), len(components)
    s, fn = model.symbolic, model.functions
    c, C, D, _ = collocation_coefficients(degree, points)
    # one interval: x_i, the d collocation states, the next mesh state, its start and length
    xi, Xc, xnext = ca.SX.sym("xi", n), ca.SX.sym("Xc", n, d), ca.SX.sym("xnext", n)
    ti, hi, p, u = ca.SX.sym("ti"), ca.SX.sym("hi"), s.param, s.input
    Zi = ca.horzcat(xi, Xc)
    coll = [ca.mtimes(Zi, ca.DM(C[:, j])) - hi * fn.rhs(ti + c[j] * hi, Xc[:, j - 1], p, u) for j in range(1, d + 1)]
    interval = ca.Function("interval", [xi, Xc, xnext, ti, hi, p, u],
                           [ca.vertcat(*coll, xnext - ca.mtimes(Zi, ca.DM(D)))])
    W = ca.SX.sym("w", N * (d + 1) * n + K)  # SX throughout: sparse AD and no expansion step
    XN, P, U = ca.SX.sym("xN", n), ca.SX.sym("p", p.numel()), ca.SX.sym("u", u.numel())
    V = ca.reshape(W[: N * (d + 1) * n], n * (d + 1), N)
    tau = W[N * (d + 1) * n:]
    bounds = ca.vertcat(0, tau, multiple * fn.period(P))
    seg = np.repeat(np.arange(len(counts)), counts)
    local = np.concatenate([np.arange(k) for k in counts])
    H = (bounds[1:] - bounds[:-1]) / ca.DM(counts)
    h = ca.reshape(H[seg.tolist()], N, 1)
    t0 = ca.reshape(bounds[seg.tolist()], N, 1) + ca.DM(local) * h
    starts = V[:n, :]
    nexts = ca.horzcat(starts[:, 1:], XN)
    R = interval.map(N)(starts, ca.reshape(V[n:, :], n, d * N), nexts, t0.T, h.T, P, U)
    R = ca.reshape(R, -1, 1)
    first = np.cumsum((0,) + counts)[1:-1]  # the interval starting at each switching instant
    sw = [fn.switches(tau[k], starts[:, int(first[k])], P, U)[0][components[k]] for k in range(K)]
    R_open = ca.vertcat(R, *sw)
    # one sparse Jacobian of the open problem (x_N free) in every argument; the periodic problem's follows
    nw, npar = W.numel(), P.numel()
    J_all = ca.Function("open_jacobian", [W, XN, P, U], [R_open, ca.jacobian(R_open, ca.vertcat(W, XN, P, U))])
    Wm, Pm, Um = ca.MX.sym("w", nw), ca.MX.sym("p", npar), ca.MX.sym("u", U.numel())
    r, J = J_all(Wm, Wm[:n], Pm, Um)
    Jw, JxN, Jp, Ju = J[:, :nw], J[:, nw:nw + n], J[:, nw + n:nw + n + npar], J[:, nw + n + npar:]
    J_per = Jw + ca.horzcat(JxN, ca.MX(J.size1(), nw - n))  # x_N = x_0
    names = ["w", "p", "u"]
    res = ca.Function("residual", [W, P, U], [ca.substitute(R_open, XN, W[:n])], names, ["r"])
    jac_w = ca.Function("jacobian_w", [Wm, Pm, Um], [J_per], names, ["J"])
    jac = ca.Function("jacobian", [Wm, Pm, Um], [J_per, Jp, Ju], names, ["J", "Jp", "Ju"])
    # the Newton step and the sensitivities as single calls (sparse QR inside CasADi);
    # sensitivities: implicit-function theorem on the open problem, unknowns other than x_0
    step = ca.Function("newton_step", [Wm, Pm, Um], [r, -ca.solve(J_per, r, "qr")], names, ["r", "dw"])
    sol = -ca.solve(ca.horzcat(Jw[:, n:], JxN), ca.horzcat(Jw[:, :n], Jp, Ju), "qr")[-n:, :]
    sens = ca.Function("sensitivities", [Wm, Pm, Um], [sol[:, :n], sol[:, n:n + npar], sol[:, n + npar:]],
                       names, ["M", "dxT_dp", "dxT_du"])
    return res, jac_w, jac, step, sens


class CollocationProblem(Discretisation):
    r"""Collocation unknowns :math:`w = (x_0, X_{0,1..d}, x_1, \dots, X_{N-1,1..d}, \tau_1..\tau_K)`:
    the mesh states, the collocation states and the switching instants; :math:`x_N = x_0`.

    Equations per interval of length :math:`h_i` from :math:`t_i`, with the Lagrange basis
    :math:`L_r` on the nodes :math:`c_0 = 0, c_1..c_d`:
    :math:`\sum_r L_r'(c_j) z_r = h_i f(t_i + c_j h_i, z_j)` (:math:`j = 1..d`) and
    :math:`x_{i+1} = \sum_r L_r(1) z_r`; per switching :math:`g_{c_k}(\tau_k, x(\tau_k)) = 0`.
    The monodromy follows from the implicit-function theorem on the same equations
    with :math:`x_N` free: :math:`\partial x_N/\partial x_0 = -[A^{-1}B]_{x_N}`, which is the
    monodromy of the collocation scheme (Gauss--Legendre IRK on the variational equation).
    """

    def __init__(self, model, multiple, method, counts, components):
        self.model, self.multiple = model, multiple
        self.n, self.d, self.counts, self.components = len(model.states), method.degree, counts, components
        self.N, self.K = sum(counts), len(components)
        self.options = {"intervals": self.N, "degree": method.degree, "points": method.points,
                        "split_at_switches": method.split_at_switches, "switchings": self.K}
        self.c, _, _, self.B = collocation_coefficients(method.degree, method.points)
        self._local = np.concatenate([np.arange(k) for k in counts])
        self._res, self._jac_w, self._jac, self._step, self._sens = _collocation_functions(
            model, multiple, method.degree, method.points, counts, components)
        self._res, self._step, self._sens = buffered(self._res), buffered(self._step), buffered(self._sens)

    def bounds(self, w, p):
        return np.r_[0.0, np.asarray(w[len(w) - self.K:], float) if self.K else [], self.period(p)]

    def node_times(self, bounds):
        """Times of the nodes (intervals x (d + 1)) for segment boundaries ``bounds``."""
        h = np.repeat(np.diff(bounds) / self.counts, self.counts)
        start = np.repeat(bounds[:-1], self.counts) + self._local * h
        return start[:, None] + self.c[None, :] * h[:, None]

    def residual(self, w, p, u):
        return self._res(w, p, u)[0].ravel()

    def jacobian(self, w, p, u, wrt_params=True):
        if not wrt_params:
            return self._jac_w(w, p, u).sparse().tocsc(), None, None
        J, Jp, Ju = self._jac(w, p, u)
        return J.sparse().tocsc(), np.array(Jp), np.array(Ju)

    def _nodes(self, w):
        return np.asarray(w[: self.N * (self.d + 1) * self.n], float).reshape(self.N, self.d + 1, self.n)

    def orbit(self, w, p, u):
        t = self.node_times(self.bounds(w, p))
        X = self._nodes(w)
        return np.r_[t.ravel(), self.period(p)], np.hstack([X.reshape(-1, self.n).T, X[0, 0][:, None]])

    def newton_step(self, w, p, u):
        r, dw = self._step(w, p, u)
        return r.ravel(), dw.ravel()

    def sensitivities(self, w, p, u):
        return self._sens(w, p, u)

    def trace_integral(self, w, p, u):
        t = self.node_times(self.bounds(w, p))
        X = self._nodes(w)
        tr = _on(self.model, "trace", t.ravel(), X.reshape(-1, self.n).T, p, u)[0]
        h = (t[:, 1] - t[:, 0]) / self.c[1]
        return float(np.sum(h * (tr.reshape(self.N, self.d + 1) @ self.B)))

    def check(self, w, p, u):
        b = self.bounds(w, p)
        if np.any(np.diff(b) <= 0):
            return "a switching instant left its place in [0, nT]"
        f = self.model.functions.switches
        if f.size1_out(0) == 0 or not self.options["split_at_switches"]:
            return None
        t, X = self.orbit(w, p, u)
        g = _on(self.model, "switches", t, X, p, u)[0]
        seg = np.r_[np.repeat(np.arange(len(self.counts)), np.array(self.counts) * (self.d + 1)), len(self.counts) - 1]
        scale = 1e-9 * (1 + np.abs(g).max())
        for k in range(len(self.counts)):
            gk = g[:, seg == k]
            for row in gk:
                big = row[np.abs(row) > scale]
                if big.size and big.min() < 0 < big.max():
                    return f"the orbit crosses a switching surface inside mesh segment {k}"
        return None


# -- Newton and the entry function ------------------------------------------------------------------------
@dataclass(frozen=True)
class NewtonResult:
    w: np.ndarray
    residual: float
    iterations: int
    success: bool
    message: str


def newton(disc, w, p, u, tol=1e-12, max_iter=40):
    r"""Damped Newton on ``disc.residual(w) = 0`` with the exact sparse Jacobian.

    Stops when :math:`\|r\|_\infty \le` ``tol`` or a full step is below
    :math:`10^{-13}(1 + \|w\|_\infty)`; a step is halved (up to 1/64) until the
    residual's norm decreases. Each trial point is evaluated with
    ``disc.newton_step``, so an accepted point already carries its next correction.
    """
    def step(w):
        try:
            r, dw = disc.newton_step(w, p, u)
        except (RuntimeError, np.linalg.LinAlgError):
            r, dw = disc.residual(w, p, u), np.full_like(w, np.nan)
        return r, dw, np.abs(r).max()

    w = np.asarray(w, float)
    r, dw, norm = step(w)
    if not np.isfinite(norm):
        return NewtonResult(w, norm, 0, False, "the initial guess gives a non-finite residual")
    for it in range(1, max_iter + 1):
        if norm <= tol:
            return NewtonResult(w, norm, it - 1, True, "converged")
        if not np.all(np.isfinite(dw)):
            return NewtonResult(w, norm, it, False, "singular Jacobian (a multiplier at +1, or a grazing "
                                "contact); try another guess or parameter value")
        lam = 1.0
        while True:
            w_try = w + lam * dw
            r_try, dw_try, n_try = step(w_try)
            if np.isfinite(n_try) and (n_try < (1 - 1e-4 * lam) * norm or lam <= 1 / 64):
                break
            lam /= 2
        if not np.isfinite(n_try):
            return NewtonResult(w, norm, it, False, "Newton step gives a non-finite residual; try a better guess")
        small = lam == 1 and np.abs(dw).max() <= 1e-13 * (1 + np.abs(w).max())
        w, r, dw, norm = w_try, r_try, dw_try, n_try
        if small:
            return NewtonResult(w, norm, it, True, "converged (step below 1e-13)")
    ok = norm <= tol
    return NewtonResult(w, norm, max_iter, ok, "converged" if ok else
                        f"no convergence in {max_iter} Newton iterations (residual {norm:.2e}); try another guess")


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit with its monodromy and Floquet analysis (result of :func:`find_orbit`).

    Attributes
    ----------
    model : str
    params : dict
        The full parameter set.
    method : {"shooting", "collocation"}
    options : dict
        The method's settings (segments and steps, or intervals, degree, points, switchings).
    multiple : int
        :math:`n`: the orbit has period :math:`nT`.
    period : float
        :math:`nT`.
    state0 : ndarray
        :math:`x(0)` (= :math:`x(nT)`).
    t, x, y : ndarray
        The orbit on :math:`[0, nT]` (states x time) and its output (the DTE).
    x_range : tuple
        (min, max) of the DTE over those points.
    monodromy : ndarray (n, n)
        :math:`M = \\partial x(nT)/\\partial x(0)`.
    dxT_dp, dxT_du : ndarray
        Sensitivities of :math:`x(nT)` to the parameters (model order) and the inputs.
    floquet : Floquet
        Multipliers, exponents, stability, Liouville check.
    residual : float
        :math:`\\|r\\|_\\infty` of the discretised problem at the returned solution.
    iterations : int
        Newton iterations (summed over mesh rebuilds).
    switching_times : tuple
        The contact/separation instants the collocation mesh was split at.
    success, message : bool, str
    elapsed_s : float
    unknowns : ndarray
        The discretisation's unknowns ``w``; ``discretisation`` is the object that
        interprets them (the protocol of this module), for continuation.
    """

    model: str
    params: dict
    method: str
    options: dict
    multiple: int
    period: float
    state0: np.ndarray
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    x_range: tuple
    monodromy: np.ndarray
    dxT_dp: np.ndarray
    dxT_du: np.ndarray
    floquet: object
    residual: float
    iterations: int
    switching_times: tuple
    success: bool
    message: str
    elapsed_s: float
    states: tuple = ()
    unknowns: np.ndarray = field(default=None, repr=False)
    discretisation: object = field(default=None, repr=False, compare=False)

    @property
    def multipliers(self):
        return self.floquet.multipliers

    @property
    def stable(self):
        return self.floquet.stable

    @property
    def liouville_error(self):
        return self.floquet.liouville_error

    def trajectory(self):
        return Trajectory(self.t, self.x)

    def summary(self):
        """The CLI's JSON fields."""
        return {"period": self.period, "multiple": self.multiple, "method": self.method,
                "state0": self.state0.tolist(), "multipliers": [[m.real, m.imag] for m in self.multipliers],
                "stable": self.stable, "x_range": list(self.x_range), "residual": self.residual,
                "liouville_error": self.liouville_error}

    def to_dict(self):
        return {**self.summary(), "model": self.model, "params": self.params, "options": self.options,
                "states": list(self.states), "stability": self.floquet.stability, "floquet": self.floquet.to_dict(),
                "monodromy": self.monodromy.tolist(), "dxT_dp": self.dxT_dp.tolist(), "dxT_du": self.dxT_du.tolist(),
                "iterations": self.iterations, "switching_times": list(self.switching_times),
                "t": self.t.tolist(), "x": self.x.tolist(), "success": self.success, "message": self.message,
                "elapsed_s": self.elapsed_s}


def _guesses(model, overrides, p, u, multiple, guess, transient):
    """Candidate guess trajectories on [0, nT], best first."""
    Tn = multiple * model.excitation_period(p)
    if isinstance(guess, PeriodicOrbit):
        reps = multiple // guess.multiple if multiple % guess.multiple == 0 else 1
        t = guess.t * (Tn / reps / guess.period)
        tt = np.concatenate([t[:-1] + k * t[-1] for k in range(reps)] + [[reps * t[-1]]])
        xx = np.hstack([guess.x[:, :-1]] * reps + [guess.x[:, -1:]])
        return [Trajectory(tt, xx)]
    if isinstance(guess, Trajectory):
        return [guess]
    if guess is not None:
        x0 = model.state_vector(guess)
        sim = simulate(model, overrides, x0=x0, transient=0, periods=multiple, u=u)
        return [Trajectory(sim.t, sim.x)]
    sim = simulate(model, overrides, transient=transient, periods=max(40, 4 * multiple), u=u)
    S = np.hstack([sim.x[:, :1], sim.poincare])
    gaps = np.abs(S[:, multiple:] - S[:, :-multiple]).max(axis=0)
    k = int(np.argmin(gaps))
    spp = sim.options["samples_per_period"]
    out = [Trajectory(sim.t[: multiple * spp + 1] - sim.t[0], sim.x[:, k * spp: (k + multiple) * spp + 1])]
    if gaps[k] > 1e-6:  # not a stable orbit: also try from the mean of the attractor's samples
        mean = simulate(model, overrides, x0=S.mean(axis=1), transient=0, periods=multiple, u=u)
        out.append(Trajectory(mean.t, mean.x))
    return out


def find_orbit(model, overrides=None, *, method=None, multiple=1, guess=None, u=None, tol=1e-12,
               max_iter=40, transient=200, throw=True):
    r"""Find a periodic orbit of period ``multiple`` x T and its Floquet multipliers.

    Parameters
    ----------
    model : Model
    overrides : dict, optional
        Parameter values (checked).
    method : Shooting or Collocation, optional
        Default ``Shooting()``; ``"shooting"``/``"collocation"`` select the defaults.
    multiple : int
        :math:`n` in the period :math:`nT` (subharmonic orbits).
    guess : None, state sequence, PeriodicOrbit or Trajectory
        ``None``: simulate ``transient`` periods from the zero state, start from the
        closest :math:`n`-period return of the attractor and, if that fails, from the
        mean of its stroboscopic samples (the unstable period-1 orbit inside a
        period-2 attractor). A state: one :math:`nT` simulation from it. A previous
        orbit (other parameters, or a divisor of ``multiple``): its time-scaled,
        repeated path.
    u : sequence, optional
        Constant inputs (default zero).
    tol, max_iter : float, int
        Newton's residual tolerance and iteration limit.
    throw : bool
        Raise :class:`NumericalError` when Newton fails (default); otherwise return
        the last iterate with ``success=False``.

    Returns
    -------
    PeriodicOrbit
    """
    started = time.perf_counter()
    if method is None or method == "shooting":
        method = Shooting()
    elif method == "collocation":
        method = Collocation()
    elif not isinstance(method, (Shooting, Collocation)):
        raise InputError(f"method: expected 'shooting', 'collocation', Shooting(...) or Collocation(...), "
                         f"got {method!r}")
    multiple = _whole("multiple", multiple, 1)
    p = model.parameter_values(overrides)
    uv = np.zeros(len(model.inputs)) if u is None else np.asarray(u, float).ravel()
    if uv.size != len(model.inputs):
        raise InputError(f"u: expected {len(model.inputs)} input values")
    iterations, result, disc = 0, None, None
    for trajectory in _guesses(model, overrides, p, uv, multiple, guess, transient):
        for _ in range(4):  # rebuild the mesh while the orbit's switching structure changes
            disc, w0 = method.discretise(model, multiple, trajectory, p, uv)
            result = newton(disc, w0, p, uv, tol, max_iter)
            iterations += result.iterations
            problem = disc.check(result.w, p, uv) if result.success else None
            if problem is None:
                break
            trajectory = Trajectory(*disc.orbit(result.w, p, uv))
            result = NewtonResult(result.w, result.residual, result.iterations, False, problem)
        if result.success:
            break
    if not result.success and throw:
        raise NumericalError(f"no periodic orbit of period {multiple}T found for model {model.name} by "
                             f"{method.name}: {result.message}")
    w = result.w
    t, X = disc.orbit(w, p, uv)
    y = _on(model, "output", t, X, p)[0].ravel()
    M, Mp, Mu = disc.sensitivities(w, p, uv)
    Tn = disc.period(p)
    fl = floquet(M, Tn, disc.trace_integral(w, p, uv))
    K = getattr(disc, "K", 0)
    return PeriodicOrbit(
        model=model.name, params=model.parameter_dict(p), method=method.name, options=dict(disc.options),
        multiple=multiple, period=Tn, state0=disc.state0(w), t=t, x=X, y=y, x_range=(float(y.min()), float(y.max())),
        monodromy=M, dxT_dp=Mp, dxT_du=Mu, floquet=fl, residual=float(result.residual), iterations=iterations,
        switching_times=tuple(float(v) for v in (w[len(w) - K:] if K else [])), success=result.success,
        message=result.message, elapsed_s=time.perf_counter() - started, states=tuple(model.state_names),
        unknowns=w, discretisation=disc)
