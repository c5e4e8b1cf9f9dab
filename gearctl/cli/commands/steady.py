"""``gearctl steady``: the periodic steady state of a linear model (periodic Green's function)."""

from gearctl.cli import text
from gearctl.cli.commands import load
from gearctl.cli.output import Output

_KEYS = (
    "model",
    "params",
    "period",
    "state0",
    "x_range",
    "harmonics",
    "harmonics_kept",
    "tail",
    "residual",
    "elapsed_s",
)


def run(args):
    """Compute the steady state and print x(0), the DTE range and the first harmonics."""
    from gearctl.linear import steady_state

    model, params = load(args)
    _announce(args.harmonics, len(model.states))
    ss = steady_state(model, params, harmonics=args.harmonics)
    out = Output(args)
    if out:
        from gearctl import plots

        out.data("steady.json", ss, model)
        out.figure(plots.steady_state_plot(ss), "steady_state.png")
    data = ss.to_dict()
    out.emit({k: data[k] for k in _KEYS}, text.steady(model, ss, data["harmonics"]))


def _announce(harmonics, states):
    """A notice before a slow steady state: one dense solve and one SVD (its condition number)
    of ``(2N + 1) n`` unknowns, about 3 s at N = 200, n = 2 on a 2-core machine, growing as
    the cube (348 s measured at N = 1000)."""
    from gearctl.progress import notice

    if harmonics is None:  # the default: from the coefficients' bandwidth, at least 20
        return
    size = (2 * harmonics + 1) * states
    seconds = 3.0 * (size / 802) ** 3
    if seconds > 3:
        when = f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"
        notice(
            f"steady state with {harmonics} harmonics: one dense system of {size} unknowns "
            f"and its condition number, about {when} (no bar: one LAPACK call)"
        )
