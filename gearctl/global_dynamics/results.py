r"""The results of :func:`~gearctl.global_dynamics.basins` and
:func:`~gearctl.global_dynamics.attractors`: :class:`Attractor` and :class:`BasinResult`.

An attractor is described at the stroboscopic section :math:`t = 0 \bmod T` (:math:`T` the
excitation period): ``state0`` is one of its points there, ``samples`` its Poincaré points.
A periodic attractor of period :math:`nT` carries the exact orbit found by shooting
(:func:`gearctl.find_orbit`) and its Floquet multipliers; a non-periodic one its largest
Lyapunov exponent. Divergent cells form one entry of kind ``"divergent"``; cells that settled
on nothing within the periods allowed (a transient longer than the run, or an engine failure)
have the label :math:`-1` and no entry.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np

from gearctl.io import jsonable
from gearctl.results import ComplexArray, Result, encode

ATTRACTOR_KINDS = ("periodic", "long-period", "quasi-periodic", "chaotic", "divergent")
"""The values of :attr:`Attractor.kind`; a cell on none of them is labelled -1 (not settled)."""


@dataclass(frozen=True)
class Attractor:
    """One response that cells (initial states) settle on.

    Attributes
    ----------
    label : str
        ``"P<n>-a"``, ``"P<n>-b"``, ... for periodic responses of period :math:`nT` (stable
        ones first), ``"L-a"``, ``"Q-a"``, ``"C-a"`` for long-period, quasi-periodic and
        chaotic ones, ``"divergent"``.
    kind : str
        One of :data:`ATTRACTOR_KINDS`.
    period : int or None
        :math:`n`, in excitation periods (periodic and long-period), else ``None``.
    state0 : ndarray, shape (n_states,)
        A point of the attractor at :math:`t = 0 \\bmod T` (the orbit's :math:`x(0)` when
        periodic; NaN for ``divergent``).
    multipliers : ComplexArray or None
        The Floquet multipliers of the :math:`nT` orbit (periodic only).
    fraction : float
        Fraction of the cells (or starts) that settle on it.
    samples : ndarray, shape (n_states, k)
        Its Poincaré points: the :math:`n` points of the cycle starting at ``state0``, or
        samples of the cells' stroboscopic points for a non-periodic attractor.
    lyapunov : float or None
        Largest Lyapunov exponent (non-periodic kinds; for periodic ones
        :math:`\\ln|\\mu_1| / (nT)` from the multipliers).
    stable : bool or None
        Whether the orbit is asymptotically stable (periodic only): a cell that starts exactly
        on a saddle (measure zero) stays on it, and the saddle is listed, unstable.
    cells : int
        Number of cells (or starts) on it.
    orbit : PeriodicOrbit or None
        The shooting orbit (periodic only; ``None`` when the refinement failed); not written
        to files.
    message : str
        ``"ok"``, or why the refinement by shooting failed.
    """

    label: str
    kind: str
    period: int | None
    state0: np.ndarray
    multipliers: ComplexArray | None
    fraction: float
    samples: np.ndarray
    lyapunov: float | None = None
    stable: bool | None = None
    cells: int = 0
    orbit: Any = field(default=None, repr=False, compare=False)
    message: str = "ok"

    def summary(self) -> dict[str, Any]:
        """The JSON fields of one attractor (``gearctl basins --json``).

        Returns
        -------
        dict
            ``label``, ``kind``, ``period``, ``state0``, ``multipliers`` (``[[re, im], ...]``
            or ``None``), ``fraction``, ``cells``, ``stable``, ``lyapunov``.
        """
        mu = None if self.multipliers is None else [[m.real, m.imag] for m in self.multipliers]
        return jsonable(
            {
                "label": self.label,
                "kind": self.kind,
                "period": self.period,
                "state0": np.asarray(self.state0, float),
                "multipliers": mu,
                "fraction": self.fraction,
                "cells": self.cells,
                "stable": self.stable,
                "lyapunov": self.lyapunov,
            }
        )

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON values, without ``orbit``.

        Returns
        -------
        dict
            What a basin file holds per attractor.
        """
        out = {f.name: encode(getattr(self, f.name)) for f in fields(self) if f.name != "orbit"}
        return jsonable(out)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Attractor:
        """Rebuild an attractor from :meth:`to_dict` output (without its orbit).

        Parameters
        ----------
        data : dict
            One attractor of a basin file.

        Returns
        -------
        Attractor
            The attractor.
        """
        mu = data.get("multipliers")
        mu = None if mu is None else np.array([complex(a, b) for a, b in mu])
        fill = {k: data[k] for k in ("lyapunov", "stable", "cells", "message") if k in data}
        return cls(
            label=data["label"],
            kind=data["kind"],
            period=data["period"],
            state0=np.array(data["state0"], dtype=float),
            multipliers=mu,
            fraction=float(data["fraction"]),
            samples=np.array(data["samples"], dtype=float),
            **fill,
        )


