r"""Stability charts of linear periodic models: borders of period T and 2T over a parameter grid.

:math:`H_0` (:func:`gearctl.linear.fourier.system_matrix`) is singular iff the homogeneous
system has a :math:`T`-periodic solution, i.e. a Floquet multiplier :math:`+1`; :math:`H_{1/2}`
iff it has an anti-periodic one, multiplier :math:`-1` (a period-:math:`2T` solution)
(Zajíček & Dupal 2017). By Hill's formula
:math:`\det H_0 / \det \bar H_0 \to \det(I - M)/\det(I - e^{\bar A T})` and
:math:`\det H_{1/2} / \det \bar H_{1/2} \to \det(I + M)/\det(I + e^{\bar A T})`
(:math:`M` the monodromy, bars the constant part :math:`\hat A_0`); the harmonics come in
pairs :math:`\pm w_j`, so every truncated determinant is real and the reference
determinants have the sign of their limits, hence
:math:`\operatorname{sign}\det H_0 = \operatorname{sign}\det(I - M)` and
:math:`\operatorname{sign}\det H_{1/2} = \operatorname{sign}\det(I + M)`.
For a 2-state model with :math:`\det M = e^{\oint \mathrm{tr} A} \le 1` (non-negative
damping) the Jury conditions make these two signs the whole answer: the periodic solution
is stable iff :math:`\det(I - M) > 0` and :math:`\det(I + M) > 0`, and the borders are the
parameter values where one of them vanishes (:math:`T` and :math:`2T` borders).

When the system matrix is affine in a *fluctuation parameter* :math:`\kappa` (detected
symbolically; e.g. :math:`k = 1 + \kappa(k_{par} - 1)`), :math:`A = A_a + (\kappa - \kappa_a)B`
and every border at a given frequency is a real eigenvalue :math:`\sigma = \kappa - \kappa_a`
of ONE generalised eigenvalue problem per kind (:func:`fluctuation_borders`),

.. math:: (D_\nu - \mathcal T(\hat A_a))\,c = \sigma\,\mathcal T(\hat B)\,c ,

solved as :math:`\mu = 1/\sigma` of the standard problem
:math:`(D_\nu - \mathcal T(\hat A_a))^{-1}\mathcal T(\hat B)` (batched over frequencies).
Between borders the stability is constant; the signs at :math:`\kappa_a` (one determinant)
and the parity of the borders crossed classify every point of a chart column.
When the stiffness depends implicitly on the parameter (the contact ratio, or the shape
:math:`a` of the parabolic stiffness), the borders are the roots of the real functions
:math:`\operatorname{sign}(\det H_\nu)\,|\det H_\nu|^{1/\dim H}` along the parameter,
bracketed on the chart grid and located by Brent's method.

Methods of :func:`stability_chart`:

``"pgf"`` (default)
    The signs and borders above.
``"floquet"``
    Multipliers of the monodromy (:func:`gearctl.linear.multipliers.monodromy`); unstable
    when :math:`\max|\rho| > 1 + 10^{-6}`; borders located by Brent's method on
    :math:`\det(I \mp M)` inside each bracket.
``"hill"``
    Hill's method (:func:`gearctl.linear.multipliers.floquet_exponents`), unstable when
    :math:`\max \mathrm{Re}\,\lambda > 10^{-9}`; borders at the midpoints between grid
    cells of different stability.

Limits: the ``pgf`` classification covers 2-state (one-DOF) models; a Neimark--Sacker
crossing (complex multipliers), possible only in larger systems, is not a real-eigenvalue
border. Use ``hill`` or ``floquet`` there.
"""

import math
import time
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from gearctl import limits
from gearctl._blas import single_threaded
from gearctl.errors import InputError
from gearctl.linear.fourier import (
    HARMONICS,
    SAMPLES,
    check_harmonics,
    det_sign_scaled,
    fourier_form,
    is_affine,
    linear_state,
    positive_stiffness_range,
    system_matrix,
)
from gearctl.linear.multipliers import floquet_exponents, monodromy
from gearctl.orbits.floquet import sorted_multipliers
from gearctl.results import Result

