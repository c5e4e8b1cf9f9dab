r"""The Fourier form of a linear periodic model: linearity, :math:`\hat A_m`, :math:`\hat f_m`, the Hill matrix.

A model is *linear* at a parameter point when its field is affine in the state,
:math:`\dot x = A(t)\,x + f(t)` with :math:`T`-periodic :math:`A` and :math:`f`
(Zajíček & Dupal 2017; ``wang2017`` with ``b = 0``). Linearity is detected on the
symbolic model after the parameter values are substituted (:func:`linear_state`).
:math:`A(t)` and :math:`f(t)` are read from the compiled model Functions (``jac_x``, ``rhs``)
and turned into Fourier coefficients (:func:`fourier_form`),
:math:`A(t) = \sum_m \hat A_m e^{im\Omega t}`, :math:`\Omega = 2\pi/T`.

With the harmonics :math:`w_j = j + \nu` (:math:`j = -N..N` for :math:`\nu = 0`;
:math:`j = -N-1..N` for :math:`\nu = 1/2`), a solution :math:`x = \sum_j X_j e^{i w_j\Omega t}`
of :math:`\dot x = A x + f` satisfies

.. math:: i w_j\Omega X_j - \sum_m \hat A_{j-m} X_m = \hat f_j ,\qquad
          H_\nu X = \hat f, \quad H_\nu = D_\nu - \mathcal T(\hat A),

:math:`D_\nu = \mathrm{diag}(i w_j\Omega)\otimes I_n` and :math:`\mathcal T` the block-Toeplitz
(convolution) matrix (:func:`system_matrix`): the harmonic-balance or Hill matrix
(Zajíček & Dupal 2017; Hill's method, Lazarus & Thomas 2010).
"""

from functools import lru_cache
from typing import Any

import casadi as ca
import numpy as np

from gearctl.errors import InputError

HARMONICS = 20
"""Default number N of harmonics of the stability charts."""
SAMPLES = 256
"""Default time samples per period of the Fourier transform of :math:`A(t)`."""


def check_harmonics(N: Any) -> int:
    """Validate a number of harmonics.

    Parameters
    ----------
    N : int
        Harmonics :math:`-N..N`; a whole number >= 1.

    Returns
    -------
    int
        ``N``.

    Raises
    ------
    InputError
        When ``N`` is not a whole number >= 1.
    """
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
        raise InputError(f"harmonics: expected a whole number >= 1, got {N!r}")
    return int(N)


def linear_state(model: Any, p: np.ndarray) -> np.ndarray:
    r"""Check symbolically that ``model`` is linear in its state at parameters ``p``.

    The Jacobian :math:`\partial f/\partial x` with the values ``p`` substituted must not
    depend on the state after common-subexpression elimination. An exact dead zone
    ``backlash(d, b)`` (switching functions :math:`d \mp b`) is the identity when its two
    switching functions coincide at ``p`` (:math:`b = 0`); its Jacobian then still contains
    the comparisons, so it is evaluated away from the switching surfaces.

    Parameters
    ----------
    model : Model
        The model.
    p : ndarray, shape (n_params,)
        The full parameter vector.

    Returns
    -------
    ndarray
        A state at which ``jac_x`` gives :math:`A(t)` (zero unless dead zones need another).

    Raises
    ------
    InputError
        The model is not linear in its state at ``p``.
    """
    s = model.symbolic
    pv = ca.DM(np.asarray(p, float))
    J = ca.cse(ca.substitute(ca.jacobian(s.rhs_expr, s.state), s.param, pv))
    if not ca.depends_on(J, s.state):
        return np.zeros(len(model.states))
    g = ca.substitute(s.switch_expr, s.param, pv)
    pairs = [(g[i], g[i + 1]) for i in range(0, g.numel() - 1, 2)]
    degenerate = bool(pairs) and all(
        not ca.depends_on(a - b, ca.vertcat(s.t, s.state)) and float(ca.evalf(a - b)) == 0
        for a, b in pairs
    )
    if degenerate:
        x_ref = np.full(len(model.states), 0.5)
        Jf = ca.Function("J", [s.t, s.state], [J])
        rng = np.random.default_rng(0)
        for _ in range(3):  # confirm: the same Jacobian on both sides of the (coincident) surfaces
            t, x = rng.uniform(0, 10), rng.normal(size=len(model.states))
            if not np.allclose(
                np.array(Jf(t, x)), np.array(Jf(t, x_ref)), rtol=1e-12, atol=1e-12
            ) or not np.allclose(
                np.array(Jf(t, -x)), np.array(Jf(t, x_ref)), rtol=1e-12, atol=1e-12
            ):
                break
        else:
            return x_ref
    where = ", ".join(f"{k}={v:g}" for k, v in model.parameter_dict(p).items())
    hint = " (set the backlash b = 0 for the linear model)" if pairs else ""
    raise InputError(
        f"model {model.name} is not linear in its state at {where}: the linear periodic analysis "
        f"needs x' = A(t) x + f(t){hint}"
    )


