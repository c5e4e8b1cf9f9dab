r"""The running catalogue of the attractors a basin run meets, and how a cell is matched to one.

Periodic attractors
    A cell whose samples repeat every :math:`n` periods (:func:`~gearctl.global_dynamics.cells.recurrence`)
    gives a cycle of :math:`n` points :math:`x(kT)`. Two cycles are the same attractor when they
    have the same :math:`n` and their point sets agree up to the cyclic shift of the cycle,

    .. math:: \min_s \max_k \|a_k - b_{(k+s) \bmod n}\|_\infty \le \mathrm{match\_tol}\cdot\max(1, \|a\|_\infty).

    A new cycle is written from its canonical point (the one with the smallest first state,
    so the result does not depend on which cell met it first) and refined by shooting,
    :func:`gearctl.find_orbit` with that point as the guess and ``multiple=n``, into the exact
    orbit with its Floquet multipliers. A cell stops as soon as its sample lies within
    ``match_tol`` of a point of a *stable* catalogued orbit: it is inside that orbit's basin.
    It also stops when it is *captured*: within ``capture_tol`` of the same stable orbit at two
    consecutive tests, the second distance at most :data:`CONTRACTION` times the first -- it is
    inside the orbit's contracting neighbourhood and converging to it as its multipliers say
    (:math:`|\mu|^{k}` over the :math:`k` periods between the tests), so the
    :math:`\log(\mathrm{capture\_tol}/\mathrm{match\_tol}) / \log(1/|\mu|)` periods it
    would take to reach ``match_tol`` are not integrated.

Non-periodic attractors
    A cell not settled after the transient is integrated ``periods`` more periods with the
    tangent (:func:`gearctl.sweeps.lyapunov_spectrum`) and classified by its largest exponent
    (:func:`gearctl.sweeps.classify_response`): chaotic, quasi-periodic, or -- below
    ``-chaos_tol`` -- long-period when its window repeats with a period up to half its length,
    otherwise not settled (label -1). Cells of one kind whose Poincaré clouds overlap (their
    bounding boxes, widened by 10 % of their size) form one attractor.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gearctl.errors import GearctlError

CONTRACTION = 0.5
"""A captured cell's distance to its attractor must shrink at least by this factor between two tests."""


@dataclass
class Entry:
    """One catalogued attractor while the run goes on (plain data, written to the checkpoint).

    Attributes
    ----------
    kind : str
        ``periodic``, ``long-period``, ``quasi-periodic``, ``chaotic`` or ``divergent``.
    period : int or None
        :math:`n` for periodic and long-period entries.
    points : ndarray, shape (k, n_states)
        The cycle's points (periodic, from the refined orbit when refined) or samples of the
        cloud.
    guess : ndarray, shape (n_states,)
        Where the refinement starts: the canonical cycle point, or the start of the
        :math:`nT` orbit shot from it when that orbit has a smaller period (:func:`refine`).
    stable : bool or None
        Whether the refined orbit is stable (None: not refined, or non-periodic).
    lyapunov : float or None
        The largest Lyapunov exponent (non-periodic).
    box : ndarray, shape (2, n_states) or None
        Bounding box of a cloud (non-periodic).
    message : str
        ``"ok"`` or why the refinement failed.
    orbit : PeriodicOrbit or None
        The refined orbit (not written; found again from ``guess`` on resume).
    """

    kind: str
    period: int | None
    points: np.ndarray
    guess: np.ndarray
    stable: bool | None = None
    lyapunov: float | None = None
    box: np.ndarray | None = None
    message: str = "ok"
    orbit: object = field(default=None, repr=False)

    def record(self) -> dict:
        """The entry as JSON values (without the orbit).

        Returns
        -------
        dict
            Its fields.
        """
        return {
            "kind": self.kind,
            "period": self.period,
            "points": np.asarray(self.points, float).tolist(),
            "guess": np.asarray(self.guess, float).tolist(),
            "stable": self.stable,
            "lyapunov": self.lyapunov,
            "box": None if self.box is None else np.asarray(self.box, float).tolist(),
            "message": self.message,
        }

    @classmethod
    def from_record(cls, r: dict) -> Entry:
        """The entry :meth:`record` wrote.

        Parameters
        ----------
        r : dict
            The record.

        Returns
        -------
        Entry
            The entry, without its orbit.
        """
        box = None if r["box"] is None else np.asarray(r["box"], float)
        points = np.asarray(r["points"], float)
        return cls(
            kind=str(r["kind"]),
            period=None if r["period"] is None else int(r["period"]),
            points=points.reshape(-1, len(r["guess"])),
            guess=np.asarray(r["guess"], float),
            stable=r["stable"],
            lyapunov=r["lyapunov"],
            box=box,
            message=str(r["message"]),
        )


