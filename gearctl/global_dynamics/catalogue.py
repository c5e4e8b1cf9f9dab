r"""The attractor catalogue at one operating point: :func:`attractors`, and the ordering and
labelling shared with :func:`~gearctl.global_dynamics.basins`.

:func:`attractors` is the cheap form of a basin computation: a few initial states instead of
a grid (by default the zero state and quasi-random states of a Halton sequence in a box,
Halton 1960), settled by :func:`~gearctl.global_dynamics.settle.settle`, each periodic
attractor refined by shooting into its exact orbit and multipliers; ``fraction`` is then the
fraction of the starts, a rough measure of the basins' sizes.

Order and labels
    Periodic attractors first -- stable before unstable, by period, then by ``state0``
    (lexicographic) -- labelled ``P<n>-a``, ``P<n>-b``, ... per period; then long-period
    (``L-a``, ...), quasi-periodic (``Q-a``, ...), chaotic (``C-a``, ...) and ``divergent``.
    The order depends on the attractors only, not on which cell met one first.
"""

from __future__ import annotations

import string

import numpy as np

from gearctl import limits
from gearctl._validate import whole
from gearctl.errors import InputError
from gearctl.global_dynamics.identify import Catalogue, Entry
from gearctl.global_dynamics.results import Attractor

_ORDER = {"periodic": 0, "long-period": 1, "quasi-periodic": 2, "chaotic": 3, "divergent": 4}
_PREFIX = {"long-period": "L", "quasi-periodic": "Q", "chaotic": "C"}


def _letters(i: int) -> str:
    """a, b, ..., z, aa, ab, ..."""
    s = ""
    i += 1
    while i:
        i, r = divmod(i - 1, 26)
        s = string.ascii_lowercase[r] + s
    return s


def _key(e: Entry) -> tuple:
    """Sort key of an entry (module notes)."""
    first = e.points[0] if len(e.points) else e.guess
    where = tuple(np.round(np.nan_to_num(np.asarray(first, float)), 6))
    return (_ORDER[e.kind], e.stable is False, e.period or 0, where)


def order(cat: Catalogue, labels: np.ndarray) -> tuple[tuple[Attractor, ...], np.ndarray]:
    """The catalogue's entries as :class:`Attractor` objects in the documented order, and the
    labels renumbered to match (entries no cell settled on are dropped).

    Parameters
    ----------
    cat : Catalogue
        The catalogue of the run.
    labels : ndarray of int
        Catalogue indices per cell, -1 not settled.

    Returns
    -------
    attractors : tuple of Attractor
        Ordered and labelled, with fractions of ``labels.size``.
    labels : ndarray of int
        The same shape, indices into ``attractors``.
    """
    flat = np.asarray(labels, int).ravel()
    counts = np.bincount(flat[flat >= 0], minlength=len(cat.entries))
    used = [i for i in range(len(cat.entries)) if counts[i]]
    used.sort(key=lambda i: _key(cat.entries[i]))
    new = np.full(len(cat.entries) + 1, -1, int)
    out, seen = [], {}
    for rank, i in enumerate(used):
        e = cat.entries[i]
        new[i] = rank
        group = (e.kind, e.period) if e.kind == "periodic" else e.kind
        seen[group] = seen.get(group, -1) + 1
        out.append(_attractor(cat, e, group, seen[group], counts[i], flat.size))
    return tuple(out), new[np.asarray(labels, int)]


def _attractor(cat, e: Entry, group, index: int, count: int, total: int) -> Attractor:
    """The :class:`Attractor` of one entry."""
    if e.kind == "divergent":
        label = "divergent"
    elif e.kind == "periodic":
        label = f"P{e.period}-{_letters(index)}"
    else:
        label = f"{_PREFIX[e.kind]}-{_letters(index)}"
    orbit = e.orbit
    if e.kind == "periodic" and orbit is None and e.message == "ok":
        from gearctl.global_dynamics.identify import refine

        refine(cat.model, cat.params, cat.u, e, cat.match_tol)  # read back from a checkpoint
        orbit = e.orbit
    mu = None if orbit is None else np.asarray(orbit.multipliers, complex)
    lam = e.lyapunov
    if orbit is not None:
        lam = float(np.log(np.abs(mu).max()) / orbit.period) if len(mu) else None
    state0 = orbit.state0 if orbit is not None else (e.points[0] if len(e.points) else e.guess)
    return Attractor(
        label=label,
        kind=e.kind,
        period=e.period,
        state0=np.asarray(state0, float).copy(),
        multipliers=mu,
        fraction=count / total if total else 0.0,
        samples=np.asarray(e.points, float).T.copy(),
        lyapunov=lam,
        stable=e.stable if e.kind == "periodic" else None,
        cells=int(count),
        orbit=orbit,
        message=e.message,
    )