METHODS = ("pgf", "floquet", "hill")
"""The methods of :func:`stability_chart`."""
KINDS = ("T", "2T")
"""The kinds of border: multiplier +1 (period T) and -1 (period 2T)."""
_REAL = 1e-7  # |Im sigma| <= _REAL (1 + |sigma|): a real border eigenvalue
_FLOQUET_TOL = 1e-6  # max |rho| > 1 + tol: unstable (the RK4 map's multiplier error is far smaller)
_HILL_TOL = 1e-9


@dataclass(frozen=True)
class Border(Result):
    """A stability border of a chart.

    Attributes
    ----------
    value : float
        The value of the first parameter (``param``).
    value2 : float
        The border value of the second parameter (``param2``).
    kind : {"T", "2T"}
        A Floquet multiplier +1 (period-T solution) or -1 (period 2T) crosses here.
    """

    value: float
    value2: float
    kind: str  # a field: Border is nested in a file, never one of its own


@dataclass(frozen=True)
class StabilityChart(Result):
    """A stability chart over (``param`` = values) x (``param2`` = values2) (:func:`stability_chart`).

    :func:`stability_chart` raises on bad input, so every chart is a computed one.

    Attributes
    ----------
    model : str
        Name of the model.
    params : dict
        The full parameter set at the base point (the axes' own values vary).
    param, param2 : str
        The names of the first and second axis.
    values, values2 : ndarray
        The grid values of ``param`` and (sorted) of ``param2``.
    unstable : ndarray of bool, shape (len(values2), len(values))
        Rows over ``values2``, columns over ``values``.
    borders : tuple of Border
        ``pgf``: exact border values of ``param2`` in its range at every ``value``;
        ``floquet``: located by Brent's method on det(I -+ M) in each grid bracket;
        ``hill``: midpoints of the grid brackets.
    method : {"pgf", "floquet", "hill"}
        The method used.
    affine : bool
        Whether the system matrix is affine in ``param2`` (one eigenvalue problem per kind)
        or borders came by root finding.
    options : dict
        ``harmonics`` and ``samples`` (``pgf``, ``hill``) or ``steps_per_period`` (``floquet``).
    elapsed_s : float
        Wall time of the computation.
    """

    kind: ClassVar[str] = "stability"

    model: str
    params: dict
    param: str
    param2: str
    values: np.ndarray
    values2: np.ndarray
    unstable: np.ndarray
    borders: tuple[Border, ...]
    method: str
    affine: bool
    options: dict
    elapsed_s: float

    def borders_at(self, value: float, kind: str | None = None) -> list[float]:
        """Sorted border values of ``param2`` at ``value`` (optionally of one kind).

        Parameters
        ----------
        value : float
            A value of ``param`` (one of ``values``).
        kind : {"T", "2T"}, optional
            Only borders of this kind.

        Returns
        -------
        list of float
            The border values of ``param2``.
        """
        return sorted(
            b.value2 for b in self.borders if b.value == value and (kind is None or b.kind == kind)
        )

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "StabilityChart":
        """Rebuild from :meth:`to_dict` output (``unstable`` back to booleans).

        Parameters
        ----------
        data : dict
            The ``data`` member of a ``stability.json`` file.

        Returns
        -------
        StabilityChart
            The chart.
        """
        out = super().from_dict(data)
        return replace(out, unstable=np.asarray(data["unstable"], bool))


def _points(model, base, param, v, param2, values2):
    i, i2 = model.parameter_names.index(param), model.parameter_names.index(param2)
    P = np.repeat(base[None, :], len(values2), axis=0)
    P[:, i], P[:, i2] = v, values2
    return P


def _classify(sign_T, sign_2T, mean_trace):
    """2-state Jury test from the signs of det(I - M) and det(I + M) and det M = exp(mean trace * T)."""
    return (sign_T < 0) | (sign_2T < 0) | (mean_trace > 1e-12)