def canonical(cycle: np.ndarray) -> np.ndarray:
    """The cycle shifted to start at its point with the smallest first state (then second ...).

    Parameters
    ----------
    cycle : ndarray, shape (n, n_states)
        Consecutive points :math:`x(kT)` of a period-:math:`n` cycle.

    Returns
    -------
    ndarray, shape (n, n_states)
        The same cycle, rolled.
    """
    start = int(np.lexsort(cycle.T[::-1])[0])
    return np.roll(cycle, -start, axis=0)


def same_cycle(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Whether two cycles of equal length are one up to the cyclic shift (module notes).

    Parameters
    ----------
    a, b : ndarray, shape (n, n_states)
        The cycles.
    tol : float
        The relative tolerance ``match_tol``.

    Returns
    -------
    bool
        True when some shift of ``b`` lies within the tolerance of ``a``.
    """
    if a.shape != b.shape:
        return False
    bound = tol * max(1.0, float(np.abs(a).max()))
    return any(np.abs(a - np.roll(b, s, axis=0)).max() <= bound for s in range(len(a)))


class Catalogue:
    """The attractors met so far, in the order met, with the refinement by shooting.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        The full parameter set (by name).
    u : ndarray
        The constant inputs.
    match_tol : float
        Relative tolerance of a match (module notes).
    """

    def __init__(self, model, params: dict, u: np.ndarray, match_tol: float):
        self.model, self.params, self.u, self.match_tol = model, params, u, match_tol
        self.entries: list[Entry] = []
        self.touched: set[int] = set()  # entries added or grown since the last checkpoint line
        self._stable_points = np.zeros((0, len(model.states)))
        self._stable_owner = np.zeros(0, int)

    def _index(self) -> None:
        """Rebuild the table of stable periodic points that cells are matched against."""
        pts, owner = [], []
        for i, e in enumerate(self.entries):
            if e.kind == "periodic" and e.stable:
                pts.append(e.points)
                owner += [i] * len(e.points)
        n = len(self.model.states)
        self._stable_points = np.vstack(pts) if pts else np.zeros((0, n))
        self._stable_owner = np.asarray(owner, int)

    def add(self, entry: Entry) -> int:
        """Append an entry as it is (from a checkpoint); its index.

        Parameters
        ----------
        entry : Entry
            The entry.

        Returns
        -------
        int
            Its index in :attr:`entries`.
        """
        self.entries.append(entry)
        self.touched.add(len(self.entries) - 1)
        self._index()
        return len(self.entries) - 1

    def put(self, index: int, entry: Entry) -> None:
        """Set entry ``index`` (replace it, or append it when it is the next), from a checkpoint.

        Parameters
        ----------
        index : int
            Its index.
        entry : Entry
            The entry.
        """
        if index == len(self.entries):
            self.entries.append(entry)
        else:
            self.entries[index] = entry
        self._index()

    def nearest(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""The stable periodic attractor nearest each state, and the relative distance to it.

        Parameters
        ----------
        X : ndarray, shape (cells, n_states)
            States at :math:`t = 0 \bmod T`.

        Returns
        -------
        owner : ndarray of int, shape (cells,)
            Entry index of the nearest point of a stable catalogued orbit (-1: none known).
        distance : ndarray, shape (cells,)
            :math:`\|x - a\|_\infty / \max(1, \|a\|_\infty)` to that point :math:`a`
            (infinite where none is known).
        """
        if not len(self._stable_points) or not len(X):
            return np.full(len(X), -1, int), np.full(len(X), np.inf)
        d = np.abs(X[:, None, :] - self._stable_points[None, :, :]).max(axis=2)
        near = d.argmin(axis=1)
        scale = np.maximum(1.0, np.abs(self._stable_points[near]).max(axis=1))
        return self._stable_owner[near], d[np.arange(len(X)), near] / scale

    def match(self, X: np.ndarray) -> np.ndarray:
        """The stable periodic attractor each state lies on, to ``match_tol``.

        Parameters
        ----------
        X : ndarray, shape (cells, n_states)
            States at :math:`t = 0 \\bmod T`.

        Returns
        -------
        ndarray of int, shape (cells,)
            Entry index, -1 where none is that close.
        """
        owner, distance = self.nearest(X)
        return np.where(distance <= self.match_tol, owner, -1)

    def cycle(self, cycle: np.ndarray) -> int:
        """The entry of a periodic cycle met by a cell: a catalogued one, or a new one refined by shooting.

        Parameters
        ----------
        cycle : ndarray, shape (n, n_states)
            Its consecutive points :math:`x(kT)`.

        Returns
        -------
        int
            The entry's index.
        """
        cycle = canonical(np.asarray(cycle, float))
        for i, e in enumerate(self.entries):
            if e.kind == "periodic" and same_cycle(e.points, cycle, self.match_tol):
                return i
        entry = Entry("periodic", len(cycle), cycle, cycle[0].copy())
        refine(self.model, self.params, self.u, entry, self.match_tol)
        # a refined orbit that lands on a catalogued one (a cycle met a little off): that one
        for i, e in enumerate(self.entries):
            if e.kind == "periodic" and same_cycle(e.points, entry.points, self.match_tol):
                return i
        return self.add(entry)

    def cloud(
        self, kind: str, samples: np.ndarray, lyapunov: float, period: int | None = None
    ) -> int:
        """The entry of a non-periodic response: an overlapping one of the same kind, or a new one.

        Parameters
        ----------
        kind : str
            ``long-period``, ``quasi-periodic`` or ``chaotic``.
        samples : ndarray, shape (k, n_states)
            The cell's Poincaré points.
        lyapunov : float
            Its largest exponent.
        period : int, optional
            The long period found.

        Returns
        -------
        int
            The entry's index.
        """
        box = np.array([samples.min(axis=0), samples.max(axis=0)])
        for i, e in enumerate(self.entries):
            if e.kind == kind and e.period == period and _overlap(e.box, box):
                e.box = np.array([np.minimum(e.box[0], box[0]), np.maximum(e.box[1], box[1])])
                if len(e.points) < 2048:
                    e.points = np.vstack([e.points, samples[:64]])
                self.touched.add(i)
                return i
        entry = Entry(kind, period, samples[:256].copy(), samples[0].copy(), None, lyapunov, box)
        return self.add(entry)

    def divergent(self) -> int:
        """The one entry of the divergent cells.

        Returns
        -------
        int
            Its index (created when first needed).
        """
        for i, e in enumerate(self.entries):
            if e.kind == "divergent":
                return i
        n = len(self.model.states)
        return self.add(Entry("divergent", None, np.zeros((0, n)), np.full(n, np.nan)))


def _overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two bounding boxes (2, n) overlap after widening each by 10 % of its size."""
    wa, wb = 0.1 * (a[1] - a[0]), 0.1 * (b[1] - b[0])
    return bool(np.all(a[0] - wa <= b[1] + wb) and np.all(b[0] - wb <= a[1] + wa))


def refine(model, params: dict, u: np.ndarray, entry: Entry, match_tol: float) -> None:
    """Refine a periodic entry by shooting from its ``guess`` (in place).

    Sets ``orbit``, ``stable`` and ``points`` (the orbit's states at :math:`kT`,
    :math:`k = 0, \\dots, n-1`). A cycle of :math:`n` points on an orbit of a smaller period
    :math:`m` (a cell still converging to a period-:math:`m` orbit, whose samples repeat every
    :math:`n` periods within the recurrence's tolerance sooner than every :math:`m`) becomes
    that orbit: ``period`` :math:`m`, shot again with ``multiple=m`` from the :math:`nT`
    orbit's start, which becomes ``guess`` (so a resumed run shoots the same). A failed Newton
    solve, or an orbit away from the cell's cycle, leaves the cycle with ``orbit=None`` and the
    reason in ``message``.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        The full parameter set.
    u : ndarray
        The constant inputs.
    entry : Entry
        A periodic entry.
    match_tol : float
        Tolerance of the check that the orbit is the cycle's.
    """
    from gearctl.orbits import find_orbit

    n = int(entry.period)
    guess = entry.guess
    while True:
        try:
            orbit = find_orbit(model, params, guess=guess, multiple=n, u=u, throw=False)
        except GearctlError as exc:
            entry.message = f"refinement by shooting failed: {exc}"
            return
        if not orbit.success:
            entry.message = f"refinement by shooting failed: {orbit.message}"
            return
        m = orbit.minimal_multiple
        if m in (None, n):
            break
        if n % m:
            entry.message = f"shooting found an orbit of period {m}T instead"
            return
        n, guess = m, orbit.state0
    T = orbit.period / n
    k = np.searchsorted(orbit.t, T * np.arange(n) - 1e-9 * T)
    points = orbit.x[:, k].T
    cycle = np.asarray(entry.points, float)
    if not same_cycle(cycle, np.tile(points, (len(cycle) // n, 1)), 100 * match_tol):
        entry.message = "shooting converged to an orbit away from the cells' cycle"
        return
    entry.period, entry.guess = n, np.asarray(guess, float).copy()
    entry.points, entry.orbit, entry.stable = points, orbit, bool(orbit.stable)
