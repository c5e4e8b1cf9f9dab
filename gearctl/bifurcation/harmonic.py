r"""The frequency response by harmonic balance: :func:`harmonic_response` and :class:`HarmonicBranch`.

The branch of periodic orbits of period :math:`nT` is followed by the project's
pseudo-arclength continuation (:func:`gearctl.continuation`) on the multi-harmonic balance
discretisation :class:`gearctl.orbits.harmonic.HarmonicBalance`: the unknowns are the Fourier
coefficients of the states over :math:`nT` up to harmonic :math:`H`, the residual is evaluated
by alternating frequency--time (Cameron & Griffin 1989, *J. Appl. Mech.* 56, 149--154): inverse
DFT to a time grid, the model's compiled right-hand side there (the exact dead zone,
time-varying stiffness and forcing), DFT back. This is the multi-term harmonic balance of
Kahraman & Singh (1990, *J. Sound Vib.* 142, 49--75) and Blankenship & Kahraman (1995,
*J. Sound Vib.* 185, 743--765) for clearance-type gear models, with the folds, period
doublings and Neimark--Sacker points located as on any branch.

At every point of the branch, :func:`harmonic_response` adds what makes its accuracy visible:

* ``amplitudes`` -- the amplitudes :math:`|Y_k|`, :math:`k = 0..H`, of the output's harmonics
  (the dead zone's kink makes them decay algebraically, not exponentially);
* ``residual`` -- the relative time-domain residual
  :math:`\max_t |\dot x_H - f(t, x_H)| / \max_t |\dot x_H|` of the reconstructed orbit, on a
  grid finer than the AFT's;
* ``hill_multipliers`` -- the Floquet multipliers by Hill's method on the HB solution
  (Hill 1886; the sorting of Lazarus & Thomas 2010, *C. R. Mécanique* 338, 510--517);
* ``monodromy_multipliers`` -- those of the engine's monodromy
  :math:`M = \partial x(nT)/\partial x(0)` from the reconstructed :math:`x(0)`;
* ``disagreement`` -- the largest distance between the two sets, matched one to one.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import numpy as np

from gearctl.bifurcation.branch import Branch
from gearctl.errors import InputError
from gearctl.io import jsonable
from gearctl.results import ComplexArray, Result
from gearctl.sweeps.points import SweepResult


@dataclass(frozen=True)
class HarmonicBranch(Result):
    """Result of :func:`harmonic_response`: a branch by harmonic balance and its accuracy per point.

    Attributes
    ----------
    model : str
        The model's name.
    param : str
        The continued parameter.
    params : dict
        The full parameter set at the first point.
    harmonics : int
        :math:`H` asked for (the starting number with ``adaptive``).
    multiple : int
        Orbits of period ``multiple`` x T.
    adaptive : float or None
        The time-domain tolerance up to which :math:`H` was raised (None: fixed :math:`H`).
    branch : Branch
        The continued branch (``method`` ``"harmonic"``): points, special points, end reason.
    amplitudes : ndarray, shape (n_points, H_max + 1)
        Amplitudes of the output's harmonics 0..H at each point (NaN past a point's own H).
    residual : ndarray, shape (n_points,)
        The relative time-domain residual of the reconstructed orbit at each point
        (``HarmonicBalanceProblem.time_residual``).
    harmonics_used : ndarray, shape (n_points,)
        :math:`H` at each point (all ``harmonics`` unless ``adaptive``).
    hill_multipliers : ndarray of complex, shape (n_points, n_states)
        Floquet multipliers by Hill's method.
    monodromy_multipliers : ndarray of complex, shape (n_points, n_states)
        Floquet multipliers of the engine's monodromy of the reconstructed orbit.
    disagreement : ndarray, shape (n_points,)
        Largest distance between matched Hill and monodromy multipliers.
    shooting : Branch or None
        The same branch by shooting, to compare (``compare=True``).
    sweep : SweepResult or None
        A brute-force sweep over the interval (``sweep > 0``).
    elapsed_s : float
        Wall time of the branch and its per-point diagnostics (comparisons not included).
    """

    kind: ClassVar[str] = "harmonic"

    model: str
    param: str
    params: dict
    harmonics: int
    multiple: int
    adaptive: float | None
    branch: Branch
    amplitudes: np.ndarray
    residual: np.ndarray
    harmonics_used: np.ndarray
    hill_multipliers: ComplexArray
    monodromy_multipliers: ComplexArray
    disagreement: np.ndarray
    shooting: Branch | None = None
    sweep: SweepResult | None = None
    elapsed_s: float = 0.0

    @property
    def success(self) -> bool:
        """Whether the branch ended without a failure."""
        return self.branch.success

    @property
    def message(self) -> str:
        """The branch's message."""
        return self.branch.message

    @property
    def options(self) -> dict:
        """The settings written into the file header: harmonics, adaptive, continuation."""
        return {
            "harmonics": self.harmonics,
            "adaptive": self.adaptive,
            "method_options": self.branch.method_options,
            "continuation": self.branch.options,
        }

    def summary(self) -> dict[str, Any]:
        """The CLI's JSON: :meth:`Branch.summary` plus the harmonic balance's fields.

        Returns
        -------
        dict
            ``param``, ``multiple``, ``harmonics`` (:math:`H`), ``adaptive``, ``branch`` (per
            point ``value``, ``x_max``, ``x_min``, ``stable``, ``multipliers`` [re, im], and
            ``amplitudes``, ``residual``, ``harmonics``, ``hill_multipliers``,
            ``monodromy_multipliers``, ``hill_monodromy_disagreement``), ``special_points``
            and ``end_reason``.
        """
        out = self.branch.summary()
        out["harmonics"] = int(self.harmonics)
        out["adaptive"] = self.adaptive
        for i, row in enumerate(out["branch"]):
            H = int(self.harmonics_used[i])
            row.update(
                amplitudes=self.amplitudes[i, : H + 1],
                residual=self.residual[i],
                harmonics=H,
                hill_multipliers=[[m.real, m.imag] for m in self.hill_multipliers[i]],
                monodromy_multipliers=[[m.real, m.imag] for m in self.monodromy_multipliers[i]],
                hill_monodromy_disagreement=self.disagreement[i],
            )
        out["max_residual"] = float(np.max(self.residual)) if self.residual.size else None
        out["max_disagreement"] = (
            float(np.max(self.disagreement)) if self.disagreement.size else None
        )
        return jsonable(out)


