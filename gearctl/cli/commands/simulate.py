"""``gearctl simulate``: one long simulation; its time series, phase portrait and Poincare map."""

from gearctl.cli import text
from gearctl.cli.commands import load
from gearctl.cli.output import Output

SCIPY_SLOW = 20
"""Periods from which ``--method scipy`` warns that it is slow (about 0.1 s a period on wang2017)."""


def run(args):
    """Simulate the model and print its RMS, DTE range and last Poincare sample."""
    import warnings

    from gearctl.progress import ProgressBar
    from gearctl.simulation import simulate

    model, params = load(args)
    total = args.transient + args.periods
    if args.method == "scipy" and total >= SCIPY_SLOW:
        warnings.warn(
            f"--method scipy is the slow reference method (SciPy's DOP853 at rtol 1e-10, "
            f"about 0.1 s a period: {total} periods take about {_minutes(0.13 * total)}); "
            "--method rk4 (the default) is the fast one",
            stacklevel=1,
        )
    bar = ProgressBar(f"simulate {model.name}")
    try:
        sim = simulate(
            model,
            params,
            x0=args.x0,
            transient=args.transient,
            periods=args.periods,
            method=args.method,
            steps_per_period=args.steps,
            progress=bar if bar.enabled and _long(args, total) else None,
        )
    finally:
        bar.close()
    out = Output(args)
    if out:
        from gearctl import plots

        out.data("simulation.json", sim, model)
        out.figure(plots.time_series_plot(sim), "time_series.png")
        out.figure(plots.phase_portrait_plot(sim), "phase_portrait.png")
        out.figure(plots.poincare_plot(sim), "poincare.png")
    payload = {
        "model": model.name,
        "params": sim.params,
        "period": sim.period,
        "method": sim.method,
        "states": model.state_names,
        "poincare": sim.poincare.T,
        "rms": sim.rms,
        "x_range": list(sim.y_range),
        "elapsed_s": sim.elapsed_s,
    }
    out.emit(payload, text.simulation(model, sim))


def _minutes(seconds):
    """``12 s`` or ``3 min``."""
    return f"{seconds:.0f} s" if seconds < 90 else f"{seconds / 60:.0f} min"


def _long(args, total):
    """Whether the run gets a bar: scipy always, rk4 beyond one engine call, cvodes never."""
    from gearctl.simulation import CHUNK_STEPS

    if args.method == "rk4":
        return total * args.steps > CHUNK_STEPS
    return args.method == "scipy"
