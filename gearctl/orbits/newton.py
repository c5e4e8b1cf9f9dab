r"""The one Newton method of gearctl, its options, and the bordered system of the continuation corrector.

Every nonlinear system gearctl solves goes through :func:`newton`: periodic orbits
(:func:`gearctl.orbits.find_orbit`, through :class:`AtParameters`) and every corrector step of
:mod:`gearctl.bifurcation` (through :class:`BorderedSystem`). A system is any object with

    system.residual(w)     -> r
    system.newton_step(w)  -> (r, dw)   with dw = -J^{-1} r (J exact, or a chord J of a nearby point)

so a discretisation keeps its fused residual-and-step call, and the corrector its reuse of
factorisations, while the iteration, the damping and the stopping rules exist once (as
BifurcationKit's ``Newton.jl`` serves its PALC corrector with the same ``NewtonPar``; Veltz 2020).

The iteration is damped Newton with backtracking on :math:`\|r\|_\infty`,

.. math:: w_{k+1} = w_k - \lambda_k J(w_k)^{-1} r(w_k), \qquad \lambda_k \in \{1, 1/2, 1/4, \dots\},

(Deuflhard 2004, *Newton Methods for Nonlinear Problems*, ch. 3). The corrector's bordered
system is that of pseudo-arclength continuation (Keller 1977, in *Applications of
Bifurcation Theory*), :math:`r(w, \lambda) = 0`, :math:`c \cdot (w, \lambda) = \text{target}`.
"""

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from gearctl._validate import positive, whole
from gearctl.errors import InputError


@dataclass(frozen=True)
class NewtonOptions:
    """Settings of :func:`newton`, checked on construction.

    Parameters
    ----------
    tol : float
        Convergence when :math:`\\|r\\|_\\infty \\le` ``tol``.
    max_iter : int
        Newton iterations at most.
    min_damping : float
        Smallest step fraction :math:`\\lambda` of the backtracking (halved from 1 while the
        residual does not decrease), in (0, 1].
    """

    tol: float = 1e-12
    max_iter: int = 40
    min_damping: float = 1 / 64

    def __post_init__(self):
        positive("NewtonOptions tol", self.tol)
        whole("NewtonOptions max_iter", self.max_iter, 1)
        if (
            isinstance(self.min_damping, bool)
            or not isinstance(self.min_damping, (int, float))
            or not 0 < self.min_damping <= 1
        ):
            raise InputError(
                f"NewtonOptions min_damping: expected a number in (0, 1], got {self.min_damping!r}"
            )


@dataclass(frozen=True)
class NewtonResult:
    """Result of :func:`newton`.

    Attributes
    ----------
    w : ndarray
        The last iterate.
    residual : float
        :math:`\\|r\\|_\\infty` there.
    iterations : int
        The iterations taken.
    success : bool
        Whether :math:`\\|r\\|_\\infty \\le` ``tol`` (or the step fell below :math:`10^{-13}`).
    message : str
        ``"converged"`` or why not.
    """

    w: np.ndarray
    residual: float
    iterations: int
    success: bool
    message: str


