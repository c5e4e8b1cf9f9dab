r"""Hill's method: the Floquet exponents of a harmonic-balance orbit from its own Jacobian.

A perturbation :math:`y = e^{\lambda t} q(t)` of the orbit, :math:`q` of period :math:`nT`,
solves :math:`\dot y = A(t) y` (:math:`A = \partial f/\partial x` along the orbit) when
:math:`\dot q + \lambda q = A q`. Expanded in the same :math:`H` harmonics, with :math:`Q` the
coefficients of :math:`q`, this is the eigenproblem of the HB Jacobian
(:mod:`gearctl.orbits.harmonic`)

.. math:: \frac{\partial R}{\partial C}\,Q = \big(\omega D - \mathcal F\,
          \operatorname{blockdiag}(A_j)\,\mathcal F^{-1}\big) Q = -\lambda Q

(Hill 1886; von Groll & Ewins 2001, *J. Sound Vib.* 241; Krack & Gross 2019, *Harmonic Balance
for Nonlinear Vibration Problems*, sec. 4.2 eq. 4.8). Its :math:`n_x(2H + 1)` eigenvalues
approximate each exponent :math:`\lambda` together with its copies :math:`\lambda + ik\omega`
(:math:`q e^{-ik\omega t}` is another periodic factor of the same solution), so
:math:`n_x` of them must be selected. Two rules (``HarmonicBalance(hill=...)``):

``"symmetry"`` (default)
    The criterion of Lazarus & Thomas (2010, "A harmonic-based method for computing the
    stability of periodic solutions of dynamical systems", *C. R. Mécanique* 338, 510--517):
    the copy :math:`\lambda + ik\omega` has its eigenvector's harmonic content shifted by
    :math:`k`, and the converged copy is the one whose content is centred on the middle of the
    truncated spectrum. With the complex coefficients :math:`c_m` (:math:`m = -H..H`) of the
    eigenvector, its centroid :math:`\kappa = \sum_m m|c_m|^2/\sum_m|c_m|^2`; the :math:`n_x`
    eigenvalues of smallest :math:`|\kappa|` are kept. It stays right at large :math:`H`, where
    the poorly resolved copies near the truncation edge can have small imaginary parts.
``"centre"``
    The classic rule: the :math:`n_x` eigenvalues of smallest :math:`|\mathrm{Im}\,\lambda|`.

Either way a candidate that is a copy (:math:`\lambda' \equiv \lambda \bmod i\omega`,
:math:`\lambda' \ne \lambda`) of one already kept is skipped (at a period doubling
:math:`\lambda = \alpha + i\omega/2` and its conjugate are copies of one exponent).

The multipliers are :math:`\mu = e^{\lambda nT}`, and the monodromy
:math:`M = V\operatorname{diag}(\mu)V^{-1}` with the modes :math:`V = (q_1(0), \dots)`
(a mode of a real negative multiplier made real by its phase), real for a conjugate-closed
selection. Continuation takes this :math:`M` for its test functions and the period-doubling
direction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class HillResult:
    """Hill's Floquet analysis of one harmonic-balance orbit.

    Attributes
    ----------
    exponents : ndarray of complex, shape (n_states,)
        The selected Floquet exponents :math:`\\lambda`.
    multipliers : ndarray of complex, shape (n_states,)
        :math:`\\mu = e^{\\lambda nT}`, in the order of ``exponents``.
    modes : ndarray of complex, shape (n_states, n_states)
        The Floquet modes at :math:`t = 0`, one column per exponent.
    monodromy : ndarray, shape (n_states, n_states)
        :math:`M = V\\operatorname{diag}(\\mu)V^{-1}` (real part).
    eigenvalues : ndarray of complex
        All eigenvalues :math:`\\lambda` of the Hill problem.
    centroids : ndarray
        The harmonic centroid :math:`\\kappa` of each eigenvector (order of ``eigenvalues``).
    """

    exponents: np.ndarray
    multipliers: np.ndarray
    modes: np.ndarray
    monodromy: np.ndarray
    eigenvalues: np.ndarray
    centroids: np.ndarray


def centroids(V: np.ndarray, H: int, n: int) -> np.ndarray:
    r"""The harmonic centroid :math:`\kappa = \sum_m m|c_m|^2/\sum_m|c_m|^2` of each column of ``V``.

    Parameters
    ----------
    V : ndarray, shape (n (2H + 1), k)
        Eigenvectors in the real basis, harmonic-major (:math:`a_0, a_1, b_1, \dots`).
    H : int
        The highest harmonic.
    n : int
        States.

    Returns
    -------
    ndarray, shape (k,)
        :math:`\kappa` per column (:math:`c_{\pm k} = (a_k \mp i b_k)/2`).
    """
    Q = V.reshape(2 * H + 1, n, -1)
    a, b = Q[1::2], Q[2::2]
    plus = (np.abs((a - 1j * b) / 2) ** 2).sum(axis=1)  # (H, k)
    minus = (np.abs((a + 1j * b) / 2) ** 2).sum(axis=1)
    zero = (np.abs(Q[0]) ** 2).sum(axis=0)
    m = np.arange(1, H + 1)[:, None]
    total = zero + plus.sum(axis=0) + minus.sum(axis=0)
    return (m * (plus - minus)).sum(axis=0) / np.maximum(total, 1e-300)


def select_exponents(
    lam: np.ndarray, kappa: np.ndarray, n: int, omega: float, rule: str = "symmetry"
) -> np.ndarray:
    r"""Indices of the ``n`` Floquet exponents among Hill's eigenvalues ``lam``.

    Parameters
    ----------
    lam : ndarray of complex
        Hill's eigenvalues :math:`\lambda`.
    kappa : ndarray
        Their eigenvectors' centroids (:func:`centroids`).
    n : int
        How many to keep (the states).
    omega : float
        :math:`\omega = 2\pi/(nT)`, the spacing of the copies.
    rule : {"symmetry", "centre"}
        Smallest :math:`|\kappa|` (Lazarus & Thomas 2010), or smallest :math:`|\mathrm{Im}\,\lambda|`.

    Returns
    -------
    ndarray of int, shape (n,)
        The indices.
    """
    key = np.abs(kappa) if rule == "symmetry" else np.abs(lam.imag)
    order = np.lexsort((np.abs(lam.imag), np.round(key, 9)))
    scale = max(1.0, float(np.abs(lam).max(initial=0.0)))
    chosen = []
    for i in order:
        copy = False
        for j in chosen:
            d = lam[i] - lam[j]
            k = d.imag / omega
            if abs(d.real) <= 1e-6 * scale and abs(k - round(k)) < 1e-3 and round(k) != 0:
                copy = True
                break
        if not copy:
            chosen.append(i)
        if len(chosen) == n:
            break
    return np.array(chosen, int)


def hill(disc: Any, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> HillResult:
    r"""Hill's Floquet exponents, multipliers, modes and monodromy of the HB orbit ``w``.

    Parameters
    ----------
    disc : HarmonicBalanceProblem
        The discretisation.
    w : ndarray
        The unknowns.
    p : ndarray
        The full parameter vector.
    u : ndarray
        The constant inputs.

    Returns
    -------
    HillResult
        The analysis.
    """
    key = (
        np.asarray(w, float).tobytes(),
        np.asarray(p, float).tobytes(),
        np.asarray(u, float).tobytes(),
    )
    hit = disc._last.get("hill")
    if hit is not None and hit[0] == key:
        return hit[1]
    n, H = disc.n, disc.H
    J = disc.hill_matrix(w, p, u)
    ev, V = np.linalg.eig(J)
    lam = -ev
    kappa = centroids(V, H, n)
    omega, Tn = disc.omega(p), disc.period(p)
    idx = select_exponents(lam, kappa, n, omega, disc.method.hill)
    Q = V[:, idx].reshape(2 * H + 1, n, -1)
    modes = Q[0] + Q[1::2].sum(axis=0)  # q(0) = a_0 + sum a_k
    exps = lam[idx]
    mu = np.exp(exps * Tn)
    for c in range(modes.shape[1]):
        if abs(mu[c].imag) <= 1e-9 * max(1.0, abs(mu[c])):  # real multiplier: a real mode
            v = modes[:, c]
            k = int(np.argmax(np.abs(v)))
            modes[:, c] = (v * np.exp(-1j * np.angle(v[k]))).real
            mu[c] = mu[c].real
    M = (modes @ np.diag(mu) @ np.linalg.inv(modes)).real
    result = HillResult(exps, mu, modes, M, lam, kappa)
    disc._last["hill"] = key, result
    return result
