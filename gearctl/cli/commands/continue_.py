"""``gearctl continue``: continuation of periodic orbits, cascades and two-parameter curves."""

from gearctl.cli import text
from gearctl.cli.commands import load
from gearctl.cli.output import Output


def _payload(model, st):
    branch = st.branch
    payload = {
        "model": model.name,
        **branch.summary(),
        "success": branch.success,
        "message": branch.message,
        "elapsed_s": branch.elapsed_s,
    }
    if st.cascade is not None:
        payload.update(
            switched=[b.summary() for b in st.branches[1:]],
            pd_values=list(st.cascade.pd_values),
            feigenbaum_ratios=list(st.cascade.ratios),
            cascade_message=st.cascade.message,
        )
    if st.curves is not None:
        payload.update(
            param2=st.curves.param2,
            curves=[{"type": c.type, "points": c.points} for c in st.curves.curves],
            curves_message=st.curves.message,
        )
    return payload


def _write(out, model, st):
    from gearctl import plots

    for b in st.branches:
        name = "branch.json" if b is st.branch else f"branch_p{b.multiple}.json"
        out.data(name, b, model)
    out.figure(plots.branch_plot(st.branches, st.sweep), "branch.png")
    for b in st.branches:
        out.figure(plots.branch_multipliers_plot(b), f"multipliers_p{b.multiple}.png")
    if st.curves is not None:
        b = st.branch
        out.data("curves.json", st.curves, model)
        out.figure(plots.two_parameter_plot(st.curves), "curves.png")


def run(args):
    """Continue the branch (with ``--switch``, ``--param2`` and ``--sweep`` as asked) and print
    its special points."""
    from gearctl.bifurcation import ContinuationOptions
    from gearctl.bifurcation.diagram import study
    from gearctl.orbits import Collocation, Shooting
    from gearctl.progress import ProgressBar

    model, params = load(args)
    method = (
        Collocation(intervals=args.intervals)
        if args.method == "collocation"
        else Shooting(steps_per_period=args.steps)
    )
    out = Output(args)
    bar = ProgressBar(f"continue {args.param}", percent=True)
    try:
        st = study(
            model,
            args.param,
            args.values,
            params,
            method=method,
            multiple=args.multiple,
            options=ContinuationOptions(max_points=args.max_points),
            switch=args.switch,
            levels=args.levels,
            param2=args.param2,
            values2=args.values2,
            sweep=args.sweep if out else 0,
            progress=bar if bar.enabled else None,
        )
    finally:
        bar.close()
    if out:
        _write(out, model, st)
    out.emit(_payload(model, st), text.continuation(model, st))
    if not st.branch.success:  # its files and summary are written: then the failure's exit 1
        from gearctl.errors import NumericalError

        raise NumericalError(f"the continuation of {args.param} failed: {st.branch.message}")