@dataclass(frozen=True)
class BasinResult(Result):
    """The basins of attraction over a grid of initial states (result of :func:`basins`).

    Attributes
    ----------
    model : str
        Name of the model.
    params : dict
        The full parameter set.
    grid : tuple
        ``((name1, values1), (name2, values2))``: the two state names and their values.
    x0 : ndarray, shape (n_states,)
        The state the cells share outside the two grid states (the grid states' entries are
        the cells' own).
    options : dict
        The settings that define the numbers (transient, periods, steps, tolerances, ...).
    attractors : tuple of Attractor
        The attractors found, periodic first (stable before unstable, by period and
        ``state0``), then long-period, quasi-periodic, chaotic, divergent.
    labels : ndarray of int, shape (len(values2), len(values1))
        Rows over the second grid state, columns over the first: the index of each cell's
        attractor in ``attractors``, -1 for a cell that settled on nothing.
    periods_run : ndarray of int, shape like ``labels``
        Excitation periods each cell was integrated before it was decided.
    elapsed_s : float
        Wall time (the model's compilation not counted).
    computed : int
        Cells integrated by this call.
    reused : int
        Cells read back from the checkpoint.
    states : tuple of str
        Names of the states.
    success : bool
        ``False`` when some cells settled on nothing.
    message : str
        ``"ok"`` or what is incomplete.
    """

    kind: ClassVar[str] = "basins"

    model: str
    params: dict
    grid: tuple
    x0: np.ndarray
    options: dict
    attractors: tuple
    labels: np.ndarray
    periods_run: np.ndarray
    elapsed_s: float
    computed: int
    reused: int
    states: tuple[str, ...] = ()
    success: bool = True
    message: str = "ok"

    @property
    def unsettled_fraction(self) -> float:
        """Fraction of the cells labelled -1 (settled on nothing)."""
        return float(np.mean(self.labels < 0)) if self.labels.size else 0.0

    def summary(self) -> dict[str, Any]:
        """The JSON object of ``gearctl basins --json``.

        Returns
        -------
        dict
            ``grid`` (``[{"name": ..., "values": [...]}, ...]``), ``attractors`` (each
            :meth:`Attractor.summary`), ``labels`` (list of rows), ``elapsed_s``, and
            ``model``, ``params``, ``x0``, ``options``, ``unsettled_fraction``,
            ``computed``, ``reused``, ``success``, ``message``.
        """
        return jsonable(
            {
                "model": self.model,
                "params": self.params,
                "grid": [{"name": n, "values": np.asarray(v, float)} for n, v in self.grid],
                "x0": self.x0,
                "options": self.options,
                "attractors": [a.summary() for a in self.attractors],
                "labels": np.asarray(self.labels, int),
                "unsettled_fraction": self.unsettled_fraction,
                "elapsed_s": self.elapsed_s,
                "computed": self.computed,
                "reused": self.reused,
                "success": self.success,
                "message": self.message,
            }
        )

    def to_dict(self) -> dict[str, Any]:
        """The fields as JSON values (the grid as ``[[name, values], ...]``, each attractor
        by :meth:`Attractor.to_dict`).

        Returns
        -------
        dict
            What :meth:`save` writes under ``data``.
        """
        out = super().to_dict()
        out["attractors"] = [a.to_dict() for a in self.attractors]
        out["grid"] = [[n, np.asarray(v, float).tolist()] for n, v in self.grid]
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> BasinResult:
        """Rebuild a basin result from :meth:`to_dict` output.

        Parameters
        ----------
        data : dict
            The ``data`` member of a basin file.

        Returns
        -------
        BasinResult
            The result (attractors without their ``orbit``).
        """
        res = super().from_dict({**data, "attractors": []})
        found = tuple(Attractor.from_dict(a) for a in data["attractors"])
        object.__setattr__(res, "attractors", found)
        grid = tuple((str(n), np.asarray(v, float)) for n, v in data["grid"])
        object.__setattr__(res, "grid", grid)
        object.__setattr__(res, "labels", np.asarray(data["labels"], int))
        object.__setattr__(res, "periods_run", np.asarray(data["periods_run"], int))
        return res
