"""What a sweep computes and in which order: :class:`SweepPlan`.

A *chain* is one sequence of values from one initial state: ``"up"`` (the values in the
order given), ``"down"`` (reversed) or, with ``start="fresh"``, ``"fresh"`` (every value
from the initial state itself, so one chain serves both directions). With
``start="carry"`` a value starts from the final state of the previous value of its chain
(hysteresis and jumps), or from the initial state again after a failed value; so a round
holds the next unfinished value of every chain. With ``start="fresh"`` the values are
independent and a round is any batch of them.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from gearctl.errors import InputError
from gearctl.sweeps.noise import clip_to_range, noise_table, perturbed_parameters, value_generator
from gearctl.sweeps.options import SweepOptions
from gearctl.sweeps.points import SweepPoint


def model_digest(model) -> str:
    """A hash of what defines a model's numbers, for the checkpoint of a sweep.

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    str
        SHA-256 (hex) of its symbolic field (smooth and mode-frozen), output, period,
        switching functions and jumps, its states, inputs and parameter table (names,
        defaults, ranges) and its backlash mode and sharpness: editing the model file's
        equations or defaults changes it.
    """
    table = [(q.name, q.default, q.min, q.max, q.strict_min) for q in model.parameters]
    text = "\n".join(
        [
            model.expression_text(),
            repr(list(model.state_names)),
            repr([getattr(u, "name", u) for u in model.inputs]),
            repr(table),
            repr((model.backlash, model.sharpness)),
        ]
    )
    return hashlib.sha256(text.encode()).hexdigest()


Column = tuple[str, int, int, np.ndarray]
"""One unit of work: ``(chain, start, index, initial state)``."""


@dataclass(frozen=True)
class SweepPlan:
    """The values, chains and parameter columns of a sweep.

    Parameters
    ----------
    model : Model
        The swept model.
    param : str
        The swept parameter.
    values : ndarray
        Its values, in the order given.
    base : ndarray, shape (n_params,)
        The parameter vector with the overrides (the swept entry is replaced per value).
    x0 : ndarray, shape (n_starts, n_states)
        The initial states.
    options : SweepOptions
        The validated settings.
    noise : dict
        ``{name: (sigma, bound)}`` of the perturbed parameters.
    rows : tuple of (str, ndarray), optional
        A second parameter held fixed per initial state: the chains of initial state ``s``
        run at ``rows[1][s]`` (the rows of a two-parameter map,
        :func:`gearctl.global_dynamics.parameter_map`); ``None`` for a one-parameter sweep.
    """

    model: object
    param: str
    values: np.ndarray
    base: np.ndarray
    x0: np.ndarray
    options: SweepOptions
    noise: dict
    rows: tuple[str, np.ndarray] | None = None

    @classmethod
    def build(
        cls, model, param: str, values, params, x0, options: dict, stochastic, rows=None
    ) -> SweepPlan:
        """Check the arguments of :func:`~gearctl.sweeps.sweep` and build its plan.

        Parameters
        ----------
        model : Model
            The swept model.
        param : str
            The swept parameter.
        values : sequence of float
            Its values.
        params : dict or None
            Overrides of the other parameters.
        x0 : sequence or 2-D sequence or None
            One initial state or several (rows); ``None`` for the zero state.
        options : dict
            Keyword arguments of :class:`SweepOptions` except ``stochastic``.
        stochastic : dict or "model" or None
            The perturbations (see :func:`~gearctl.sweeps.noise.noise_table`).
        rows : tuple of (str, sequence of float), optional
            A second parameter and its values, one row of chains per value, every row from
            the one initial state ``x0``.

        Returns
        -------
        SweepPlan
            The plan.

        Raises
        ------
        InputError
            Unknown parameter, values out of range, bad options, a second parameter equal to
            the first or with several initial states.
        """
        model.parameter(param)
        if rows is not None:
            rows = cls._rows(model, param, rows, x0)
        vals = cls._values(model, param, values, "values", "no values to sweep")
        table = noise_table(model, stochastic)
        opts = SweepOptions(stochastic={k: list(v) for k, v in table.items()}, **options)
        base = model.parameter_values({k: v for k, v in (params or {}).items() if k != param})
        x0s = np.atleast_2d(np.asarray([0.0] * len(model.states) if x0 is None else x0, float))
        x0s = np.array([model.state_vector(row) for row in x0s])
        if rows is not None:
            x0s = np.repeat(x0s, len(rows[1]), axis=0)
        return cls(model, param, vals, base, x0s, opts, table, rows)

    @staticmethod
    def _values(model, name: str, values, arg: str, empty: str) -> np.ndarray:
        """The values of parameter ``name`` (argument ``arg``) as floats, each in its range."""
        try:
            vals = np.asarray(values, dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError(f"{arg}: expected numbers, got {values!r}") from None
        if vals.size == 0:
            raise InputError(f"{arg}: {empty}")
        for v in vals:
            model.parameter(name).check(v)
        return vals

    @staticmethod
    def _rows(model, param: str, rows, x0) -> tuple[str, np.ndarray]:
        """The checked second parameter and its values."""
        name, values2 = rows
        model.parameter(name)
        if name == param:
            raise InputError(f"param2: {name!r} is the first parameter too; give another one")
        vals = SweepPlan._values(
            model, name, values2, "values2", "no values of the second parameter"
        )
        if x0 is not None and np.ndim(x0) > 1 and len(x0) > 1:
            raise InputError("x0: a two-parameter map starts from one initial state")
        return name, vals

    @property
    def directions(self) -> list[str]:
        """The directions of the result's points."""
        d = self.options.direction
        return ["up", "down"] if d == "both" else [d]

    @property
    def chains(self) -> list[tuple[str, int]]:
        """``(chain, start)`` of every chain, by initial state."""
        names = self.directions if self.options.start == "carry" else ["fresh"]
        return [(c, s) for s in range(len(self.x0)) for c in names]

    def order(self, chain: str) -> list[int]:
        """The value indices of a chain (or direction), in sweep order.

        Parameters
        ----------
        chain : str
            ``"up"``, ``"down"`` or ``"fresh"``.

        Returns
        -------
        list of int
            Reversed for ``"down"``.
        """
        idx = list(range(len(self.values)))
        return idx[::-1] if chain == "down" else idx

    def fingerprint(self) -> dict:
        """Everything that defines the numbers (the checkpoint's header).

        Returns
        -------
        dict
            Model name and content (:func:`model_digest`), gearctl version, parameter,
            values, full parameter set, initial states, options (with the perturbation table
            and seed), and the second parameter and its values of a map.
        """
        from gearctl import __version__

        return {
            "model": self.model.name,
            "model_hash": model_digest(self.model),
            "version": __version__,
            "param": self.param,
            "values": self.values.tolist(),
            "params": self.model.parameter_dict(self.base),
            "x0": self.x0.tolist(),
            "options": self.options.as_dict(),
            **({"param2": self.rows[0], "values2": self.rows[1].tolist()} if self.rows else {}),
        }

    def pending(self, done: dict) -> list[tuple[str, int, int]]:
        """The ``(chain, start, index)`` not yet in ``done``, in sweep order.

        Parameters
        ----------
        done : dict
            Finished points by ``(chain, start, index)``.

        Returns
        -------
        list of tuple
            The work left.
        """
        return [(c, s, i) for c, s in self.chains for i in self.order(c) if (c, s, i) not in done]

    def rounds(self, done: dict, batch: int) -> Iterator[list[Column]]:
        """The rounds of columns left, each computed before the next is formed.

        Parameters
        ----------
        done : dict
            Finished points by ``(chain, start, index)``; the caller adds each round's
            points before asking for the next (a carried state comes from there).
        batch : int
            Columns per round of a fresh-start sweep.

        Yields
        ------
        list of Column
            ``(chain, start, index, initial state)`` per column.
        """
        if self.options.start == "fresh":
            left = self.pending(done)
            for j in range(0, len(left), batch):
                yield [(c, s, i, self.x0[s]) for c, s, i in left[j : j + batch]]
            return
        orders = {(c, s): self.order(c) for c, s in self.chains}
        at = dict.fromkeys(orders, 0)  # each chain's position: the values before it are done
        while True:
            columns = []
            for (c, s), seq in orders.items():
                while at[c, s] < len(seq) and (c, s, seq[at[c, s]]) in done:
                    at[c, s] += 1
                k = at[c, s]
                if k < len(seq):
                    prev: SweepPoint | None = done.get((c, s, seq[k - 1])) if k else None
                    ok = prev is not None and prev.success
                    x = np.asarray(prev.final, float) if ok else self.x0[s]
                    columns.append((c, s, seq[k], x))
            if not columns:
                return
            yield columns

    def parameters(self, chain: str, s: int, i: int) -> np.ndarray:
        """The parameter vector of every period of one column.

        Parameters
        ----------
        chain : str
            The column's chain.
        s : int
            Its initial state's index.
        i : int
            Its value's index.

        Returns
        -------
        ndarray, shape (n_params, transient + periods)
            The swept value in place, the perturbations drawn and clipped to the admissible
            ranges (see :mod:`gearctl.sweeps.noise`).
        """
        opts = self.options
        p = self.base.copy()
        p[self.model.parameter_names.index(self.param)] = self.values[i]
        if self.rows is not None:
            p[self.model.parameter_names.index(self.rows[0])] = self.rows[1][s]
        count = opts.transient + opts.periods
        if not self.noise:
            return np.repeat(p[:, None], count, axis=1)
        index = [self.model.parameter_names.index(k) for k in self.noise]
        rng = value_generator(opts.seed, i, chain, s)
        P = perturbed_parameters(p, list(self.noise.values()), index, count, rng)
        return clip_to_range(P, self.model, self.noise)