def halton(count: int, dim: int) -> np.ndarray:
    """The first ``count`` points of the Halton sequence in :math:`[0, 1)^d` (Halton 1960).

    Parameters
    ----------
    count : int
        Number of points.
    dim : int
        Dimension (the first ``dim`` primes are the bases).

    Returns
    -------
    ndarray, shape (count, dim)
        Point :math:`i` has coordinate :math:`j` the radical inverse of :math:`i + 1` in base
        :math:`p_j`.
    """
    primes, c = [], 2
    while len(primes) < dim:
        if all(c % q for q in primes):
            primes.append(c)
        c += 1
    out = np.zeros((count, dim))
    for j, b in enumerate(primes):
        for i in range(count):
            f, r, k = 1.0, 0.0, i + 1
            while k:
                f /= b
                r += f * (k % b)
                k //= b
            out[i, j] = r
    return out


def attractors(
    model,
    params: dict | None = None,
    starts=None,
    *,
    box=None,
    u=None,
    transient: int = 200,
    periods: int = 64,
    steps_per_period: int | None = None,
    max_period: int = 32,
    period_tol: float = 1e-6,
    match_tol: float = 1e-5,
    capture_tol: float = 1e-2,
    chaos_tol: float = 2e-3,
    workers: int = 1,
    scheduler=None,
) -> tuple[Attractor, ...]:
    r"""The coexisting attractors at one parameter point, from a few initial states.

    Parameters
    ----------
    model : Model
        The model.
    params : dict, optional
        Parameter values overriding the model's defaults.
    starts : None, int or array_like (k, n_states)
        The initial states at :math:`t = 0`: ``None`` the zero state and 31 Halton points in
        ``box``; an int :math:`k`: the zero state and :math:`k - 1` Halton points; an array:
        those states.
    box : array_like (n_states, 2), optional
        ``[[lo, hi], ...]`` per state for the Halton points (default :math:`[-2, 2]` each:
        twice the gap of the nondimensional gear models).
    u : sequence, optional
        Constant inputs (default zero).
    transient : int
        Most periods a start may take to settle on a periodic attractor.
    periods : int
        Periods of the Lyapunov window of the starts not settled by then.
    steps_per_period : int, optional
        RK4 steps per excitation period of the starts (default 144, the sweeps' default); the
        refinement always uses :func:`gearctl.find_orbit`'s shooting (256 steps).
    max_period : int
        Largest period recognised by recurrence.
    period_tol : float
        Relative tolerance of the recurrence (:func:`gearctl.sweeps.detect_period`).
    match_tol : float
        Relative tolerance of a match with a catalogued attractor.
    capture_tol : float
        Relative distance within which a cell converging to a stable catalogued attractor is
        captured by it (:mod:`~gearctl.global_dynamics.identify`: at two consecutive tests,
        the distance shrinking by half).
    chaos_tol : float
        Threshold on the largest exponent (:func:`gearctl.sweeps.classify_response`).
    workers : int
        Local threads.
    scheduler : str or distributed.Client, optional
        Run the integration on a dask cluster.

    Returns
    -------
    tuple of Attractor
        In the order of the module notes, ``fraction`` over the starts; the starts that
        settled on nothing are in no attractor (the fractions then sum to less than 1).

    Raises
    ------
    InputError
        Bad arguments or work beyond a limit of :mod:`gearctl.limits`.
    """
    from gearctl.global_dynamics.basins import _Setup

    n = len(model.states)
    if starts is None or isinstance(starts, int | np.integer):
        k = 32 if starts is None else whole("starts", starts, 1)
        limits.check("basin_cells", "starts", k)
        lo_hi = np.tile([-2.0, 2.0], (n, 1)) if box is None else np.asarray(box, float)
        if lo_hi.shape != (n, 2) or not np.isfinite(lo_hi).all():
            raise InputError(f"box: expected {n} pairs [lo, hi] (one per state), got {box!r}")
        X0 = np.vstack([np.zeros(n), lo_hi[:, 0] + halton(k - 1, n) * np.ptp(lo_hi, axis=1)])
    else:
        X0 = np.asarray(starts, float)
        if X0.ndim == 1:
            X0 = X0[None]
        if X0.ndim != 2 or X0.shape[1] != n or not len(X0) or not np.isfinite(X0).all():
            raise InputError(f"starts: expected rows of {n} finite numbers, got shape {X0.shape}")
        limits.check("basin_cells", "starts", len(X0))
    setup = _Setup.build(
        model, params, u, transient, periods, steps_per_period, max_period, period_tol,
        match_tol, capture_tol, chaos_tol,
    )  # fmt: skip
    from gearctl.sweeps.executor import make_executor

    with make_executor(model, setup.steps, whole("workers", workers, 1), scheduler) as ex:
        labels, _ = setup.settle(ex, X0)
    found, _ = order(setup.catalogue, labels)
    return found