@single_threaded
def fluctuation_borders(
    model: Any,
    param2: str,
    params: dict | None = None,
    *,
    harmonics: int = HARMONICS,
    window: tuple[float, float] | None = None,
    samples: int | None = None,
    all: bool = False,  # noqa: A002 -- the name users type: every eigenvalue
) -> list[tuple[float, str]]:
    r"""The border values of ``param2`` (affine in :math:`A`) at one parameter point, from one eigenproblem per kind.

    The truncated Hill matrix of :math:`N` harmonics has :math:`2(2N+1)n` eigenvalues per kind;
    most real ones are artefacts of the truncation. By default only the *physical* borders
    :math:`\sigma` are returned, those that

    1. lie in the parameter's declared range ``[min, max]`` (the model file) and where the
       stiffness stays positive over the whole period,
       :math:`K_0(t) + (\sigma - \sigma_a)K_1(t) \succ 0` for every :math:`t`
       (:func:`~gearctl.linear.fourier.positive_stiffness_range`; a 1-DOF gear:
       :math:`k(t) = 1 + \kappa(k_p(t) - 1) > 0`), and
    2. are converged in the truncation: a border of the same kind at :math:`N' = N +
       \max(4, \lfloor N/2\rfloor)` harmonics lies within
       :math:`|\sigma_N - \sigma_{N'}| \le 10^{-3}(1 + |\sigma_N|)`.

    ``all=True`` returns every real eigenvalue (e.g. Mathieu's characteristic values far
    outside a gear's range, Zajíček & Dupal 2017's borders of the equation as written).

    Parameters
    ----------
    model : Model
        A model linear in its state.
    param2 : str
        The fluctuation parameter; :math:`A` must be affine in it (:func:`is_affine`).
    params : dict, optional
        Parameter values that override the model's defaults (the point; ``param2``'s value
        is the reference :math:`\kappa_a`).
    harmonics : int
        N of the system matrix.
    window : (lo, hi), optional
        Keep the borders in this interval (default: every one that passes the test above).
    samples : int, optional
        FFT samples per period (default max(256, 8N + 8)).
    all : bool, optional
        Every real eigenvalue, without the physical test (default False).

    Returns
    -------
    list of (float, str)
        (value2, kind) of every border, sorted by value2; plain Python floats.

    Raises
    ------
    InputError
        When :math:`A` is not affine in ``param2`` or the model is not linear.
    """
    p = model.parameter_values(params)
    name = model.parameter(param2).name
    if not is_affine(model, name):
        raise InputError(
            f"parameter {param2}: the system matrix is not affine in it; "
            "use stability_chart (root finding) instead"
        )
    N = check_harmonics(harmonics)
    x_ref = linear_state(model, p)
    i2 = model.parameter_names.index(name)
    K = int(samples or max(SAMPLES, 8 * N + 8))
    out = _affine_column(model, p, x_ref, i2, p[i2], N, K)
    lo, hi = window if window is not None else (-math.inf, math.inf)
    found = sorted((float(s), k) for k, roots in out[0].items() for s in roots if lo <= s <= hi)
    if all:
        return found
    return _physical(model, p, x_ref, i2, N, K, samples, found)