@lru_cache(maxsize=8)
def _compiled_fields(model):
    from gearctl.engine.codegen import compiled

    return compiled(model.functions.jac_x, model.functions.rhs)


@lru_cache(maxsize=16)
def _sampler(model, count):
    jac, rhs = _compiled_fields(model)
    return jac.map(count), rhs.map(count)


def fourier_form(
    model: Any, P: np.ndarray, x_ref: np.ndarray, samples: int = SAMPLES, forcing: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    r"""Fourier coefficients of :math:`A(t)` and :math:`f(t)` for each parameter vector (rows of ``P``).

    :math:`\hat A_m = \frac1T\int_0^T A(t)e^{-im\Omega t}dt` (and :math:`\hat f_m` of
    :math:`f = ` ``rhs`` :math:`- A x_{ref}`) for :math:`|m| < K/2`, :math:`K` = ``samples``. A smooth
    :math:`A` is sampled at :math:`t_k = kT/K` and transformed by FFT (exact for harmonics below
    :math:`K/2`). A stiffness that jumps in time (:meth:`gearctl.model.core.Model.jump_times`) is integrated
    piece by piece between its jumps by Gauss--Legendre quadrature instead, so the coefficients carry
    no sampling error: an FFT of samples moves a jump between samples to the next sample.

    Parameters
    ----------
    model : Model
        A model linear in its state (:func:`linear_state`).
    P : ndarray, shape (count, n_params)
        Parameter vectors (one row per point).
    x_ref : ndarray, shape (n_states,)
        The state at which ``jac_x`` is evaluated (from :func:`linear_state`).
    samples : int
        :math:`K`, time samples (or harmonics modulo :math:`K`) per period.
    forcing : bool
        Whether to compute :math:`\hat f` too (stability needs :math:`\hat A` only).

    Returns
    -------
    T : ndarray, shape (count,)
        The periods.
    A_hat : ndarray, shape (count, K, n, n), complex
        :math:`\hat A_m`, index m modulo K.
    f_hat : ndarray, shape (count, K, n), complex, or None
        :math:`\hat f_m`; ``None`` without ``forcing``.
    """
    P = np.atleast_2d(np.asarray(P, float))
    K = int(samples)
    T = np.array([model.excitation_period(p) for p in P])
    if model.symbolic.jump_expr.size2():
        return _piecewise_fourier(model, P, x_ref, K, T, forcing)
    t = (T[:, None] * np.arange(K)[None, :] / K).ravel()
    A, f = _fields(model, P, x_ref, t, K, forcing)
    A_hat = np.fft.fft(A, axis=1) / K
    return T, A_hat, (np.fft.fft(f, axis=1) / K if forcing else None)


def _fields(model, P, x_ref, t, per_row, forcing):
    """A(t) (count, per_row, n, n) and f(t) = rhs - A x_ref (count, per_row, n) at the times ``t`` (row-major)."""
    count, n = P.shape[0], len(model.states)
    Pm = np.repeat(P, per_row, axis=0).T
    X = np.repeat(np.asarray(x_ref, float)[:, None], t.size, axis=1)
    U = np.zeros((len(model.inputs), t.size))
    jac, rhs = _sampler(model, t.size)
    A = (
        np.array(jac(t[None, :], X, Pm, U))
        .reshape(n, t.size, n)
        .transpose(1, 0, 2)
        .reshape(count, per_row, n, n)
    )
    if not forcing:
        return A, None
    f = np.array(rhs(t[None, :], X, Pm, U)).T.reshape(count, per_row, n) - np.einsum(
        "ckij,j->cki", A, x_ref
    )
    return A, f


def _piecewise_fourier(model, P, x_ref, K, T, forcing):
    r"""``fourier_form`` of a field that jumps in time: per smooth piece :math:`[a, b]` between the jumps,
    :math:`G` = ``K + 16`` Gauss--Legendre nodes (exact for the oscillating kernel of every kept harmonic),
    :math:`\hat A_m = \frac1T\sum_{pieces}\sum_j w_j A(t_j)e^{-im\Omega t_j}`. Each node lies inside its
    piece, so the waveform is evaluated on the right side of every jump."""
    z, w = np.polynomial.legendre.leggauss(K + 16)
    nodes, weights = [], []
    for p, Tp in zip(P, T):
        edges = np.r_[0.0, model.jump_times(p), Tp]
        half = np.diff(edges)[:, None] / 2
        nodes.append(((edges[:-1, None] + edges[1:, None]) / 2 + half * z[None, :]).ravel())
        weights.append((half * w[None, :]).ravel())
    per_row = max(v.size for v in nodes)
    pad = [
        (np.r_[v, np.full(per_row - v.size, v[-1])], np.r_[q, np.zeros(per_row - q.size)])
        for v, q in zip(nodes, weights)
    ]
    t = np.array([v for v, _ in pad])
    W = np.array([q for _, q in pad]) / T[:, None]
    A, f = _fields(model, P, x_ref, t.ravel(), per_row, forcing)
    m = np.fft.fftfreq(
        K, 1.0 / K
    )  # harmonic of each index modulo K: 0, 1, .., K/2 - 1, -K/2, .., -1
    E = W[:, None, :] * np.exp(-2j * np.pi * m[None, :, None] * t[:, None, :] / T[:, None, None])
    A_hat = np.einsum("cmk,ckij->cmij", E, A)
    return T, A_hat, (np.einsum("cmk,cki->cmi", E, f) if forcing else None)


def _harmonics(N, nu):
    return np.arange(-N - 1, N + 1) + 0.5 if nu else np.arange(-N, N + 1).astype(float)


def system_matrix(A_hat: np.ndarray, T: Any, N: int, nu: float = 0.0) -> np.ndarray:
    r"""The system (Hill) matrix :math:`H_\nu = D_\nu - \mathcal T(\hat A)`, batched over leading axes.

    Parameters
    ----------
    A_hat : ndarray, shape (..., K, n, n)
        Fourier coefficients, index m modulo K (K > 4N + 2).
    T : float or ndarray
        Period(s), broadcast to the batch.
    N : int
        Harmonics kept (:math:`j = -N..N`, or :math:`-N-1..N` for :math:`\nu = 1/2`).
    nu : float
        0 (period-T solutions) or 1/2 (anti-periodic, period 2T).

    Returns
    -------
    ndarray, shape (..., J n, J n), complex
        :math:`H_\nu`, :math:`J` the number of harmonics.
    """
    w = _harmonics(N, nu)
    J = w.size
    K, n = A_hat.shape[-3], A_hat.shape[-1]
    if K < 2 * J:
        raise InputError(f"samples ({K}) must exceed twice the number of harmonics ({J})")
    idx = (np.rint(w[:, None] - w[None, :]).astype(int)) % K
    Tm = A_hat[..., idx, :, :]  # (..., J, J, n, n)
    Tm = np.swapaxes(Tm, -3, -2).reshape(A_hat.shape[:-3] + (J * n, J * n))
    Om = np.broadcast_to(2 * np.pi / np.asarray(T, float), A_hat.shape[:-3])
    D = np.zeros_like(Tm)
    ii = np.arange(J * n)
    D[..., ii, ii] = 1j * Om[..., None] * np.repeat(w, n)
    return D - Tm


def det_sign_scaled(H: np.ndarray) -> np.ndarray:
    r"""The sign-carrying scaled determinant :math:`\operatorname{sign}(\det H)\,|\det H|^{1/\dim H}`.

    Parameters
    ----------
    H : ndarray, shape (..., d, d)
        Matrices whose determinant is real up to rounding (the Hill matrices).

    Returns
    -------
    ndarray, shape (...)
        Real values with the sign of :math:`\det H`.
    """
    sign, logabs = np.linalg.slogdet(H)
    return np.sign(sign.real) * np.exp(logabs / H.shape[-1])


def bandwidth(A_hat: np.ndarray, f_hat: np.ndarray | None = None, rtol: float = 1e-10) -> int:
    """Highest harmonic m (below K/2) with a Fourier coefficient of A (or f) above ``rtol`` of the largest.

    Parameters
    ----------
    A_hat : ndarray, shape (..., K, n, n)
        Fourier coefficients of :math:`A`, index m modulo K.
    f_hat : ndarray, shape (..., K, n), optional
        Fourier coefficients of :math:`f`.
    rtol : float
        Threshold relative to the largest coefficient.

    Returns
    -------
    int
        The bandwidth m.
    """
    K = A_hat.shape[-3]
    size = np.abs(A_hat).reshape(A_hat.shape[:-3] + (K, -1)).max(axis=-1)
    if f_hat is not None:
        size = np.maximum(size, np.abs(f_hat).max(axis=-1))
    size = size.reshape(-1, K).max(axis=0)
    m = np.minimum(np.arange(K), K - np.arange(K))
    big = size > rtol * size.max()
    return int(m[big & (m < K // 2)].max(initial=0))


def is_affine(model: Any, name: str) -> bool:
    r"""Whether :math:`A(t)` is affine in parameter ``name`` and the period does not depend on it (symbolic).

    Parameters
    ----------
    model : Model
        The model.
    name : str
        A parameter name.

    Returns
    -------
    bool
        True when :math:`\partial A/\partial q` does not depend on :math:`q` nor :math:`T` on :math:`q`.
    """
    s = model.symbolic
    q = s.param[model.parameter_names.index(name)]
    J = ca.jacobian(s.rhs_expr, s.state)
    dJ = ca.cse(ca.jacobian(ca.vec(J), q))
    return not ca.depends_on(dJ, q) and not ca.depends_on(s.period_expr, q)


def positive_stiffness_range(
    model: Any, p: np.ndarray, x_ref: np.ndarray, index: int, samples: int = SAMPLES
) -> tuple[float, float]:
    r"""The interval of parameter ``index`` in which the stiffness stays positive over the period.

    For a model in the mechanical first-order form :math:`x = (q, \dot q)`,
    :math:`A(t) = \begin{pmatrix} 0 & I \\ -K(t) & -C(t) \end{pmatrix}`, with :math:`A` affine in
    the parameter :math:`\sigma`, :math:`K(t;\sigma) = K_0(t) + (\sigma - \sigma_a) K_1(t)`
    (:math:`\sigma_a` the value in ``p``). The stiffness is positive (definite, symmetric part)
    at :math:`t` for :math:`1 + (\sigma - \sigma_a)\lambda > 0` for every generalised eigenvalue
    :math:`K_1 v = \lambda K_0 v`; the interval is the intersection over ``samples`` instants
    (and both sides of every jump of the stiffness). A 1-DOF gear,
    :math:`k(t) = 1 + \kappa(k_p(t) - 1) > 0`.

    Parameters
    ----------
    model : Model
        A model linear in its state.
    p : ndarray
        The parameter point (model order); ``p[index]`` is :math:`\sigma_a`.
    x_ref : ndarray
        The state of :func:`linear_state`.
    index : int
        The parameter :math:`\sigma` (index into ``p``).
    samples : int
        Instants per period.

    Returns
    -------
    tuple of float
        ``(lo, hi)``, open; ``(-inf, inf)`` when the model is not in that form or
        :math:`K_0` is not positive definite at every instant (no test is possible).
    """
    n = len(model.states)
    m = n // 2
    P = np.repeat(np.asarray(p, float)[None, :], 2, axis=0)
    P[1, index] += 1.0
    T = model.excitation_period(P[0])
    t = T * np.arange(samples) / samples
    jumps = np.asarray(model.jump_times(P[0]), float) if model.symbolic.jump_expr.size2() else []
    t = np.sort(np.r_[t, [j + d for j in jumps for d in (-1e-9 * T, 1e-9 * T)]]) % T
    A = _fields(model, P, x_ref, np.r_[t, t], t.size, False)[0]
    unbounded = (-np.inf, np.inf)
    if n % 2 or not (
        np.allclose(A[:, :, :m, :m], 0) and np.allclose(A[:, :, :m, m:], np.eye(m)[None, None])
    ):
        return unbounded
    K0 = -A[0, :, m:, :m]
    K1 = -A[1, :, m:, :m] - K0
    K0 = 0.5 * (K0 + K0.transpose(0, 2, 1))
    K1 = 0.5 * (K1 + K1.transpose(0, 2, 1))
    lo, hi = -np.inf, np.inf
    for k0, k1 in zip(K0, K1):
        try:
            L = np.linalg.cholesky(k0)
        except np.linalg.LinAlgError:
            return unbounded
        Li = np.linalg.inv(L)
        lam = np.linalg.eigvalsh(Li @ k1 @ Li.T)
        pos, neg = lam[lam > 0], lam[lam < 0]
        if pos.size:
            lo = max(lo, -1.0 / pos.max())
        if neg.size:
            hi = min(hi, -1.0 / neg.min())
    s_a = float(p[index])
    return s_a + lo, s_a + hi
