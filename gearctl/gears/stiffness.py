r"""The mesh stiffness of a gear pair over the mesh cycle, by ISO 6336-1 method B or the PEM.

Both methods give the time-varying mesh stiffness :math:`k(\tau)` along the line of action
over the mesh cycle (:math:`\tau` in mesh periods, :math:`\tau = 0` when a new tooth pair
enters contact at the pinion root, so the double-contact zone is
:math:`0 \le \tau < \varepsilon_\alpha - 1`), its mean :math:`k_m` and its real Fourier
series normalised by the mean (the form of :func:`gearctl.model.waveforms.fourier`, mesh
phase :math:`\theta = 2\pi\tau`):

.. math:: k(\theta) = k_m\,[1 + \textstyle\sum_j a_j\cos j\theta + b_j\sin j\theta].

ISO 6336-1:2019 method B (:mod:`gearctl.gears.iso6336`) gives the rectangular wave
:math:`c'` in single and :math:`1.75c'` in double contact. The potential-energy method
(:mod:`gearctl.gears.pem`) gives the single-pair curve :math:`k_p(\sigma)`, and the mesh
:math:`k(\tau) = \sum_n k_p(\tau + n)` over the pairs in contact
(:math:`0 \le \tau + n \le \varepsilon_\alpha`); its Fourier coefficients
:math:`c_j = \int_0^{\varepsilon_\alpha} k_p(\sigma)e^{-2\pi ij\sigma}d\sigma` are exact
integrals of the single-pair curve (:func:`pair_fourier`; no sampling of the jumps).

**Helical pairs** (both methods) use the thin-slice approximation: the transverse (spur)
waveform averaged over the stagger of the contact lines, :math:`\varepsilon_\beta` mesh
periods, i.e. the coefficients times
:math:`e^{-i\pi j\varepsilon_\beta}\sin(\pi j\varepsilon_\beta)/(\pi j\varepsilon_\beta)`
(:func:`stagger_factor`).
"""

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, ClassVar

import numpy as np

from gearctl.errors import InputError
from gearctl.gears.geometry import GearPair, _number, per_gear
from gearctl.gears.iso6336 import E_STEEL, IsoStiffness, iso6336
from gearctl.gears.pem import PemPair
from gearctl.results import Result

METHODS = ("iso6336", "pem")
"""The methods of :func:`mesh_stiffness`."""


