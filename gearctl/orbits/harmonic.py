r"""Multi-harmonic balance with alternating frequency--time (AFT): :class:`HarmonicBalance`.

The periodic orbit of period :math:`nT` (:math:`n` the ``multiple``) is sought as the
truncated Fourier series

.. math:: x(t) = a_0 + \sum_{k=1}^{H} a_k\cos k\omega t + b_k\sin k\omega t,
          \qquad \omega = \frac{2\pi}{nT},

and the equation :math:`\dot x = f(t, x, p, u)` is projected onto the same :math:`2H + 1`
functions (Galerkin). With the coefficients :math:`C = (a_0, a_1, b_1, \dots, a_H, b_H)` of
every state, the residual is

.. math:: R(C) = \omega D C - \mathcal F\,\big[f(t_j, x(t_j), p, u)\big]_{j=0}^{N-1},
          \qquad x(t_j) = \mathcal F^{-1} C, \qquad t_j = j\,nT/N,

with :math:`D` the derivative of the series (:math:`\dot a_k = k\omega b_k`,
:math:`\dot b_k = -k\omega a_k`), :math:`\mathcal F^{-1}` the synthesis on the grid and
:math:`\mathcal F` the discrete Fourier projection (the trapezoidal rule of the Fourier
integrals). This is the AFT scheme of Cameron & Griffin (1989, *J. Appl. Mech.* 56) used for
gear backlash since Kahraman & Singh (1990, *J. Sound Vib.* 142) and Blankenship & Kahraman
(1995, *J. Sound Vib.* 185), and in Krack & Gross (2019, *Harmonic Balance for Nonlinear
Vibration Problems*, Springer, ch. 3 eqs. 3.17--3.20; their code NLvib). The field is the
model's own compiled right-hand side: the exact dead zone, the time-varying stiffness and the
forcing are evaluated on the grid, not approximated.

The Jacobians are exact, through the same matrices (no finite differences):

.. math:: \frac{\partial R}{\partial C} = \omega D - \mathcal F\,
          \operatorname{blockdiag}\big(\partial_x f(t_j)\big)\,\mathcal F^{-1},

.. math:: \frac{\partial R}{\partial p} = \frac{\partial\omega}{\partial p} D C -
          \mathcal F\Big[\partial_p f(t_j) + \partial_t f(t_j)\,\frac{t_j}{T}\frac{\partial T}{\partial p}\Big],
          \qquad \frac{\partial\omega}{\partial p} = -\frac{\omega}{T}\frac{\partial T}{\partial p},

(the grid times and :math:`\omega` move with the excitation period :math:`T(p)`, whose
gradient and :math:`\partial f/\partial t` come from CasADi), and
:math:`\partial R/\partial u = -\mathcal F[\partial_u f(t_j)]`.

**The grid.** :math:`N = \text{oversampling}\times(2H + 1)` points per excitation period
(:math:`n` times that over :math:`nT`). :math:`2H + 1` points
reproduce the :math:`H` harmonics of a linear field exactly, but the harmonics of the
nonlinear force beyond :math:`H` alias onto those kept: a polynomial of degree :math:`d` needs
:math:`N \ge (d + 1)H + 1` to avoid it altogether (Krack & Gross 2019, sec. 3.3). The dead
zone is not a polynomial: its kink makes the force's harmonics decay only like :math:`k^{-2}`,
so the trapezoidal Fourier projection of the sampled force carries an aliasing error of order
:math:`N^{-2}` at every harmonic, while the truncation error decays like :math:`H^{-2}` in
the velocity and :math:`H^{-3}` in the displacement (the orbit is :math:`C^2`, its third
derivative jumps at each contact, so the coefficients of :math:`x` decay like :math:`k^{-4}`,
those of :math:`\dot x` like :math:`k^{-3}`). An oversampling fixed in :math:`H` keeps the
aliasing, :math:`\sim(\text{oversampling}\cdot 2H)^{-2}`, below the larger (velocity)
truncation error at every :math:`H`; measured on ``wang2017`` against shooting, the default
8 leaves the velocity error on its :math:`H^{-2}` line and the displacement error on
:math:`H^{-3}` up to :math:`H \approx 20`, where its aliasing floor starts (16 keeps it to
:math:`H = 80`). The convergence test of ``tests/verification/test_harmonic.py``
measures the algebraic order against shooting on the exact dead zone.

**Unknowns.** ``w`` holds the coefficients harmonic by harmonic, each for every state,
:math:`w = (s_0 a_0, s_1 a_1, s_1 b_1, \dots, s_1 a_H, s_1 b_H)` (each entry an
:math:`n_x`-vector), scaled by :math:`s_0 = \sqrt{2H + 1}`, :math:`s_1 = \sqrt{(2H + 1)/2}`
so that by Parseval the mean square of ``w`` is the mean square of the orbit over time, as
for shooting and collocation: a continuation step means the same for every method. The
residual is scaled alike. :meth:`HarmonicBalanceProblem.coefficients` gives the plain
:math:`a_0, a_k, b_k`.

**Stability** by Hill's method (:mod:`gearctl.orbits.harmonic_hill`) and by the engine's
monodromy of the reconstructed orbit (:meth:`HarmonicBalanceProblem.monodromy_multipliers`),
with their disagreement (:meth:`HarmonicBalanceProblem.multiplier_disagreement`). The
monodromy ``sensitivities`` returns, on which continuation detects period doublings and
Neimark--Sacker points, is the engine's by default and Hill's with
``HarmonicBalance(monodromy="hill")`` (see there why; folds are detected on the tangent
either way).

**The kink on the grid.** The sampled dead zone makes the discrete residual only piecewise
smooth in ``w``: its Jacobian jumps whenever a grid point crosses a contact, so the discrete
branch has tiny corners (of relative size about :math:`1/N`). Continuation steps over them;
at coarse grids (``wang2017`` at H = 10) a corner near a fold can stop the step control, and
a larger H or oversampling resolves it.

**Adaptive** ``H`` (``adaptive=tol``): :meth:`HarmonicBalanceProblem.check` objects when the
time-domain residual :meth:`HarmonicBalanceProblem.time_residual` exceeds ``tol``, and
:meth:`HarmonicBalanceProblem.refit` raises :math:`H` by half (the coefficients padded with
zeros), so :func:`~gearctl.orbits.find_orbit` and the continuation's refit path raise
:math:`H` until the orbit is resolved (at most ``max_harmonics``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from gearctl._blas import single_threaded
from gearctl._validate import whole
from gearctl.engine.codegen import buffered, compiled
from gearctl.errors import InputError
from gearctl.orbits.protocol import Discretisation, Trajectory, along_times

GROWTH = 1.5
"""Factor by which an adaptive refit raises the number of harmonics."""

FINE = 8
"""The time residual is measured on a grid this many times finer than the AFT grid."""


@dataclass(frozen=True)
class HarmonicBalance:
    r"""Multi-harmonic balance with AFT, ``harmonics`` :math:`H` of :math:`\omega = 2\pi/(nT)`.

    Parameters
    ----------
    harmonics : int
        :math:`H`, the highest harmonic of the excitation frequency kept: a response of
        period :math:`nT` has :math:`nH` harmonics of :math:`\omega = 2\pi/(nT)`
        (:math:`2nH + 1` coefficients per state), so a period-doubled branch resolves the
        excitation's harmonics as its parent does.
    oversampling : int
        AFT grid points per coefficient: :math:`N = \text{oversampling}\,(2H + 1)` (see the
        module's note on aliasing; at least 2).
    adaptive : float, optional
        Raise :math:`H` (by :data:`GROWTH`) while the relative time-domain residual
        (:meth:`HarmonicBalanceProblem.time_residual`) exceeds this tolerance. On the dead
        zone that residual falls only like :math:`1/H`: 1e-2 takes ``wang2017``'s branch to
        H = 80, about 50 times the cost of the branch at a fixed H = 14 (measured before the
        grid maps were compiled: 95 s against 2 s for Omega 2.5 to 0.5).
    max_harmonics : int
        The largest :math:`H` (of the excitation frequency) the adaptive option may reach.
    hill : {"symmetry", "centre"}
        How the Floquet exponents are picked from Hill's eigenvalues
        (:func:`gearctl.orbits.harmonic_hill.select_exponents`): the eigenvector-symmetry
        criterion of Lazarus & Thomas (2010) or the smallest :math:`|\mathrm{Im}\,\lambda|`.
    steps_per_period : int
        RK4 steps per excitation period of the engine's monodromy of the reconstructed orbit
        (the cross-check, and the parameter sensitivities :math:`\partial x(nT)/\partial p`).
    monodromy : {"hill", "engine"}
        The monodromy ``sensitivities`` returns, so the multipliers of the orbit and of every
        branch point and the detection of PD/NS points: Hill's
        (:class:`~gearctl.orbits.harmonic_hill.HillResult`), or the engine's along the
        reconstructed orbit (:meth:`HarmonicBalanceProblem.engine_sensitivities`, the
        default). On the exact dead zone Hill's converge slowly, because the Jacobian jumps at
        the contacts and the grid places each jump only to within a grid step (about 1e-2 at
        H = 20, 1e-3 at H = 160 on ``wang2017``, against 2e-6 and 2e-8 for the engine's), and
        they jump wherever a grid point crosses a contact, which stalls the continuation's
        step control near folds (``wang2017``, H = 20); for smooth models both agree to
        round-off at moderate H. Both are always available
        (:meth:`HarmonicBalanceProblem.hill_multipliers`,
        :meth:`HarmonicBalanceProblem.monodromy_multipliers`).
    """

    harmonics: int = 20
    oversampling: int = 8
    adaptive: float | None = None
    max_harmonics: int = 400
    hill: str = "symmetry"
    steps_per_period: int = 256
    monodromy: str = "engine"
    name: ClassVar[str] = "harmonic"

    def __post_init__(self):
        whole("HarmonicBalance harmonics", self.harmonics, 1)
        whole("HarmonicBalance oversampling", self.oversampling, 2)
        whole("HarmonicBalance max_harmonics", self.max_harmonics, self.harmonics)
        whole("HarmonicBalance steps_per_period", self.steps_per_period, 2)
        if self.adaptive is not None and (
            isinstance(self.adaptive, bool)
            or not isinstance(self.adaptive, (int, float))
            or not 0 < self.adaptive < math.inf
        ):
            raise InputError(
                f"HarmonicBalance adaptive: expected a positive tolerance or None, got "
                f"{self.adaptive!r}"
            )
        if self.monodromy not in ("hill", "engine"):
            raise InputError(
                f"HarmonicBalance monodromy: expected 'hill' or 'engine', got {self.monodromy!r}"
            )
        if self.hill not in ("symmetry", "centre"):
            raise InputError(
                f"HarmonicBalance hill: expected 'symmetry' or 'centre', got {self.hill!r}"
            )

    def discretise(
        self, model: Any, multiple: int, guess: Trajectory, p: np.ndarray, u: np.ndarray
    ) -> tuple[HarmonicBalanceProblem, np.ndarray]:
        """The harmonic-balance problem for ``model``, its unknowns the guess's Fourier coefficients.

        Parameters
        ----------
        model : Model
            The model.
        multiple : int
            :math:`n` in the period :math:`nT`.
        guess : Trajectory
            The initial guess on :math:`[0, nT]`.
        p : ndarray
            The full parameter vector.
        u : ndarray
            The constant inputs.

        Returns
        -------
        disc : HarmonicBalanceProblem
            The discretisation.
        w0 : ndarray
            The guess's scaled Fourier coefficients (its samples on the AFT grid, projected).
        """
        disc = HarmonicBalanceProblem(model, multiple, self, self.harmonics * multiple)
        X = guess.at(disc.grid_times(p))
        return disc, disc.unknowns(disc.project(X.T))


@lru_cache(maxsize=32)
def _point_functions(model):
    """The model's field with its derivatives at one point (symbolic):
    ``hb_rhs -> f``, ``hb_rhs_jac -> (f, f_x)``, ``hb_all -> (f, f_x, f_p, f_u, f_t)``."""
    s = model.symbolic
    args, f = [s.t, s.state, s.param, s.input], s.rhs_expr
    fx = ca.densify(ca.jacobian(f, s.state))  # dense: the results need no scatter per call
    return (
        ca.Function("hb_rhs", args, [f]),
        ca.Function("hb_rhs_jac", args, [f, fx]),
        ca.Function(
            "hb_all",
            args,
            [f, fx] + [ca.densify(ca.jacobian(f, v)) for v in (s.param, s.input, s.t)],
        ),
    )


@lru_cache(maxsize=64)
def _grid_functions(model, N):
    """:func:`_point_functions` mapped over ``N`` grid columns, the maps compiled to C
    (:func:`gearctl.engine.codegen.compiled`, kept on disk; CasADi's virtual machine without a
    compiler). The loop over the grid is in the generated code: a map of a compiled
    single-point Function calls it through CasADi once per column, 6 times slower on
    ``wang2017``'s 264 points (74 against 11 us). The parameters and inputs are shared by all
    columns (not repeated: no copies per call)."""
    return compiled(
        *(
            F.map(N, [False, False, True, True], [False] * F.n_out())
            for F in _point_functions(model)
        )
    )


@lru_cache(maxsize=64)
def _period_gradient(model):
    s = model.symbolic
    return ca.Function("hb_dT", [s.param], [ca.densify(ca.jacobian(s.period_expr, s.param))])


def fourier_matrices(H: int, N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""The synthesis, projection and derivative matrices of the real Fourier basis.

    Basis order :math:`1, \cos\theta, \sin\theta, \dots, \cos H\theta, \sin H\theta` at
    :math:`\theta_j = 2\pi j/N`.

    Parameters
    ----------
    H : int
        The highest harmonic.
    N : int
        Grid points (:math:`N \ge 2H + 1`).

    Returns
    -------
    E : ndarray, shape (N, 2H + 1)
        Synthesis: the series' values at the grid points.
    P : ndarray, shape (2H + 1, N)
        Projection (trapezoidal Fourier integrals): :math:`a_0 = \frac1N\sum_j x_j`,
        :math:`a_k = \frac2N\sum_j x_j\cos k\theta_j`, :math:`b_k = \frac2N\sum_j x_j\sin k\theta_j`;
        :math:`PE = I`.
    D : ndarray, shape (2H + 1, 2H + 1)
        The derivative in :math:`\theta`: :math:`(a_k, b_k) \mapsto (k b_k, -k a_k)`.
    """
    theta = 2 * np.pi * np.arange(N) / N
    k = np.arange(1, H + 1)
    E = np.empty((N, 2 * H + 1))
    E[:, 0] = 1.0
    E[:, 1::2] = np.cos(np.outer(theta, k))
    E[:, 2::2] = np.sin(np.outer(theta, k))
    P = E.T * (2.0 / N)
    P[0] /= 2
    D = np.zeros((2 * H + 1, 2 * H + 1))
    D[1::2, 2::2] = np.diag(k)
    D[2::2, 1::2] = -np.diag(k)
    return E, P, D


def synthesis(H: int, theta: np.ndarray) -> np.ndarray:
    r"""The real Fourier basis at the phases ``theta`` (rows), order as :func:`fourier_matrices`.

    Parameters
    ----------
    H : int
        The highest harmonic.
    theta : ndarray
        Phases :math:`\omega t`.

    Returns
    -------
    ndarray, shape (len(theta), 2H + 1)
        The basis functions' values.
    """
    theta = np.asarray(theta, float).ravel()
    k = np.arange(1, H + 1)
    E = np.empty((theta.size, 2 * H + 1))
    E[:, 0] = 1.0
    E[:, 1::2] = np.cos(np.outer(theta, k))
    E[:, 2::2] = np.sin(np.outer(theta, k))
    return E


@lru_cache(maxsize=64)
def product_gather(H: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""Where the block :math:`P\,\mathrm{diag}(a)\,E` takes the Fourier coefficients of :math:`a`.

    With :math:`\alpha_q = \frac1N\sum_j a_j\cos q\theta_j`, :math:`\beta_q =
    \frac1N\sum_j a_j\sin q\theta_j` (:math:`q = 0..2H`) stacked as
    :math:`v = (\alpha_0..\alpha_{2H}, \beta_0..\beta_{2H})`, the block (order of
    :func:`fourier_matrices`) is ``S1 * v[I1] + S2 * v[I2]``, by the product formulas of
    cosines and sines (e.g. row :math:`\cos k`, column :math:`\sin l`:
    :math:`\beta_{l+k} + \beta_{l-k}`, with :math:`\beta_{-q} = -\beta_q`).

    Parameters
    ----------
    H : int
        The highest harmonic.

    Returns
    -------
    I1, S1, I2, S2 : ndarray, shape (2H + 1, 2H + 1)
        Indices into :math:`v` and signs of the two terms.
    """
    m = 2 * H + 1
    I1, I2 = np.zeros((m, m), int), np.zeros((m, m), int)
    S1, S2 = np.zeros((m, m)), np.zeros((m, m))

    def alpha(q):
        return abs(q), 1.0

    def beta(q):
        return m + abs(q), float(np.sign(q))

    def kind(r):  # 0 the mean, else (harmonic, is_sine)
        return (0, False) if r == 0 else ((r + 1) // 2, r % 2 == 0)

    for c in range(m):
        k, ks = kind(c)
        for d in range(m):
            l, ls = kind(d)
            if c == 0:
                terms = [(beta(l) if ls else alpha(l), 1.0)]
            elif d == 0:
                terms = [(beta(k) if ks else alpha(k), 1.0)] * 2
            elif not ks and not ls:
                terms = [(alpha(k - l), 1.0), (alpha(k + l), 1.0)]
            elif not ks and ls:
                terms = [(beta(l + k), 1.0), (beta(l - k), 1.0)]
            elif ks and not ls:
                terms = [(beta(k + l), 1.0), (beta(k - l), 1.0)]
            else:
                terms = [(alpha(k - l), 1.0), (alpha(k + l), -1.0)]
            (i1, s1), f1 = terms[0]
            I1[c, d], S1[c, d] = i1, s1 * f1
            if len(terms) > 1:
                (i2, s2), f2 = terms[1]
                I2[c, d], S2[c, d] = i2, s2 * f2
    return I1, S1, I2, S2


@lru_cache(maxsize=64)
def jacobian_gather(H: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r""":func:`product_gather` for ``n`` states, straight into the Jacobian's harmonic-major layout.

    Entry :math:`(c n + i, d n + m)` of :math:`(P\otimes I)\,\mathrm{blockdiag}(A_j)\,(E\otimes I)`
    is ``S1 * v[I1] + S2 * v[I2]`` with ``v`` the flattened :math:`(2(2H + 1), n^2)` Fourier
    coefficients of the entries :math:`A_{j,im}` (row :math:`q`, column :math:`in + m`).

    Parameters
    ----------
    H : int
        The highest harmonic.
    n : int
        The number of states.

    Returns
    -------
    I1, S1, I2, S2 : ndarray, shape (n (2H + 1), n (2H + 1))
        Flat indices into ``v`` and the signs of the two terms.
    """
    I1, S1, I2, S2 = product_gather(H)
    m = 2 * H + 1
    entry = (np.arange(n)[:, None] * n + np.arange(n)[None, :])[None, :, None, :]  # [., i, ., m]

    def spread(I, S):
        flat = I[:, None, :, None] * n * n + entry  # [c, i, d, m]
        sign = np.broadcast_to(S[:, None, :, None], flat.shape)
        return flat.reshape(m * n, m * n), np.ascontiguousarray(sign.reshape(m * n, m * n))

    return (*spread(I1, S1), *spread(I2, S2))


class HarmonicBalanceProblem(Discretisation):
    r"""Harmonic balance by AFT: unknowns the scaled Fourier coefficients, residual
    :math:`\omega D C - \mathcal F[f(t_j, \mathcal F^{-1}C)]` (see :mod:`gearctl.orbits.harmonic`).

    Parameters
    ----------
    model : Model
        The model.
    multiple : int
        :math:`n` in the period :math:`nT`.
    method : HarmonicBalance
        The settings.
    harmonics : int
        The harmonics of :math:`\omega = 2\pi/(nT)` in this discretisation's series,
        :math:`nH` for ``HarmonicBalance(harmonics=H)`` (the adaptive option raises it on
        refits, by multiples of :math:`n`).
    """

    def __init__(self, model: Any, multiple: int, method: HarmonicBalance, harmonics: int):
        self.model, self.multiple, self.method = model, int(multiple), method
        self.n, self.H = len(model.states), int(harmonics)
        self.n_c = 2 * self.H + 1
        # n x the grid of one excitation period (oversampling x (2H + 1) per period): a period-n
        # discretisation of an orbit of period T is then exactly the period-1 one, so a branch
        # switched at a PD point leaves where its parent's discretisation doubles
        self.N = method.oversampling * (2 * self.H + self.multiple)
        self.options = {
            "harmonics": self.H // self.multiple,
            "series_harmonics": self.H,
            "oversampling": method.oversampling,
            "grid_points": self.N,
            "adaptive": method.adaptive,
            "max_harmonics": method.max_harmonics,
            "hill": method.hill,
            "steps_per_period": method.steps_per_period,
            "monodromy": method.monodromy,
        }
        self.E, self.P, self.D = fourier_matrices(self.H, self.N)
        scale = np.full(self.n_c, math.sqrt(self.n_c / 2))
        scale[0] = math.sqrt(self.n_c)
        self.scale = np.repeat(scale, self.n)  # per unknown, harmonic-major
        self._f, self._fA, self._all = (buffered(F) for F in _grid_functions(model, self.N))
        self._dT = buffered(_period_gradient(model))
        self._last = {}
        # the orbit's fine grid in phase (fixed: t = theta / omega moves with T(p))
        self._DI = np.kron(self.D, np.eye(self.n))
        self._phase = np.arange(self.N) / self.N  # t_j / (nT)
        theta = 2 * np.pi * self._phase
        q = np.arange(2 * self.H + 1)
        self._Q = np.vstack([np.cos(np.outer(q, theta)), np.sin(np.outer(q, theta))]) / self.N
        self._gather = jacobian_gather(self.H, self.n)
        # the same in the scaled unknowns: J_scaled = s_r J_rc / s_c, folded into the signs
        ratio = self.scale[:, None] / self.scale[None, :]
        I1, S1, I2, S2 = self._gather
        self._gather_scaled = I1, S1 * ratio, I2, S2 * ratio
        self._DI_scaled = self._DI * ratio
        self._E_orbit = synthesis(self.H, 2 * np.pi * np.arange(4 * self.N + 1) / (4 * self.N))

    def period(self, p: np.ndarray) -> float:
        return self._remembered(
            "period", p, lambda: self.multiple * self.model.excitation_period(p)
        )

    def _remembered(self, name, p, compute):
        """``compute()``, remembered for the last ``p`` under ``name``."""
        key = np.asarray(p, float).tobytes()
        hit = self._last.get(name)
        if hit is None or hit[0] != key:
            hit = self._last[name] = key, compute()
        return hit[1]

    # -- coefficients ---------------------------------------------------------------
    def coefficients(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""The plain Fourier coefficients of the orbit ``w``.

        Parameters
        ----------
        w : ndarray
            The unknowns.

        Returns
        -------
        a0 : ndarray, shape (n_states,)
            The means.
        a : ndarray, shape (n_states, H)
            The cosine coefficients :math:`a_k`, :math:`k = 1..H`.
        b : ndarray, shape (n_states, H)
            The sine coefficients :math:`b_k`.
        """
        C = self._plain(w)
        return C[0].copy(), C[1::2].T.copy(), C[2::2].T.copy()

    def _plain(self, w):
        """(2H + 1, n) plain coefficients of ``w``."""
        return (np.asarray(w, float) / self.scale).reshape(self.n_c, self.n)

    def unknowns(self, C: np.ndarray) -> np.ndarray:
        """The unknowns ``w`` of plain coefficients ``C``.

        Parameters
        ----------
        C : ndarray, shape (2H + 1, n_states)
            Coefficients in the order :math:`a_0, a_1, b_1, \\dots, a_H, b_H`.

        Returns
        -------
        ndarray
            The scaled, flattened unknowns.
        """
        return np.asarray(C, float).ravel() * self.scale

    def project(self, X: np.ndarray) -> np.ndarray:
        """The Fourier coefficients of samples on the AFT grid.

        Parameters
        ----------
        X : ndarray, shape (N, n_states)
            Values at :meth:`grid_times`.

        Returns
        -------
        ndarray, shape (2H + 1, n_states)
            The plain coefficients.
        """
        return self.P @ np.asarray(X, float)

    def grid_times(self, p: np.ndarray) -> np.ndarray:
        """The AFT grid :math:`t_j = j\\,nT/N`, :math:`j = 0..N-1`.

        Parameters
        ----------
        p : ndarray
            The full parameter vector.

        Returns
        -------
        ndarray, shape (N,)
            The times.
        """
        return self.period(p) * self._phase

    def omega(self, p: np.ndarray) -> float:
        r"""The fundamental :math:`\omega = 2\pi/(nT)`.

        Parameters
        ----------
        p : ndarray
            The full parameter vector.

        Returns
        -------
        float
            :math:`\omega`.
        """
        return 2 * math.pi / self.period(p)

    # -- the grid evaluations -------------------------------------------------------
    def _grid(self, kind, w, p, u):
        """The field on the grid for ``(w, p, u)``: kind 0 ``f``; 1 ``(f, A)``; 2 everything.
        Remembered for the last point (continuation asks for the Jacobian and the
        sensitivities at one point)."""
        key = (
            kind,
            np.asarray(w, float).tobytes(),
            np.asarray(p, float).tobytes(),
            np.asarray(u, float).tobytes(),
        )
        for k in range(kind, 3):  # a fuller evaluation at the same point serves too
            hit = self._last.get(k)
            if hit is not None and hit[0][1:] == key[1:]:
                return hit[1][: kind + 1] if kind < 2 else hit[1]
        t = self.grid_times(p)
        X = self.E @ self._plain(w)  # N x n
        fn = (self._f, self._fA, self._all)[kind]
        out = fn(t, X.T, p, u)
        n, N = self.n, self.N
        F = out[0].T  # N x n
        res = [F]
        if kind >= 1:
            res.append(out[1].reshape(n, N, n).transpose(1, 0, 2))  # A[j] = df/dx at t_j
        if kind == 2:
            n_p, n_u = len(p), len(np.atleast_1d(u))
            res.append(out[2].reshape(n, N, n_p).transpose(1, 0, 2))
            res.append(out[3].reshape(n, N, n_u).transpose(1, 0, 2))
            res.append(out[4].reshape(n, N).T)
        self._last[kind] = key, res
        return res

    def _residual_plain(self, w, p, F):
        return self.omega(p) * (self.D @ self._plain(w)) - self.P @ F

    def _jacobian_plain(self, p, A):
        r""":math:`\omega D\otimes I - (P\otimes I)\,\mathrm{blockdiag}(A_j)\,(E\otimes I)`, harmonic-major.

        Each block :math:`P\,\mathrm{diag}(a)\,E` is the Toeplitz-plus-Hankel matrix of the
        discrete Fourier coefficients of :math:`a_j` at the frequencies :math:`0..2H`
        (:math:`\cos k\theta\cos l\theta = \frac12[\cos(k-l)\theta + \cos(k+l)\theta]`
        and alike, exact on the grid): one projection of all :math:`n^2` entries of the
        :math:`A_j`, then a gather (:func:`product_gather`), instead of a product with the
        :math:`N\times(2H+1)` synthesis per entry."""
        return self._gathered(p, A, self._gather, self._DI)

    def _gathered(self, p, A, gather, DI):
        v = (self._Q @ A.reshape(self.N, self.n * self.n)).ravel()  # alpha_q, beta_q per entry
        I1, S1, I2, S2 = gather  # (jacobian_gather: straight into the final layout)
        J = self.omega(p) * DI
        J -= S1 * v[I1]
        J -= S2 * v[I2]
        return J

    def residual(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> np.ndarray:
        (F,) = self._grid(0, w, p, u)
        return self._residual_plain(w, p, F).ravel() * self.scale

    def hill_matrix(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> np.ndarray:
        r"""The Jacobian :math:`\partial R/\partial C` in the plain coefficients (the Hill matrix
        up to sign: :math:`\partial R/\partial C\,Q = -\lambda Q` for a Floquet exponent :math:`\lambda`).

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        u : ndarray
            The constant inputs.

        Returns
        -------
        ndarray, shape (n (2H + 1), n (2H + 1))
            The matrix, harmonic-major.
        """
        _, A = self._grid(1, w, p, u)
        return self._jacobian_plain(p, A)

    @single_threaded
    def jacobian(
        self, w: np.ndarray, p: np.ndarray, u: np.ndarray, wrt_params: bool = True
    ) -> tuple[Any, Any, Any]:
        if not wrt_params:
            _, A = self._grid(1, w, p, u)
            return self._gathered(p, A, self._gather_scaled, self._DI_scaled), None, None
        F, A, Fp, Fu, Ft = self._grid(2, w, p, u)
        J = self._gathered(p, A, self._gather_scaled, self._DI_scaled)
        nT = self.period(p)
        dT = self._remembered("dT", p, lambda: self._dT(p)[0].ravel())  # of the excitation period
        # d/dp of omega D C - P f(t_j(p), x_j, p, u), with t_j = (j/N) n T(p): d t_j/dp = (j/N) n dT/dp
        dt = (self.multiple * self._phase)[:, None, None] * dT[None, None, :]
        Fp_total = (Fp + Ft[:, :, None] * dt).reshape(self.N, -1)
        Fp_total = np.concatenate((Fp_total, Fu.reshape(self.N, -1)), axis=1)
        PF = self.P @ Fp_total  # (n_c, n n_p + n n_u)
        rows, split = self.n_c * self.n, self.n * len(p)
        DC = (self.D @ self._plain(w)).reshape(-1, 1)  # (n_c n, 1)
        s = self.scale[:, None]
        Jp = -(self.omega(p) * self.multiple / nT) * DC * dT[None, :]
        Jp -= PF[:, :split].reshape(rows, -1)
        return J, s * Jp, -s * PF[:, split:].reshape(rows, -1)

    @single_threaded
    def newton_step(
        self, w: np.ndarray, p: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        F, A = self._grid(1, w, p, u)
        r = self._residual_plain(w, p, F).ravel()
        J = self._jacobian_plain(p, A)
        # plain coefficients inside: dC = -J^-1 R, then scaled
        dC = -np.linalg.solve(J, r)
        return r * self.scale, dC * self.scale

    # -- the orbit ------------------------------------------------------------------
    def state0(self, w: np.ndarray) -> np.ndarray:
        C = self._plain(w)
        return C[0] + C[1::2].sum(axis=0)

    def evaluate(self, w: np.ndarray, p: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The series at ``times``.

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        times : ndarray
            Times.

        Returns
        -------
        ndarray, shape (n_states, len(times))
            The states.
        """
        return (synthesis(self.H, self.omega(p) * np.asarray(times, float)) @ self._plain(w)).T

    def derivative(self, w: np.ndarray, p: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The series' time derivative at ``times``.

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        times : ndarray
            Times.

        Returns
        -------
        ndarray, shape (n_states, len(times))
            :math:`\\dot x_{HB}`.
        """
        E = synthesis(self.H, self.omega(p) * np.asarray(times, float))
        return self.omega(p) * (E @ (self.D @ self._plain(w))).T

    def orbit(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = self.period(p) * np.arange(4 * self.N + 1) / (4 * self.N)
        return t, (self._E_orbit @ self._plain(w)).T

    def trace_integral(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> float:
        # trapezoidal on the periodic AFT grid (the grid Hill's matrix is built on)
        _, A = self._grid(1, w, p, u)
        return float(np.trace(A, axis1=1, axis2=2).mean() * self.period(p))

    # -- accuracy -------------------------------------------------------------------
    def time_residual(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> float:
        r"""The relative time-domain residual :math:`\max_t|\dot x_{HB} - f(t, x_{HB})|/\max_t|\dot x_{HB}|`.

        Measured on a grid :data:`FINE` times finer than the AFT grid (maxima over all states),
        so it sees the error between the AFT points, the one the Galerkin projection leaves.
        On the dead zone it falls only like :math:`H^{-1}` (the truncated tail of the force's
        :math:`k^{-2}` harmonics; ``wang2017`` at Omega = 1.2: 1.8e-2 at H = 10, 9.4e-3 at 20,
        4.5e-3 at 40, 2.3e-3 at 80), much more slowly than the orbit's error.

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        u : ndarray
            The constant inputs.

        Returns
        -------
        float
            The residual.
        """
        t = self.period(p) * np.arange(FINE * self.N) / (FINE * self.N)
        X = self.evaluate(w, p, t)
        f = along_times(self.model, "rhs", t, X, p, u)[0]
        xdot = self.derivative(w, p, t)
        return float(np.abs(xdot - f).max() / max(np.abs(xdot).max(), 1e-300))

    def amplitudes(self, w: np.ndarray, p: np.ndarray | None = None) -> np.ndarray:
        r"""The harmonic amplitudes of the model's output, :math:`|y_0|` and
        :math:`\sqrt{a_k^2 + b_k^2}` for :math:`k = 1..H` (harmonics of :math:`\omega = 2\pi/(nT)`).

        The output (e.g. the DTE) is computed on the AFT grid from the reconstructed orbit and
        projected, so a nonlinear output is handled like the field.

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray, optional
            The full parameter vector (default the model's defaults).

        Returns
        -------
        ndarray, shape (H + 1,)
            The amplitudes, the mean first.
        """
        p = self.model.parameter_values(None) if p is None else np.asarray(p, float)
        t = self.grid_times(p)
        X = self.E @ self._plain(w)
        y = along_times(self.model, "output", t, X.T, p)[0].ravel()
        c = self.P @ y
        return np.r_[abs(c[0]), np.hypot(c[1::2], c[2::2])]

    # -- stability --------------------------------------------------------------------
    @single_threaded
    def hill(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> Any:
        """Hill's Floquet analysis of the orbit (:func:`gearctl.orbits.harmonic_hill.hill`).

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        u : ndarray
            The constant inputs.

        Returns
        -------
        HillResult
            The selected exponents, multipliers, modes at :math:`t = 0` and monodromy.
        """
        from gearctl.orbits.harmonic_hill import hill

        return hill(self, w, p, u)

    def hill_multipliers(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> np.ndarray:
        r"""Hill's Floquet multipliers :math:`\mu = e^{\lambda nT}`, in gearctl's order.

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        u : ndarray
            The constant inputs.

        Returns
        -------
        ndarray of complex, shape (n_states,)
            The multipliers.
        """
        from gearctl.orbits.floquet import sorted_multipliers

        return sorted_multipliers(self.hill(w, p, u).monodromy)

    def engine_sensitivities(
        self, w: np.ndarray, p: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r"""The engine's monodromy and sensitivities of the reconstructed orbit.

        The compiled RK4 (split at the contacts; ``steps_per_period`` per excitation period)
        linearised along the HB orbit: one segment per excitation period, each started from
        the series at :math:`jT`, the segment Jacobians chained as in shooting.

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        u : ndarray
            The constant inputs.

        Returns
        -------
        tuple of ndarray
            ``(M, dx(nT)/dp, dx(nT)/du)``.
        """
        from gearctl.engine import Segments

        key = (
            "engine",
            np.asarray(w, float).tobytes(),
            np.asarray(p, float).tobytes(),
            np.asarray(u, float).tobytes(),
        )
        hit = self._last.get("engine")
        if hit is not None and hit[0] == key:
            return hit[1]
        N = self.method.steps_per_period
        seg = self._segments = getattr(self, "_segments", None) or Segments(self.model, N, N)
        T = self.model.excitation_period(p)
        starts = self.evaluate(w, p, T * np.arange(self.multiple))
        _, G, Gp, Gu = (
            np.split(a, self.multiple, axis=1)
            for a in seg.sens(starts, np.zeros(self.multiple, int), p, u)
        )
        M, Mp, Mu = np.eye(self.n), np.zeros_like(Gp[0]), np.zeros_like(Gu[0])
        for Gj, Gpj, Guj in zip(G, Gp, Gu):
            M, Mp, Mu = Gj @ M, Gj @ Mp + Gpj, Gj @ Mu + Guj
        self._last["engine"] = key, (M, Mp, Mu)
        return M, Mp, Mu

    def monodromy_multipliers(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The multipliers of the engine's monodromy of the reconstructed orbit (the cross-check).

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        u : ndarray
            The constant inputs.

        Returns
        -------
        ndarray of complex, shape (n_states,)
            The multipliers, in gearctl's order.
        """
        from gearctl.orbits.floquet import sorted_multipliers

        return sorted_multipliers(self.engine_sensitivities(w, p, u)[0])

    def multiplier_disagreement(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> float:
        r"""The largest distance between Hill's multipliers and the engine's, best matched.

        Parameters
        ----------
        w : ndarray
            The unknowns.
        p : ndarray
            The full parameter vector.
        u : ndarray
            The constant inputs.

        Returns
        -------
        float
            :math:`\max_i|\mu^{Hill}_i - \mu^{engine}_{\pi(i)}|` for the assignment :math:`\pi`
            that minimises the sum of the distances.
        """
        from scipy.optimize import linear_sum_assignment

        a, b = self.hill_multipliers(w, p, u), self.monodromy_multipliers(w, p, u)
        cost = np.abs(a[:, None] - b[None, :])
        i, j = linear_sum_assignment(cost)
        return float(cost[i, j].max())

    def sensitivities(
        self, w: np.ndarray, p: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # M: the engine's along the reconstructed orbit (default), or with monodromy="hill"
        # Hill's V diag(mu) V^-1 from the selected modes at t = 0;
        # dx(nT)/dp and dx(nT)/du: the engine's along the reconstructed orbit (Hill gives no
        # parameter sensitivities of the map).
        M, Mp, Mu = self.engine_sensitivities(w, p, u)
        if self.method.monodromy == "hill":
            M = self.hill(w, p, u).monodromy
        return M, Mp, Mu

    # -- adaptivity -------------------------------------------------------------------
    def check(self, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> str | None:
        tol = self.method.adaptive
        if tol is None or self.H >= self.method.max_harmonics * self.multiple:
            return None
        e = self.time_residual(w, p, u)
        if e > tol:
            return f"the time-domain residual {e:.2e} exceeds {tol:g} at H = {self.H}"
        return None

    def refit(
        self, w: np.ndarray, p: np.ndarray, u: np.ndarray
    ) -> tuple[HarmonicBalanceProblem, np.ndarray]:
        # H raised by GROWTH (at most max_harmonics), the coefficients padded with zeros
        n = self.multiple
        H = n * min(self.method.max_harmonics, max(self.H // n + 1, math.ceil(GROWTH * self.H / n)))
        disc = HarmonicBalanceProblem(self.model, self.multiple, self.method, H)
        C = np.zeros((disc.n_c, self.n))
        C[: self.n_c] = self._plain(w)
        return disc, disc.unknowns(C)