def newton(system: Any, w: np.ndarray, options: NewtonOptions | None = None) -> NewtonResult:
    r"""Damped Newton on ``system.residual(w) = 0``.

    From :math:`w_k` with the correction :math:`\delta_k = -J^{-1}r(w_k)`, the step
    :math:`w_{k+1} = w_k + \lambda\delta_k` takes the largest :math:`\lambda = 2^{-j} \ge`
    ``min_damping`` with :math:`\|r(w_{k+1})\|_\infty < (1 - 10^{-4}\lambda)\|r(w_k)\|_\infty`
    (``min_damping`` itself if none does). Stops when :math:`\|r\|_\infty \le` ``tol`` or a
    full step is below :math:`10^{-13}(1 + \|w\|_\infty)`. Each trial point is evaluated with
    ``system.newton_step``, so an accepted point already carries its next correction.

    Parameters
    ----------
    system : object with ``residual(w)`` and ``newton_step(w)``
        The system (:class:`AtParameters`, :class:`BorderedSystem`).
    w : ndarray
        The initial guess.
    options : NewtonOptions, optional
        Tolerance, iteration limit, damping (default ``NewtonOptions()``).

    Returns
    -------
    NewtonResult
        The last iterate and whether it converged.
    """
    opts = options or NewtonOptions()

    def step(w):
        try:
            r, dw = system.newton_step(w)
        except (RuntimeError, np.linalg.LinAlgError):
            r, dw = system.residual(w), np.full_like(w, np.nan)
        return r, dw, np.abs(r).max()

    w = np.asarray(w, float)
    r, dw, norm = step(w)
    if not np.isfinite(norm):
        return NewtonResult(w, norm, 0, False, "the initial guess gives a non-finite residual")
    for it in range(1, opts.max_iter + 1):
        if norm <= opts.tol:
            return NewtonResult(w, norm, it - 1, True, "converged")
        if not np.all(np.isfinite(dw)):
            return NewtonResult(
                w,
                norm,
                it,
                False,
                "singular Jacobian (a multiplier at +1, or a grazing "
                "contact); try another guess or parameter value",
            )
        lam = 1.0
        while True:
            w_try = w + lam * dw
            r_try, dw_try, n_try = step(w_try)
            if np.isfinite(n_try) and (n_try < (1 - 1e-4 * lam) * norm or lam <= opts.min_damping):
                break
            lam /= 2
        if not np.isfinite(n_try):
            return NewtonResult(
                w, norm, it, False, "Newton step gives a non-finite residual; try a better guess"
            )
        small = lam == 1 and np.abs(dw).max() <= 1e-13 * (1 + np.abs(w).max())
        w, dw, norm = w_try, dw_try, n_try
        if small:
            return NewtonResult(w, norm, it, True, "converged (step below 1e-13)")
    ok = norm <= opts.tol
    return NewtonResult(
        w,
        norm,
        opts.max_iter,
        ok,
        "converged"
        if ok
        else f"no convergence in {opts.max_iter} Newton iterations (residual {norm:.2e}); "
        "try another guess",
    )