def pair_fourier(
    k_pair: Callable, contact_ratio: float, harmonics: int, nodes: int = 160
) -> tuple[float, np.ndarray]:
    """Mean and normalised Fourier coefficients of the mesh waveform of a single-pair curve.

    The mesh stiffness sums ``k_pair(sigma)``, 0 <= sigma <= contact_ratio, with period 1, so its
    coefficients are :math:`c_j = \\int_0^{\\varepsilon} k_p(\\sigma) e^{-2\\pi ij\\sigma} d\\sigma`
    (Gauss-Legendre, ``nodes`` points), :math:`a_j = 2\\,\\mathrm{Re}\\,c_j/c_0`,
    :math:`b_j = -2\\,\\mathrm{Im}\\,c_j/c_0`.

    Parameters
    ----------
    k_pair : callable
        The single-pair stiffness ``k_pair(sigma)`` (vectorised), N/m.
    contact_ratio : float
        :math:`\\varepsilon`, the length of the pair curve in mesh periods.
    harmonics : int
        Number of harmonics returned.
    nodes : int
        Gauss-Legendre nodes.

    Returns
    -------
    mean : float
        The mean mesh stiffness :math:`c_0`.
    coefficients : ndarray, shape (harmonics, 2)
        Rows [a_j, b_j].
    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    sigma = contact_ratio * (x + 1) / 2
    wk = w * contact_ratio / 2 * np.asarray(k_pair(sigma), float)
    j = np.arange(1, int(harmonics) + 1)[:, None]
    c = np.sum(wk * np.exp(-2j * np.pi * j * sigma), axis=1)
    c0 = float(np.sum(wk))
    return c0, np.column_stack([2 * c.real / c0, -2 * c.imag / c0])


def stagger_factor(overlap_ratio: float, harmonics: int) -> np.ndarray:
    """Thin-slice helical averaging of harmonic j over the stagger :math:`\\varepsilon_\\beta`.

    Parameters
    ----------
    overlap_ratio : float
        :math:`\\varepsilon_\\beta`.
    harmonics : int
        Number of harmonics.

    Returns
    -------
    ndarray, shape (harmonics,), complex
        :math:`e^{-i\\pi j\\varepsilon_\\beta}\\operatorname{sinc}(j\\varepsilon_\\beta)`, j = 1..harmonics.
    """
    j = np.arange(1, int(harmonics) + 1)
    w = np.pi * j * overlap_ratio
    return np.exp(-1j * w) * np.sinc(j * overlap_ratio)  # np.sinc(x) = sin(pi x)/(pi x)


def _apply_stagger(coef, overlap_ratio):
    if overlap_ratio == 0:
        return coef
    z = (coef[:, 0] - 1j * coef[:, 1]) * stagger_factor(overlap_ratio, len(coef))
    return np.column_stack([z.real, -z.imag])


@dataclass(frozen=True)
class MeshStiffness(Result):
    """The mesh stiffness of a gear pair by one method (:func:`mesh_stiffness`).

    Attributes
    ----------
    method : {"iso6336", "pem"}
        The method.
    pair : GearPair
        The gear pair (the equivalent pair of a bevel pair).
    contact_ratio, overlap_ratio : float
        :math:`\\varepsilon_\\alpha` and :math:`\\varepsilon_\\beta`.
    c_prime_th, c_prime, c_gamma_alpha : float
        N/(mm µm). ISO: the standard's values. PEM: c' = c'_th = the largest single-pair stiffness
        over the path of contact per face width, c_gamma_alpha = the mean mesh stiffness per face width.
    k_mean : float
        Mean mesh stiffness along the line of action, N/m.
    k_fourier : ndarray, shape (S, 2)
        [a_j, b_j] normalised by the mean (mesh phase 2 pi tau, tau = 0 at the start of double contact).
    tau, k : ndarray
        The waveform over two mesh cycles (k in N/m; spur: exact sum of pairs; helical: slice average).
    pair_tau, pair_k : ndarray
        The single-pair stiffness (N/m) along the path of contact, tau in [0, contact_ratio].
    iso : IsoStiffness
        The ISO 6336-1 values (always computed, for comparison; JSON key ``iso6336`` too).
    components : dict of ndarray
        PEM compliance terms (mm/N) at ``pair_tau``; empty for ISO.
    options : dict
        E, nu, bore diameters, harmonics, torque: the inputs of the computation.
    """

    kind: ClassVar[str] = "stiffness"

    method: str
    pair: GearPair
    contact_ratio: float
    overlap_ratio: float
    c_prime_th: float
    c_prime: float
    c_gamma_alpha: float
    k_mean: float
    k_fourier: np.ndarray
    tau: np.ndarray
    k: np.ndarray
    pair_tau: np.ndarray
    pair_k: np.ndarray
    iso: IsoStiffness
    components: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)

    @property
    def model(self) -> str:
        """The name written into a file header: ``"gear pair z1/z2"``."""
        return f"gear pair {self.pair.z1:g}/{self.pair.z2:g}"

    @property
    def total_contact_ratio(self) -> float:
        """:math:`\\varepsilon_\\gamma = \\varepsilon_\\alpha + \\varepsilon_\\beta` (ISO 6336-1:2019;
        total contact ratio); equal to :math:`\\varepsilon_\\alpha` for a spur pair."""
        return self.contact_ratio + self.overlap_ratio

    @property
    def pairs_in_contact(self) -> tuple[int, int]:
        """(n, n + 1): the fewer and the more tooth pairs in contact over a mesh cycle.

        A tooth pair touches somewhere on the face from the instant its first transverse slice
        enters contact until its last slice, :math:`\\varepsilon_\\beta` mesh periods behind,
        leaves it: :math:`\\varepsilon_\\gamma = \\varepsilon_\\alpha + \\varepsilon_\\beta` mesh
        periods (ISO 6336-1:2019). So :math:`n = \\lfloor\\varepsilon_\\gamma\\rfloor`
        pairs, and :math:`n + 1` for a fraction :math:`\\varepsilon_\\gamma - n` of each cycle.
        A spur pair has :math:`\\varepsilon_\\gamma = \\varepsilon_\\alpha`.

        Returns
        -------
        tuple of int
            ``(n, n + 1)``.
        """
        n = math.floor(self.total_contact_ratio)
        return n, n + 1

    @property
    def contact_zones(self) -> list[tuple[float, float]]:
        """Intervals (start, end), in mesh periods over the two plotted cycles, with n + 1 pairs in
        contact (:attr:`pairs_in_contact`: from the total contact ratio); n pairs elsewhere.

        Returns
        -------
        list of tuple
            ``(start, end)`` per plotted cycle, ``end - start`` the fractional part of
            :math:`\\varepsilon_\\gamma`.
        """
        d = self.total_contact_ratio - math.floor(self.total_contact_ratio)
        return [(c, c + d) for c in (0.0, 1.0)]

    def contact_line_length(self, tau: Any) -> np.ndarray:
        """Total length of the contact lines at ``tau`` (mesh periods), mm.

        Each tooth pair in contact carries a line across the face inclined at the base helix
        angle :math:`\\beta_b`; its transverse slice at stagger :math:`u \\in [0,
        \\varepsilon_\\beta]` is in contact for :math:`0 \\le \\tau - u - n < \\varepsilon_\\alpha`
        (pair n). The total length is

        .. math:: L(\\tau) = \\frac{b}{\\cos\\beta_b}\\,\\frac{1}{\\varepsilon_\\beta}\\sum_n
           \\bigl|[0, \\varepsilon_\\beta] \\cap (\\tau - n - \\varepsilon_\\alpha, \\tau - n]\\bigr|,

        whose mean over a cycle is :math:`b\\,\\varepsilon_\\alpha/\\cos\\beta_b` (ISO 6336-1's
        mean contact-line length). A spur pair: :math:`L = b\\,N(\\tau)`, N the pairs in contact.

        Parameters
        ----------
        tau : float or array_like
            Time in mesh periods (0: a new pair enters contact).

        Returns
        -------
        ndarray
            :math:`L(\\tau)`, mm.
        """
        tau = np.asarray(tau, float)
        ea, eb = self.contact_ratio, self.overlap_ratio
        b = self.pair.face_width
        lo = np.floor(tau.min()) - math.ceil(ea + eb) - 1 if tau.size else 0
        hi = np.ceil(tau.max()) + 1 if tau.size else 0
        total = np.zeros_like(tau)
        for n in np.arange(lo, hi + 1):
            s = tau - n
            if eb > 0:
                total += np.clip(np.minimum(eb, s) - np.maximum(0.0, s - ea), 0.0, None)
            else:
                total += (s >= 0) & (s < ea)
        if eb > 0:
            return b / math.cos(self.pair.beta_b) * total / eb
        return b * total

    def waveform(self, theta: Any) -> np.ndarray:
        """The Fourier series of the mesh stiffness at mesh phase ``theta``.

        Parameters
        ----------
        theta : float or array_like
            Mesh phase :math:`2\\pi\\tau`, rad.

        Returns
        -------
        ndarray
            :math:`k(\\theta)`, N/m.
        """
        j = np.arange(1, len(self.k_fourier) + 1)
        th = np.asarray(theta, float)[..., None]
        return self.k_mean * (
            1
            + np.sum(
                self.k_fourier[:, 0] * np.cos(j * th) + self.k_fourier[:, 1] * np.sin(j * th),
                axis=-1,
            )
        )

    def extra_dict(self) -> dict[str, Any]:
        """The keys besides the fields: ``k_min``, ``k_max`` (N/m), ``iso6336``, and
        ``total_contact_ratio`` with ``pairs_in_contact`` ([n, n + 1]).

        Returns
        -------
        dict
            The extra JSON entries.
        """
        return {
            "k_min": float(self.k.min()),
            "k_max": float(self.k.max()),
            "iso6336": self.iso,
            "total_contact_ratio": float(self.total_contact_ratio),
            "pairs_in_contact": list(self.pairs_in_contact),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "MeshStiffness":
        """Rebuild from :meth:`to_dict` output (``components`` back to arrays).

        Parameters
        ----------
        data : dict
            The ``data`` member of a ``stiffness.json`` file.

        Returns
        -------
        MeshStiffness
            The result.
        """
        out = super().from_dict(data)
        components = {k: np.asarray(v, float) for k, v in out.components.items()}
        return replace(out, components=components)


def _iso_waveform(pair: GearPair, iso: IsoStiffness, harmonics: int):
    """Mean, coefficients, pair curve, slice waveform and (c'_th, c', c_gamma_alpha) of ISO."""
    from gearctl.model.waveforms import rectangular_fourier, rectangular_mesh

    eps = pair.contact_ratio
    if eps >= 2:
        raise InputError(
            f"method iso6336: its rectangular waveform needs a contact ratio below 2 "
            f"(got {eps:.4f}); use method 'pem'"
        )
    k_mean = iso.c_gamma_alpha * pair.face_width * 1e6
    a, bj = rectangular_fourier(eps, 1.75, harmonics)
    single = iso.c_prime * pair.face_width * 1e6

    def k_pair(
        sigma,
    ):  # the pair curve the rectangular wave implies: c' single, 1.75 c'/2 each in double
        s = np.asarray(sigma, float)
        return np.where((s < eps - 1) | (s > 1), 0.875 * single, single)

    def slice_wave(tau):
        return k_mean * rectangular_mesh(2 * np.pi * tau, eps, 1.75)

    values = iso.c_prime_th, iso.c_prime, iso.c_gamma_alpha
    return k_mean, np.column_stack([a, bj]), k_pair, slice_wave, values


def _pem_pair(pair: GearPair, E: float, nu: float, bore_diameter: Any, nodes: int) -> PemPair:
    """The PEM single pair, after the checks on undercut and bores."""
    for i in (1, 2):
        if pair.undercut(i):
            raise InputError(
                f"z{i}: tooth {i} is undercut by the cutter and the PEM profile here has no "
                f"undercut; use more teeth or a positive shift x{i}, or method 'iso6336'"
            )
    bore = per_gear(
        bore_diameter if bore_diameter is not None else (pair.root_radius(1), pair.root_radius(2)),
        "bore_diameter",
    )
    for i, d in zip((1, 2), bore):
        if not d / 2 < pair.root_radius(i):
            raise InputError(f"bore_diameter: {d:g} mm of gear {i} is not inside its root circle")
    return PemPair(pair, E, nu, (bore[0] / 2, bore[1] / 2), nodes)


def _pem_waveform(pem: PemPair, harmonics: int):
    """Mean, coefficients, pair curve, slice waveform and (c'_th, c', c_gamma_alpha) of the PEM."""
    eps, b = pem.pair.contact_ratio, pem.pair.face_width
    k_mean, coef = pair_fourier(pem.stiffness, eps, harmonics)

    def slice_wave(tau):
        s = np.mod(tau, 1.0)
        total = np.zeros_like(s)
        for n in range(int(math.ceil(eps)) + 1):
            on = s + n <= eps
            total[on] += pem.stiffness(s[on] + n)
        return total

    c_p = float(np.max(pem.stiffness(np.linspace(0, eps, 401)))) / b * 1e-6
    return k_mean, coef, pem.stiffness, slice_wave, (c_p, c_p, k_mean / b * 1e-6)


def mesh_stiffness(
    pair: GearPair,
    method: str = "pem",
    E: Any = E_STEEL,
    nu: float = 0.3,
    bore_diameter: Any = None,
    harmonics: int = 20,
    torque: float | None = None,
    nodes: int = 48,
    samples: int = 801,
    progress: Any = None,
) -> MeshStiffness:
    """Mesh stiffness of ``pair`` by ISO 6336-1 method B or the potential-energy method.

    Parameters
    ----------
    pair : GearPair
        The gear pair.
    method : {"iso6336", "pem"}
        The method (see the module docstring).
    E, nu : float
        Young's modulus (N/mm^2; one value, or one per gear for ISO) and Poisson's ratio. ISO uses E
        only through E/E_st (its fit is for nu = 0.3); the PEM uses both, for one material.
    bore_diameter : float or (float, float), optional
        Bore diameters (mm) for the PEM fillet-foundation term; default half the root diameters
        (h = r_f/r_int = 2).
    harmonics : int
        Number of Fourier harmonics returned.
    torque : float, optional
        Pinion torque (N m) for the ISO load correction.
    nodes : int
        Gauss-Legendre nodes of the PEM profile integrals (per tooth segment).
    samples : int
        Points of the waveform ``tau``, ``k`` over two mesh cycles.
    progress : callable, optional
        ``progress(done, total)`` over blocks of ``tau`` of a helical pair's slice average
        (the PEM's long part: 51 s for a 30/40-tooth pair at 20 degrees).

    Returns
    -------
    MeshStiffness
        The stiffness, its waveform and Fourier series, and the ISO values.

    Raises
    ------
    InputError
        Bad arguments, an undercut tooth (PEM), or a contact ratio of 2 or more (ISO).
    """
    if method not in METHODS:
        raise InputError(f"method: expected one of {', '.join(METHODS)}, got {method!r}")
    if not (isinstance(harmonics, (int, np.integer)) and 1 <= harmonics <= 200):
        raise InputError(f"harmonics: expected a whole number in 1..200, got {harmonics!r}")
    E1, E2 = per_gear(E, "E")
    nu = float(nu)
    if not 0 <= nu < 0.5:
        raise InputError(f"nu: Poisson's ratio must lie in [0, 0.5), got {nu:g}")
    if torque is not None:
        torque = _number("torque", torque)
    iso = iso6336(pair, (E1, E2), torque=torque)
    eps, eb = pair.contact_ratio, pair.overlap_ratio
    options = {"E": [E1, E2], "nu": nu, "harmonics": int(harmonics), "torque": torque}
    components = {}
    if method == "iso6336":
        k_mean, coef, k_pair, slice_wave, (c_th, c_p, c_ga) = _iso_waveform(pair, iso, harmonics)
    else:
        if E1 != E2:
            raise InputError("E: the PEM here takes one material for both gears; give one value")
        pem = _pem_pair(pair, E1, nu, bore_diameter, nodes)
        options["bore_diameter"] = [2 * r for r in pem.bore_radius]
        k_mean, coef, k_pair, slice_wave, (c_th, c_p, c_ga) = _pem_waveform(pem, harmonics)
    coef = _apply_stagger(coef, eb)
    tau = np.linspace(0, 2, samples)
    if eb > 0:  # slice average over the stagger (midpoint rule over 256 slices)
        u = (np.arange(256) + 0.5) / 256 * eb
        if progress is None:
            k = slice_wave((tau[:, None] - u[None, :]).ravel()).reshape(tau.size, u.size)
        else:  # in blocks of rows, reported between them
            rows = np.array_split(np.arange(tau.size), 20)
            k = np.empty((tau.size, u.size))
            for j, r in enumerate(rows):
                k[r] = slice_wave((tau[r, None] - u[None, :]).ravel()).reshape(r.size, u.size)
                progress(j + 1, len(rows))
        k = k.mean(axis=1)
    else:
        k = slice_wave(tau)
    pair_tau = np.linspace(0, eps, 201)
    if method == "pem":
        components = pem.compliances(pair_tau)
    return MeshStiffness(
        method=method,
        pair=pair,
        contact_ratio=eps,
        overlap_ratio=eb,
        c_prime_th=c_th,
        c_prime=c_p,
        c_gamma_alpha=c_ga,
        k_mean=float(k_mean),
        k_fourier=coef,
        tau=tau,
        k=k,
        pair_tau=pair_tau,
        pair_k=np.asarray(k_pair(pair_tau), float),
        iso=iso,
        components=components,
        options=options,
    )
