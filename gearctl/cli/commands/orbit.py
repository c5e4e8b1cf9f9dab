"""``gearctl orbit``: a periodic orbit, stable or not, and its Floquet multipliers.

``--guess X,V,...`` starts Newton from that state (one number per state). When the orbit of
period nT found is one of shorter minimal period mT traversed n/m times
(``PeriodicOrbit.minimal_multiple``), one ``note:`` line on stderr says so and the period-m
orbit is reported with its own multipliers: the nT map's are their n/m-th powers, whose
stability class can differ (the period-doubling multiplier -1.25 of the period-1 orbit at
Omega = 1.45, squared, is a fold's +1.57), so a period-m orbit reported under "nT" would be
mislabelled twice. The JSON's ``multiple`` is then that of the orbit reported and
``requested_multiple`` is added; ``orbit.json`` has ``minimal_multiple``. The model's engine is compiled (or loaded) before the search, so the
time printed is the search's alone; a compilation's time is said on its own line.
"""

import dataclasses
import sys
import time

from gearctl.cli import text
from gearctl.cli.commands import load
from gearctl.cli.output import Output
from gearctl.cli.parser import UsageError

HARMONICS = 20
"""``--harmonics`` of ``--method harmonic`` when not given."""

COMPILE_NOTE_S = 0.1
"""Engine set-up longer than this (a compilation, not a cache hit) is said in the text."""


def _guess(args, model):
    """The ``--guess`` state, checked against the model's states (``None`` without it)."""
    if args.guess is None:
        return None
    n = len(model.states)
    if len(args.guess) != n:
        raise UsageError(
            f"--guess: expected {n} numbers, one per state ({', '.join(model.state_names)}) "
            f"of model {model.name}, got {len(args.guess)}"
        )
    return args.guess


def _minimal(model, params, method, found, requested, m):
    """The period-``m`` orbit through ``found``'s x(0), with one ``note:`` line on stderr (the
    note is printed once the outcome is known, so a failure stays one ``error:`` line)."""
    from gearctl.orbits import find_orbit

    minimal = find_orbit(model, params, method=method, multiple=m, guess=found.state0, throw=False)
    what = (
        f"note: the orbit found for --multiple {requested} has minimal period {m}T, not "
        f"{requested}T (it is the period-{m} orbit traversed {requested // m} times)"
    )
    if not minimal.success:  # not expected from a point on the orbit; then label what is shown
        print(
            f"{what}; reported as found: its multipliers are those of the {requested}T map",
            file=sys.stderr,
        )
        return found
    print(f"{what}; reported: that period-{m} orbit and its own multipliers", file=sys.stderr)
    return dataclasses.replace(  # the time and iterations of both searches
        minimal,
        iterations=found.iterations + minimal.iterations,
        elapsed_s=found.elapsed_s + minimal.elapsed_s,
    )


def _method(args):
    """The orbit method of ``--method`` (``--harmonics`` for harmonic balance)."""
    from gearctl.orbits import Collocation, Shooting

    if args.harmonics is not None and args.method != "harmonic":
        raise UsageError(f"--harmonics: only with --method harmonic, not {args.method}")
    if args.method == "collocation":
        return Collocation()
    if args.method == "harmonic":
        from gearctl.orbits.harmonic import HarmonicBalance

        return HarmonicBalance(harmonics=args.harmonics or HARMONICS)
    return Shooting()


def _harmonic_check(model, orbit):
    """The HB orbit's Hill multipliers, the engine's monodromy ones, their disagreement and the
    time-domain residual, as JSON fields (empty for the other methods)."""
    if orbit.method != "harmonic" or orbit.discretisation is None:
        return {}
    import numpy as np

    from gearctl.bifurcation.harmonic import diagnostics

    p = model.parameter_values(orbit.params)
    u = np.zeros(len(model.inputs))
    d = diagnostics(orbit.discretisation, orbit.unknowns, p, u)
    return {
        "harmonics": d["harmonics"],
        "amplitudes": d["amplitudes"].tolist(),
        "time_residual": d["residual"],
        "hill_multipliers": [[m.real, m.imag] for m in d["hill"]],
        "monodromy_multipliers": [[m.real, m.imag] for m in d["monodromy"]],
        "hill_monodromy_disagreement": d["disagreement"],
    }


def run(args):
    """Find the orbit by shooting, collocation or harmonic balance and print x(0) and the
    multipliers (for harmonic balance, Hill's and the engine monodromy's)."""
    from gearctl.engine import engine
    from gearctl.orbits import find_orbit

    model, params = load(args)
    guess = _guess(args, model)
    method = _method(args)
    started = time.perf_counter()
    engine(model)  # compiled or loaded now: the search's time below does not include it
    setup_s = time.perf_counter() - started
    orbit = find_orbit(model, params, method=method, multiple=args.multiple, guess=guess)
    requested, m = args.multiple, orbit.minimal_multiple
    if m is not None and m < requested:
        orbit = _minimal(model, params, method, orbit, requested, m)
    out = Output(args)
    if out:
        from gearctl import plots
        from gearctl.orbits.attractor import attractor_simulation

        out.data("orbit.json", orbit, model)
        sim = attractor_simulation(model, orbit)
        out.figure(plots.orbit_phase_plot(orbit, sim), "orbit_phase.png")
        out.figure(plots.multipliers_plot(orbit), "multipliers.png")
    check = _harmonic_check(model, orbit)
    shown = text.orbit(model, orbit) + text.harmonic_check(check)
    if setup_s > COMPILE_NOTE_S:
        shown += (
            f"\n  not counted in that time: {setup_s:.1f} s building the model's compiled "
            "engine first (cached for later runs)"
        )
    summary = orbit.summary()
    if orbit.multiple != requested:
        summary["requested_multiple"] = requested
    summary.update(check)
    out.emit(summary, shown)