def disagreement(a: Sequence[complex], b: Sequence[complex]) -> float:
    """The largest distance between two sets of multipliers matched one to one.

    The pairs are the assignment of least total distance (``scipy.optimize.linear_sum_assignment``,
    the Hungarian method of Kuhn 1955), so the order in which each set was sorted plays no role.

    Parameters
    ----------
    a, b : sequence of complex
        The two sets (the shorter one is matched into the longer).

    Returns
    -------
    float
        :math:`\\max_i |a_i - b_{\\pi(i)}|` (0 for empty sets).
    """
    from scipy.optimize import linear_sum_assignment

    a, b = np.asarray(a, complex).ravel(), np.asarray(b, complex).ravel()
    if a.size == 0 or b.size == 0:
        return 0.0
    cost = np.abs(a[:, None] - b[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


def _method(harmonics, oversampling, adaptive):
    from gearctl.orbits.harmonic import HarmonicBalance

    if isinstance(harmonics, bool) or not isinstance(harmonics, int | np.integer) or harmonics < 1:
        raise InputError(f"harmonics: expected a whole number >= 1, got {harmonics!r}")
    if adaptive is not None:
        if isinstance(adaptive, bool) or not isinstance(adaptive, int | float):
            raise InputError(f"adaptive: expected a positive tolerance or None, got {adaptive!r}")
        if not np.isfinite(adaptive) or adaptive <= 0:
            raise InputError(f"adaptive: expected a positive tolerance, got {adaptive!r}")
    kwargs = {"harmonics": int(harmonics), "adaptive": adaptive}
    if oversampling is not None:
        kwargs["oversampling"] = oversampling
    return HarmonicBalance(**kwargs)


def _point(model, method, multiple, orbit, p, u, tol):
    """The HB problem and its unknowns at one branch point, from the kept orbit (t, x).

    The kept orbit is the series sampled on 4N + 1 points (``HarmonicBalanceProblem.orbit``),
    which hold the AFT grid of N points: its H follows from their number (an adaptive branch
    raises H along the way) and the projection of those samples gives back the coefficients.
    Newton at the point's parameters polishes them when they do not solve the equations."""
    from dataclasses import replace as with_

    from gearctl.orbits import Trajectory
    from gearctl.orbits.newton import AtParameters, NewtonOptions, newton

    N = (len(orbit.t) - 1) // 4
    H = (N // method.oversampling - 1) // 2
    if H >= 1 and method.oversampling * (2 * H + 1) == N and H != method.harmonics:
        method = with_(method, harmonics=H, max_harmonics=max(H, method.max_harmonics))
    disc, w = method.discretise(model, multiple, Trajectory(orbit.t, orbit.x), p, u)
    if np.abs(disc.residual(w, p, u)).max() > 10 * tol:
        res = newton(AtParameters(disc, p, u), w, NewtonOptions(tol=tol, max_iter=8))
        w = res.w if res.success else w
    return disc, w


def diagnostics(disc: Any, w: np.ndarray, p: np.ndarray, u: np.ndarray) -> dict[str, Any]:
    """The accuracy and stability of one HB solution: amplitudes, residual, both multiplier sets.

    Parameters
    ----------
    disc : HarmonicBalanceProblem
        The discretisation that interprets ``w``.
    w : ndarray
        Its unknowns (the Fourier coefficients).
    p : ndarray
        The full parameter vector.
    u : ndarray
        The constant inputs.

    Returns
    -------
    dict
        ``amplitudes`` (ndarray, harmonics 0..H of the output), ``residual`` (float, relative,
        time domain), ``harmonics`` (int, H), ``hill`` and ``monodromy`` (ndarray of complex, in
        gearctl's order of multipliers) and ``disagreement`` (float, :func:`disagreement`).
    """
    amps = np.asarray(disc.amplitudes(w, p), float).ravel()
    hill = np.asarray(disc.hill_multipliers(w, p, u), complex).ravel()
    mono = np.asarray(disc.monodromy_multipliers(w, p, u), complex).ravel()
    return {
        "amplitudes": amps,
        "residual": float(disc.time_residual(w, p, u)),
        "harmonics": int(getattr(disc, "H", amps.size - 1)),
        "hill": hill,
        "monodromy": mono,
        "disagreement": disagreement(hill, mono),
    }


def _ragged(rows, width, dtype=float):
    out = np.full((len(rows), width), np.nan, dtype=dtype)
    for i, r in enumerate(rows):
        out[i, : len(r)] = r
    return out


def harmonic_response(
    model: Any,
    param: str,
    values: Sequence[float],
    params: dict | None = None,
    *,
    harmonics: int = 20,
    multiple: int = 1,
    adaptive: float | None = None,
    oversampling: Any = None,
    options: Any = None,
    compare: bool = False,
    sweep: int = 0,
    progress: Any = None,
) -> HarmonicBranch:
    r"""The frequency response (a branch in ``param``) by harmonic balance, with its accuracy.

    Parameters
    ----------
    model : Model
        The model (a model file or a derived multi-DOF train).
    param : str
        The continued parameter.
    values : (float, float)
        ``(start, stop)``: start at ``start``, follow the branch (through folds) until the
        parameter leaves the interval.
    params : dict, optional
        Values of the other parameters, overriding the model's defaults.
    harmonics : int
        :math:`H`, the harmonics of the response frequency :math:`2\pi/(nT)` kept.
    multiple : int
        :math:`n`: orbits of period :math:`nT` (2, 4, ... for the sub-harmonic branches).
    adaptive : float, optional
        Raise :math:`H` at each point until the time-domain residual is below this.
    oversampling : optional
        The AFT grid's oversampling, passed to ``HarmonicBalance`` (its default otherwise).
    options : ContinuationOptions, optional
        Step control of the continuation (its ``keep_every`` is set to 1: the diagnostics
        need every point's orbit).
    compare : bool
        Also continue the same branch by shooting (``shooting``), to draw beneath.
    sweep : int
        Values of a brute-force sweep over the interval (0: none), both directions.
    progress : callable, optional
        ``progress(done, total)`` in per mille over the whole work: the branch and its
        diagnostics first, then the comparisons (:func:`gearctl.progress.part`).

    Returns
    -------
    HarmonicBranch
        The branch and, per point, ``amplitudes``, ``residual``, both multiplier sets and their
        ``disagreement``.

    Raises
    ------
    InputError
        A bad argument, naming it.
    NumericalError
        When no starting orbit is found.
    """
    from gearctl.bifurcation.options import ContinuationOptions
    from gearctl.bifurcation.palc import continuation
    from gearctl.progress import part

    method = _method(harmonics, oversampling, adaptive)
    opts = options or ContinuationOptions()
    if not isinstance(opts, ContinuationOptions):
        raise InputError("options: expected a ContinuationOptions")
    opts = replace(opts, keep_every=1)
    shares = [3, 1, 1] if compare or sweep else [1, 0, 0]
    total = sum(shares)
    stage = lambda k: part(progress, sum(shares[:k]), shares[k], total)  # noqa: E731
    started = time.perf_counter()
    branch = continuation(
        model,
        param,
        values,
        params,
        method=method,
        multiple=multiple,
        options=opts,
        progress=stage(0),
    )
    u = np.zeros(len(model.inputs))
    kept = {k.index: k for k in branch.orbits}
    rows = []
    base = {k: v for k, v in branch.params.items() if k in model.parameter_names}
    for i, q in enumerate(branch.points):
        p = model.parameter_values({**base, param: q.value})
        disc, w = _point(model, method, branch.multiple, kept[i], p, u, opts.newton.tol)
        rows.append(diagnostics(disc, w, p, u))
    elapsed = time.perf_counter() - started
    shooting = brute = None
    if compare:
        shooting = continuation(
            model,
            param,
            values,
            params,
            multiple=multiple,
            options=replace(opts, keep_every=10),
            progress=stage(1),
        )
    if sweep:
        from gearctl.sweeps import sweep as brute_force

        brute = brute_force(
            model,
            param,
            np.linspace(min(values), max(values), int(sweep)),
            params,
            direction="both",
            transient=200,
            periods=32,
            progress=stage(2),
        )
    width = max((r["amplitudes"].size for r in rows), default=harmonics + 1)
    n_mu = max((r["hill"].size for r in rows), default=len(model.states))
    n_mono = max((r["monodromy"].size for r in rows), default=len(model.states))
    if progress is not None:
        progress(1000 * total, 1000 * total)
    return HarmonicBranch(
        model=model.name,
        param=param,
        params=dict(branch.params),
        harmonics=int(harmonics),
        multiple=int(branch.multiple),
        adaptive=None if adaptive is None else float(adaptive),
        branch=branch,
        amplitudes=_ragged([r["amplitudes"] for r in rows], width),
        residual=np.array([r["residual"] for r in rows], float),
        harmonics_used=np.array([r["harmonics"] for r in rows], float),
        hill_multipliers=_ragged([r["hill"] for r in rows], n_mu, complex),
        monodromy_multipliers=_ragged([r["monodromy"] for r in rows], n_mono, complex),
        disagreement=np.array([r["disagreement"] for r in rows], float),
        shooting=shooting,
        sweep=brute,
        elapsed_s=elapsed,
    )