def _physical(model, p, x_ref, i2, N, K, samples, found):
    """The borders of ``found`` in the valid range and converged at N' harmonics (see above)."""
    q = model.parameter(model.parameter_names[i2])
    lo, hi = positive_stiffness_range(model, p, x_ref, i2, K)
    lo = max(lo, -math.inf if q.min is None else q.min)
    hi = min(hi, math.inf if q.max is None else q.max)
    found = [(s, k) for s, k in found if lo <= s <= hi]
    if not found:
        return []
    N2 = N + max(4, N // 2)
    K2 = int(samples or max(SAMPLES, 8 * N2 + 8))
    finer = _affine_column(model, p, x_ref, i2, p[i2], N2, K2)[0]
    return [
        (s, k)
        for s, k in found
        if finer[k].size and np.abs(finer[k] - s).min() <= CONVERGED * (1 + abs(s))
    ]


CONVERGED = 1e-3
"""Relative change between N and N' harmonics below which a border is converged
(:func:`fluctuation_borders`)."""


def _affine_column(model, p, x_ref, i2, s_a, N, K):
    """Border values of parameter i2 (both kinds) at point p, and the signs of det(I -+ M) at s_a."""
    P = np.repeat(p[None, :], 2, axis=0)
    P[0, i2], P[1, i2] = s_a, s_a + 1.0
    T, A_hat, _ = fourier_form(
        model, P, x_ref, K, forcing=False
    )  # affine: 2nd point = the slope, unchecked
    B = A_hat[1] - A_hat[0]
    roots, signs = {}, {}
    support = np.abs(B).max(axis=0) > 1e-13 * max(np.abs(B).max(), 1e-300)
    R, C = np.nonzero(support.any(axis=1))[0], np.nonzero(support.any(axis=0))[0]
    n = B.shape[-1]
    for kind, nu in zip(KINDS, (0.0, 0.5)):
        H = system_matrix(A_hat[0], T[0], N, nu)
        signs[kind] = np.sign(np.linalg.slogdet(H)[0].real)
        if not R.size:
            roots[kind] = np.zeros(0)
            continue
        J = H.shape[-1] // n
        rows = (np.arange(J)[:, None] * n + R[None, :]).ravel()
        cols = (np.arange(J)[:, None] * n + C[None, :]).ravel()
        TB = system_matrix(0 * B, T[0], N, nu) - system_matrix(B, T[0], N, nu)  # T(B)
        # T(B) lives on rows R, columns C: the nonzero eigenvalues of H^-1 T(B) are those of the reduced
        # (P_C^T H^-1 P_R) T(B)_RC (size J |C| instead of J n)
        E = np.zeros((H.shape[-1], rows.size), complex)
        E[rows, np.arange(rows.size)] = 1
        mu = np.linalg.eigvals(np.linalg.solve(H, E)[cols, :] @ TB[np.ix_(rows, cols)])
        mu = mu[np.abs(mu) > 1e-14]
        sigma = 1 / mu
        real = np.abs(sigma.imag) <= _REAL * (1 + np.abs(sigma))
        roots[kind] = np.sort(s_a + sigma[real].real)
    trace = np.trace(A_hat[0, 0]).real, np.trace(B[0]).real
    return roots, signs, trace


@single_threaded
def _check_work(method, N, K, steps, cells):
    """Refuse a chart beyond the limits of :mod:`gearctl.limits`, before any computation."""
    limits.check("chart_cells", "values2", cells, "len(values) x len(values2)")
    if method == "floquet":
        limits.check("rk4_steps", "steps", cells * steps, "grid cells x steps")
    else:
        limits.check("harmonics", "harmonics", N)
        limits.check("simulation_samples", "samples", K)


def stability_chart(
    model: Any,
    param: str,
    values: Any,
    param2: str,
    values2: Any,
    params: dict | None = None,
    *,
    method: str = "pgf",
    harmonics: int = HARMONICS,
    samples: int | None = None,
    steps: int = 256,
    progress: Any = None,
) -> StabilityChart:
    r"""Stability of the periodic solution of a linear model over a (``param``, ``param2``) grid.

    Parameters
    ----------
    model : Model
        Linear in its state at every grid point.
    param, values : str, sequence
        First axis (typically the frequency ``Omega``).
    param2, values2 : str, sequence
        Second axis (the fluctuation: ``kappa``, ``eps``; or an implicit one: ``contact_ratio``, ``a``).
    params : dict, optional
        Parameter values that override the model's defaults (the other parameters).
    method : {"pgf", "floquet", "hill"}
        The method (see the module docstring).
    harmonics : int
        N of the system matrix (``pgf``, ``hill``).
    samples : int, optional
        FFT samples per period (default max(256, 8N + 8)).
    steps : int
        RK4 steps per period of the monodromy (``floquet``).
    progress : callable, optional
        ``progress(done, total)`` over the values of ``param`` (the chart's columns).

    Returns
    -------
    StabilityChart
        The stability of every grid point and the borders.

    Raises
    ------
    InputError
        Bad arguments, work beyond a limit of :mod:`gearctl.limits`, a nonlinear model, or ``pgf`` on a model with more than 2 states.
    """
    started = time.perf_counter()
    if method not in METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    N = check_harmonics(harmonics)
    K = int(samples or max(SAMPLES, 8 * N + 8))
    if method == "floquet" and (
        isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1
    ):
        raise InputError(f"steps: expected a whole number >= 1, got {steps!r}")
    values, values2 = (np.asarray(v, float).ravel() for v in (values, values2))
    if param == param2:
        raise InputError(f"param and param2 must differ (both {param!r})")
    if not values.size or not values2.size:
        raise InputError("values and values2 must not be empty")
    _check_work(method, N, K, steps, values.size * values2.size)
    q, q2 = model.parameter(param), model.parameter(param2)
    for name, vals in ((q, values), (q2, values2)):
        for v in vals:
            name.check(v)
    values2 = np.sort(values2)
    base = model.parameter_values(params)
    x_ref = linear_state(model, base)
    for v in values[[0, -1]]:  # linearity must hold across the grid (e.g. no backlash appears)
        for s in values2[[0, -1]]:
            linear_state(model, _points(model, base, param, v, param2, [s])[0])
    if method in ("pgf",) and len(model.states) != 2:
        raise InputError(
            f"method pgf classifies 2-state (one-DOF) models; model {model.name} has "
            f'{len(model.states)} states: use method="hill" or "floquet"'
        )
    affine = is_affine(model, param2)
    runner = {"pgf": _chart_pgf, "floquet": _chart_floquet, "hill": _chart_hill}[method]
    unstable, borders = runner(
        model, base, x_ref, param, values, param2, values2, N, K, steps, affine, progress
    )
    options = {"harmonics": N, "samples": K} if method != "floquet" else {"steps_per_period": steps}
    return StabilityChart(
        model=model.name,
        params=model.parameter_dict(base),
        param=param,
        param2=param2,
        values=values,
        values2=values2,
        unstable=np.asarray(unstable, bool),
        borders=tuple(borders),
        method=method,
        affine=affine,
        options=options,
        elapsed_s=time.perf_counter() - started,
    )


def _chart_pgf(
    model, base, x_ref, param, values, param2, values2, N, K, steps, affine, progress=None
):
    i2 = model.parameter_names.index(param2)
    unstable = np.zeros((values2.size, values.size), bool)
    borders = []
    lo, hi = values2[0], values2[-1]
    for c, v in enumerate(values):
        if affine:
            # reference a hair above lo: the signs there are never those of a border lying on a grid value
            # (e.g. kappa = 0, zeta = 0 at Omega = 2/j, where H is singular)
            s_a = lo + 1e-7 * math.pi * max(1.0, hi - lo)
            p = _points(model, base, param, v, param2, [s_a])[0]
            roots, signs, (tr0, tr1) = _affine_column(model, p, x_ref, i2, s_a, N, K)
            crossed = {
                k: np.searchsorted(r, values2, side="right") - np.searchsorted(r, s_a, side="right")
                for k, r in roots.items()
            }
            sT = signs["T"] * (-1.0) ** crossed["T"]
            s2T = signs["2T"] * (-1.0) ** crossed["2T"]
            unstable[:, c] = _classify(sT, s2T, tr0 + (values2 - s_a) * tr1)
            borders += [
                Border(float(v), float(r), k) for k in KINDS for r in roots[k] if lo <= r <= hi
            ]
        else:
            P = _points(model, base, param, v, param2, values2)
            g = _implicit_functions(model, P, x_ref, N, K)
            unstable[:, c] = _classify(g["T"], g["2T"], g["trace"])
            for kind in KINDS:
                for a in np.nonzero(np.sign(g[kind][:-1]) * np.sign(g[kind][1:]) < 0)[0]:

                    def fun(s, kind=kind, v=v):
                        return _implicit_functions(
                            model, _points(model, base, param, v, param2, [s]), x_ref, N, K
                        )[kind][0]

                    borders.append(
                        Border(
                            float(v),
                            float(brentq(fun, values2[a], values2[a + 1], xtol=1e-12)),
                            kind,
                        )
                    )
        if progress is not None:
            progress(c + 1, values.size)
    return unstable, borders


def _implicit_functions(model, P, x_ref, N, K):
    """sign(det H_nu) |det H_nu|^(1/dim) for both kinds at each parameter vector, and the mean trace of A."""
    T, A_hat, _ = fourier_form(model, P, x_ref, K, forcing=False)
    out = {
        kind: det_sign_scaled(system_matrix(A_hat, T, N, nu)) for kind, nu in zip(KINDS, (0.0, 0.5))
    }
    out["trace"] = np.trace(A_hat[:, 0], axis1=-2, axis2=-1).real
    return out


def _chart_floquet(
    model, base, x_ref, param, values, param2, values2, N, K, steps, affine, progress=None
):
    n = len(model.states)
    unstable = np.zeros((values2.size, values.size), bool)
    borders = []
    eye = np.eye(n)
    for c, v in enumerate(values):
        M = monodromy(model, _points(model, base, param, v, param2, values2), steps, x_ref)
        unstable[:, c] = np.abs(sorted_multipliers(M)[:, 0]) > 1 + _FLOQUET_TOL
        for kind, sgn in zip(KINDS, (-1.0, 1.0)):
            d = np.linalg.det(eye + sgn * M)
            for a in np.nonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0)[0]:

                def fun(s, sgn=sgn, v=v):
                    Ms = monodromy(
                        model, _points(model, base, param, v, param2, [s]), steps, x_ref
                    )[0]
                    return np.linalg.det(eye + sgn * Ms)

                borders.append(
                    Border(
                        float(v), float(brentq(fun, values2[a], values2[a + 1], xtol=1e-12)), kind
                    )
                )
        if progress is not None:
            progress(c + 1, values.size)
    return unstable, borders


