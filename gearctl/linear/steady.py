r"""The periodic steady state of a linear model by the periodic Green's function (PGF).

For :math:`\dot x = A(t)x + f(t)` with :math:`T`-periodic :math:`A`, :math:`f`, the periodic
Green's function

.. math:: G(t,\tau) = \frac1T\sum_{j,m}(H_0^{-1})_{jm}\,e^{i\Omega(jt - m\tau)}

is the :math:`T`-periodic kernel with :math:`x(t) = \int_0^T G(t,\tau) f(\tau)\,d\tau`
(the method of Zajíček & Dupal 2017, written here from the standard theory of linear
periodic systems, since the paper's derivation was not available to us); in the truncated
Fourier basis of :mod:`gearctl.linear.fourier` this integral is :math:`X = H_0^{-1}\hat f`
(:func:`steady_state`). The truncation error falls with :math:`N` like the Fourier tail of the
solution (``studies/zajicek2017_linear.py``). :math:`H_0` is singular iff the homogeneous
system has a :math:`T`-periodic solution (a Floquet multiplier :math:`+1`): then there is no
unique periodic steady state.
"""

import time
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from gearctl import limits
from gearctl._blas import single_threaded
from gearctl.errors import InputError
from gearctl.linear.fourier import (
    HARMONICS,
    bandwidth,
    check_harmonics,
    fourier_form,
    linear_state,
    system_matrix,
)
from gearctl.results import ComplexArray, Result