class AtParameters:
    """A discretisation at fixed parameters and inputs, as a system for :func:`newton`.

    Parameters
    ----------
    disc : Discretisation
        The discretisation (:mod:`gearctl.orbits.protocol`).
    p : ndarray
        The full parameter vector.
    u : ndarray
        The constant inputs.
    """

    def __init__(self, disc: Any, p: np.ndarray, u: np.ndarray):
        self.disc, self.p, self.u = disc, p, u

    def residual(self, w: np.ndarray) -> np.ndarray:
        """The residual :math:`r(w)`.

        Parameters
        ----------
        w : ndarray
            The unknowns.

        Returns
        -------
        ndarray
            :math:`r`.
        """
        return self.disc.residual(w, self.p, self.u)

    def newton_step(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The residual and the Newton correction :math:`-J^{-1}r` at ``w``.

        Parameters
        ----------
        w : ndarray
            The unknowns.

        Returns
        -------
        tuple of ndarray
            ``(r, dw)``.
        """
        return self.disc.newton_step(w, self.p, self.u)


class Factors:
    """LU factors of a square matrix, dense (``scipy.linalg.lu_factor``) or sparse (``splu``).

    Parameters
    ----------
    A : ndarray or scipy.sparse matrix
        The matrix; ``RuntimeError`` when it is not finite or singular.

    Attributes
    ----------
    solve : callable
        ``solve(b)`` -> :math:`A^{-1}b`.
    """

    def __init__(self, A: Any):
        if sp.issparse(A):
            if not np.all(np.isfinite(A.data)):
                raise RuntimeError("non-finite Jacobian")
            try:
                self._lu = spla.splu(sp.csc_matrix(A))
            except RuntimeError:
                raise RuntimeError("singular bordered Jacobian") from None
            self.solve = self._lu.solve
        else:
            if not np.all(np.isfinite(A)):
                raise RuntimeError("non-finite Jacobian")
            # LAPACK's getrf/getrs directly (what lu_factor/lu_solve call, without their
            # argument checks: a tenth of a millisecond per call, at every Newton step); an
            # exactly singular matrix (info > 0) is reported below, as an error
            A = np.asarray(A, float)
            getrf, getrs = sla.get_lapack_funcs(("getrf", "getrs"), (A,))
            lu, piv, info = getrf(A, overwrite_a=False)
            if info < 0 or not np.all(np.abs(np.diag(lu)) > 0):
                raise RuntimeError("singular bordered Jacobian")

            def solve(b):
                x, info = getrs(lu, piv, np.asarray(b, float))
                if info != 0:
                    raise ValueError(f"illegal value in argument {-info} of getrs")
                return x

            self.solve = solve


class BorderedSystem:
    r"""The corrector's system in :math:`z = (w, \lambda)`: the orbit equations of ``disc`` with parameter
    ``index`` set to :math:`\lambda`, bordered by one linear condition,

    .. math:: F(z) = \begin{pmatrix} r(w, \lambda) \\ c\cdot z - \text{target} \end{pmatrix}, \qquad
              F'(z) = \begin{pmatrix} r_w & r_\lambda \\ c^T \end{pmatrix}.

    ``newton_step`` is a chord step with the factors ``factors`` of :math:`F'` at a nearby point
    (the previous branch point's, or its own last ones) while the residual falls by 4 per step,
    and refactorises at the current point otherwise: dense (LAPACK LU) below 64 unknowns,
    sparse LU above.

    Parameters
    ----------
    disc : Discretisation
        The orbit's discretisation.
    index : int
        The continued parameter (position in the parameter vector).
    p : ndarray
        The full parameter vector (its entry ``index`` is replaced by :math:`\lambda`).
    u : ndarray
        The constant inputs.
    c : ndarray
        The bordering row.
    target : float
        Its right-hand side.
    factors : Factors, optional
        Factors of :math:`F'` at a nearby point, for chord steps.
    """

    def __init__(
        self,
        disc: Any,
        index: int,
        p: np.ndarray,
        u: np.ndarray,
        c: np.ndarray,
        target: float,
        factors: Factors | None = None,
    ):
        self.disc, self.index, self.p, self.u = disc, index, p, u
        self.c, self.target, self.factors = np.asarray(c, float), float(target), factors
        self._last = math.inf

    def params(self, lam: float) -> np.ndarray:
        r"""The parameter vector with the continued parameter at ``lam``.

        Parameters
        ----------
        lam : float
            :math:`\lambda`.

        Returns
        -------
        ndarray
            The full parameter vector.
        """
        q = self.p.copy()
        q[self.index] = lam
        return q

    def jacobians(self, z: np.ndarray) -> tuple[Any, np.ndarray]:
        r"""The Jacobians of the orbit equations at ``z``.

        Parameters
        ----------
        z : ndarray
            :math:`(w, \lambda)`.

        Returns
        -------
        tuple
            ``(r_w, r_lambda)``.
        """
        Jw, Jp, _ = self.disc.jacobian(z[:-1], self.params(z[-1]), self.u)
        return Jw, np.asarray(Jp)[:, self.index]

    @staticmethod
    def factorise(Jw: Any, Jl: np.ndarray, c: np.ndarray) -> Factors:
        r"""The factors of the bordered Jacobian ``[[Jw, Jl], [c]]``.

        Parameters
        ----------
        Jw : ndarray or scipy.sparse matrix
            :math:`r_w`.
        Jl : ndarray
            :math:`r_\lambda`.
        c : ndarray
            The bordering row.

        Returns
        -------
        Factors
            Dense below 64 unknowns or when ``Jw`` is dense (harmonic balance, shooting), sparse
            otherwise (collocation).
        """
        if c.size < 64 or not sp.issparse(Jw):
            return Factors(
                np.vstack([np.column_stack([Jw.toarray() if sp.issparse(Jw) else Jw, Jl]), c])
            )
        return Factors(
            sp.vstack(
                [
                    sp.hstack([sp.csc_matrix(Jw), sp.csc_matrix(Jl[:, None])]),
                    sp.csc_matrix(c[None, :]),
                ],
                format="csc",
            )
        )

    def residual(self, z: np.ndarray) -> np.ndarray:
        """The bordered residual :math:`F(z)`.

        Parameters
        ----------
        z : ndarray
            :math:`(w, \\lambda)`.

        Returns
        -------
        ndarray
            :math:`(r(w, \\lambda), c \\cdot z - \text{target})`.
        """
        r = self.disc.residual(z[:-1], self.params(z[-1]), self.u)
        return np.concatenate((r, [self.c @ z - self.target]))

    def newton_step(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""The residual and the (chord) Newton correction at ``z``.

        Parameters
        ----------
        z : ndarray
            :math:`(w, \lambda)`.

        Returns
        -------
        tuple of ndarray
            ``(F(z), -F'^{-1} F(z))``.
        """
        r = self.residual(z)
        norm = np.abs(r).max()
        if self.factors is None or not norm <= 0.25 * self._last:
            self.factors = self.factorise(*self.jacobians(z), self.c)
        self._last = norm
        return r, -self.factors.solve(r)