def _chart_hill(
    model, base, x_ref, param, values, param2, values2, N, K, steps, affine, progress=None
):
    unstable = np.zeros((values2.size, values.size), bool)
    borders = []
    for c, v in enumerate(values):
        T, A_hat, _ = fourier_form(
            model, _points(model, base, param, v, param2, values2), x_ref, K, forcing=False
        )
        top = floquet_exponents(A_hat, T, N)[:, 0]
        unstable[:, c] = top.real > _HILL_TOL
        for a in np.nonzero(unstable[:-1, c] != unstable[1:, c])[0]:
            u = a if unstable[a, c] else a + 1
            Om = 2 * np.pi / T[u]
            half = abs(math.remainder(top[u].imag, Om)) > Om / 4
            borders.append(
                Border(float(v), float(0.5 * (values2[a] + values2[a + 1])), "2T" if half else "T")
            )
        if progress is not None:
            progress(c + 1, values.size)
    return unstable, borders


def default_axes(model: Any) -> tuple[str, str] | None:
    r"""The natural chart axes of a model: (frequency, fluctuation) parameter names, or ``None``.

    The frequency is the first parameter the period depends on; the fluctuation the first
    parameter in which :math:`A` is affine with a time-varying slope :math:`\partial A/\partial q`
    (``kappa`` of ``zajicek2017``, ``eps`` of ``wang2017``; not the damping).

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    (str, str) or None
        The (frequency, fluctuation) names, or ``None`` when the model has no such pair.
    """
    s = model.symbolic
    J = ca.jacobian(s.rhs_expr, s.state)
    freq = [
        q for i, q in enumerate(model.parameter_names) if ca.depends_on(s.period_expr, s.param[i])
    ]
    fluct = [
        q
        for i, q in enumerate(model.parameter_names)
        if q not in freq
        and is_affine(model, q)
        and ca.depends_on(ca.jacobian(ca.vec(J), s.param[i]), s.t)
    ]
    return (freq[0], fluct[0]) if freq and fluct else None