@dataclass(frozen=True)
class SteadyState(Result):
    r"""Periodic steady state of a linear model by the periodic Green's function (:func:`steady_state`).

    :func:`steady_state` raises when there is no unique periodic solution, so every result is
    a solved one.

    Attributes
    ----------
    model : str
        Name of the model.
    params : dict
        The full parameter set used.
    period : float
        The excitation period :math:`T`.
    harmonics : int
        N: harmonics :math:`j = -N..N` kept (JSON key ``harmonics_kept``).
    coefficients : ndarray, shape (n_states, 2N + 1), complex
        :math:`X_j`, :math:`x(t) = \sum_j X_j e^{ij\Omega t}`.
    output_harmonics : ndarray, shape (N + 1,), complex
        :math:`Y_j`, :math:`j = 0..N`, of the DTE:
        :math:`y = Y_0 + 2\,\mathrm{Re}\sum_{j\ge1} Y_j e^{ij\Omega t}` (JSON key ``harmonics``,
        ``[re, im]`` pairs).
    state0 : ndarray, shape (n_states,)
        :math:`x(0)`, the initial state of the periodic orbit.
    t : ndarray, shape (samples,)
        One period sampled.
    x : ndarray, shape (n_states, samples)
        The states at ``t``.
    y : ndarray, shape (samples,)
        The output (the DTE) at ``t``.
    y_range : tuple of float
        (min, max) of the DTE over the samples.
    tail : float
        :math:`\max_{|j| = N}|X_j| / \max_j |X_j|`: what the truncation leaves out.
    residual : float
        :math:`\|H X - \hat f\| / \|\hat f\|` of the linear solve.
    elapsed_s : float
        Wall time of the computation.
    states : tuple of str
        Names of the states.
    """

    kind: ClassVar[str] = "steady"

    model: str
    params: dict
    period: float
    harmonics: int
    coefficients: ComplexArray
    output_harmonics: ComplexArray
    state0: np.ndarray
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    y_range: tuple
    tail: float
    residual: float
    elapsed_s: float
    states: tuple = field(default=())

    @property
    def x_range(self) -> tuple:
        """0.1 name of y_range, kept for scripts."""
        return self.y_range

    @property
    def options(self) -> dict:
        """The settings written into a file header: ``harmonics``."""
        return {"harmonics": self.harmonics}

    def evaluate(self, t: Any) -> np.ndarray:
        """The states at times ``t`` from the Fourier series.

        Parameters
        ----------
        t : float or array_like
            Times.

        Returns
        -------
        ndarray, shape (n_states, len(t))
            :math:`x(t)`.
        """
        t = np.atleast_1d(np.asarray(t, float))
        j = np.arange(-self.harmonics, self.harmonics + 1)
        return (self.coefficients @ np.exp(2j * np.pi / self.period * np.outer(j, t))).real

    def extra_dict(self) -> dict[str, Any]:
        """The keys of the 0.1 file: ``harmonics`` ([re, im] of :math:`Y_j`), ``harmonics_kept``, ``x_range``.

        Returns
        -------
        dict
            The extra JSON entries.
        """
        return {
            "harmonics": self.output_harmonics,
            "harmonics_kept": self.harmonics,
            "x_range": list(self.y_range),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "SteadyState":
        """Rebuild from :meth:`to_dict` output (``harmonics_kept`` is the field ``harmonics``).

        Parameters
        ----------
        data : dict
            The ``data`` member of a ``steady.json`` file.

        Returns
        -------
        SteadyState
            The result.
        """
        data = dict(data, harmonics=data["harmonics_kept"])
        out = super().from_dict(data)
        return replace(out, y_range=tuple(out.y_range), states=tuple(out.states))


@single_threaded
def steady_state(
    model: Any,
    params: dict | None = None,
    *,
    harmonics: int | None = None,
    samples: int | None = None,
) -> SteadyState:
    r"""The :math:`T`-periodic solution of a linear model, :math:`X = H_0^{-1}\hat f` (PGF in Fourier form).

    Parameters
    ----------
    model : Model
        Linear in its state at these parameters (else :class:`InputError`).
    params : dict, optional
        Parameter values that override the model's defaults.
    harmonics : int, optional
        N, harmonics :math:`-N..N`. Default: twice the bandwidth of :math:`A` and :math:`f`
        (their highest harmonic above 1e-10 of the largest), at least 20 and at most 120:
        the solution of a banded system converges once N reaches two bandwidths
        (``zajicek2017``, a 40-harmonic stiffness: error 3e-2 at N = 20, 8e-4 at 40, 3e-9 at 80).
    samples : int, optional
        Time samples per period for the FFT of :math:`A`, :math:`f` and for ``t, x, y``
        (default max(1024, 8N)).

    Returns
    -------
    SteadyState
        The periodic solution, its harmonics and one period sampled.

    Raises
    ------
    InputError
        Nonlinear model, bad ``harmonics``, work beyond a limit of :mod:`gearctl.limits`, or :math:`H_0` singular (a multiplier +1: no
        unique periodic solution).
    """
    started = time.perf_counter()
    N = None if harmonics is None else check_harmonics(harmonics)
    if N is not None:
        limits.check("harmonics", "harmonics", N)
    K = int(samples or max(1024, 8 * (N or 0)))
    limits.check("simulation_samples", "samples", K)
    p = model.parameter_values(params)
    x_ref = linear_state(model, p)
    (T,), A_hat, f_hat = fourier_form(model, p[None, :], x_ref, K)
    if N is None:
        N = int(np.clip(2 * bandwidth(A_hat, f_hat), HARMONICS, 120))
    if K < 4 * N + 4:
        raise InputError(f"samples ({K}) must be at least 4 harmonics + 4 ({4 * N + 4})")
    n = len(model.states)
    H = system_matrix(A_hat[0], T, N)
    F = f_hat[0][np.arange(-N, N + 1) % K].ravel()
    if np.linalg.cond(H) > 1e13:
        raise InputError(
            f"model {model.name}: the system matrix is singular (a Floquet multiplier +1); "
            "no unique periodic steady state at these parameters"
        )
    X = np.linalg.solve(H, F)
    residual = float(np.linalg.norm(H @ X - F) / max(np.linalg.norm(F), 1e-300))
    C = X.reshape(2 * N + 1, n).T
    amp = np.abs(C).max(axis=0)
    tail = float(max(amp[0], amp[-1]) / max(amp.max(), 1e-300))
    t = T * np.arange(K) / K
    j = np.arange(-N, N + 1)
    x = (C @ np.exp(2j * np.pi / T * np.outer(j, t))).real
    y = np.array(model.functions.output.map(K)(t[None, :], x, p)).ravel()
    Y = np.fft.fft(y) / K
    return SteadyState(
        model=model.name,
        params=model.parameter_dict(p),
        period=float(T),
        harmonics=N,
        coefficients=C,
        output_harmonics=Y[: N + 1],
        state0=C.sum(axis=1).real,
        t=t,
        x=x,
        y=y,
        y_range=(float(y.min()), float(y.max())),
        tail=tail,
        residual=residual,
        elapsed_s=time.perf_counter() - started,
        states=tuple(model.state_names),
    )
