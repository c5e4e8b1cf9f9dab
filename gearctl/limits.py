"""Limits on the work one call may ask for, checked before anything is allocated or compiled.

A simulation of ``periods=100_000_000`` or a 100000 x 100000 stability chart would allocate
gigabytes or run for days; an equation such as ``9**9**9**9`` would compute for ever.
Every entry function therefore estimates its work from its arguments first and refuses,
with one :class:`~gearctl.errors.InputError` that names the argument, the estimate and the
limit, what exceeds a limit of :data:`LIMITS`::

    periods: 6,400,000,001 samples stored exceed the limit 10,000,000 (simulation_samples);
    raise it with GEARCTL_MAX_SIMULATION_SAMPLES=N or gearctl.limits.override(simulation_samples=N)

The defaults lie far above every study, test and benchmark of the repository. A limit is
raised for one process by the environment variable ``GEARCTL_MAX_<NAME>`` (a whole number)
or in Python by :func:`override` (a context manager), which takes precedence.

This module imports nothing heavy (the CLI's argument parser uses it).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from dataclasses import dataclass

from gearctl.errors import InputError


@dataclass(frozen=True)
class Limit:
    """One documented limit.

    Parameters
    ----------
    name : str
        Its name (``override`` keyword; the environment variable is ``GEARCTL_MAX_<NAME>``).
    default : int
        The limit when neither the environment nor :func:`override` sets it.
    unit : str
        What is counted (e.g. ``"samples stored"``), for the message.
    """

    name: str
    default: int
    unit: str

    @property
    def variable(self) -> str:
        """The environment variable that raises the limit, ``GEARCTL_MAX_<NAME>``."""
        return "GEARCTL_MAX_" + self.name.upper()


LIMITS = {
    lim.name: lim
    for lim in (
        # work of the entry functions
        Limit("simulation_samples", 10_000_000, "samples stored"),
        Limit("simulation_periods", 10_000_000, "excitation periods integrated"),
        Limit("rk4_steps", 2_000_000_000, "RK4 steps of one run"),
        Limit("steps_per_period", 1_000_000, "RK4 steps per excitation period (tabulated)"),
        Limit("sweep_values", 1_000_000, "sweep values"),
        Limit("orbit_steps", 10_000_000, "RK4 steps over the orbit's period"),
        Limit("orbit_unknowns", 5_000, "shooting unknowns"),
        Limit("harmonics", 1_000, "harmonics"),
        Limit("chart_cells", 4_000_000, "grid cells"),
        Limit("basin_cells", 4_000_000, "initial states (basin cells or starts)"),
        Limit("map_cells", 4_000_000, "two-parameter map cells"),
        # the equations of model files (gearctl.model.expressions)
        Limit("expression_chars", 10_000, "characters"),
        Limit("expression_depth", 100, "levels of nesting"),
        Limit("expression_nodes", 5_000, "syntax nodes"),
        Limit("expression_list", 10_000, "list elements or harmonics"),
        Limit("expression_exponent", 1_024, "as a constant exponent"),
    )
}
"""Every limit by name; the README table "Limits" lists them."""

_overrides: dict[str, int] = {}


def _whole(name: str, value: object) -> int:
    """``value`` as a whole number >= 1 (a limit), else InputError naming ``name``."""
    try:
        number = int(str(value).replace("_", "").strip())
    except ValueError:
        number = 0
    if isinstance(value, bool) or number < 1:
        raise InputError(f"{name}: expected a whole number >= 1 as a limit, got {value!r}")
    return number


def limit(name: str) -> int:
    """The current value of the limit ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`LIMITS`.

    Returns
    -------
    int
        The :func:`override` value, else ``GEARCTL_MAX_<NAME>``, else the default.

    Raises
    ------
    InputError
        When the environment variable is not a whole number >= 1.
    """
    lim = LIMITS[name]
    if name in _overrides:
        return _overrides[name]
    text = os.environ.get(lim.variable)
    if text is None or not text.strip():
        return lim.default
    return _whole(lim.variable, text)


@contextlib.contextmanager
def override(**values: int) -> Iterator[None]:
    """Raise (or lower) limits inside a ``with`` block.

    Parameters
    ----------
    **values : int
        New values by limit name, e.g. ``override(simulation_samples=10**8)``.

    Returns
    -------
    contextmanager
        Restores the previous values on exit.

    Raises
    ------
    InputError
        An unknown limit name or a value that is not a whole number >= 1.
    """
    for name, value in values.items():
        if name not in LIMITS:
            raise InputError(f"override: unknown limit {name!r}; known: {', '.join(LIMITS)}")
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise InputError(f"override: {name} must be a whole number >= 1, got {value!r}")
    saved = dict(_overrides)
    _overrides.update(values)
    try:
        yield
    finally:
        _overrides.clear()
        _overrides.update(saved)


def message(name: str, argument: str, estimate: int, detail: str = "") -> str:
    """The one-line refusal of ``estimate`` by the limit ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`LIMITS`.
    argument : str
        The argument (or field) that asks for the work, e.g. ``"periods"``.
    estimate : int
        The work asked for.
    detail : str
        How the estimate is made (e.g. ``"(transient + periods) x steps_per_period"``).

    Returns
    -------
    str
        ``argument: estimate unit [detail] exceed the limit L (name); raise it with ...``.
    """
    lim = LIMITS[name]
    how = f" ({detail})" if detail else ""
    return (
        f"{argument}: {estimate:,} {lim.unit}{how} exceed the limit {limit(name):,} ({name}); "
        f"raise it with {lim.variable}=N or gearctl.limits.override({name}=N)"
    )


def check(name: str, argument: str, estimate: int, detail: str = "") -> None:
    """Refuse ``estimate`` when it exceeds the limit ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`LIMITS`.
    argument : str
        The argument (or field) that asks for the work, e.g. ``"periods"``.
    estimate : int
        The work asked for.
    detail : str
        How the estimate is made, for the message.

    Returns
    -------
    None
        When ``estimate`` is within the limit.

    Raises
    ------
    InputError
        When it is not: one line naming the argument, the estimate, the limit and how to
        raise it.
    """
    if estimate > limit(name):
        raise InputError(message(name, argument, estimate, detail))
