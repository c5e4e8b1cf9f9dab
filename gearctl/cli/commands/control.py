"""``gearctl control``: design and verify a controller on the model."""

from gearctl.cli import text
from gearctl.cli.commands import load
from gearctl.cli.output import Output


def run(args):
    """Design, run and verify the controller; print the open- and closed-loop multipliers."""
    from gearctl.feedback import stabilise
    from gearctl.progress import ProgressBar

    model, params = load(args)
    bar = ProgressBar(f"control {args.method}")
    try:
        res = stabilise(
            model,
            params,
            args.method,
            multiple=args.multiple,
            gain=args.gain,
            holds=args.holds,
            actuation=args.actuation,
            phase=args.phase,
            periods=args.periods,
            progress=bar,
        )
    finally:
        bar.close()
    out = Output(args)
    if out:
        from gearctl import plots

        out.data("control.json", res, model)
        out.data("gains.json", res.gains, model)
        if res.statespace is not None:
            out.path("statespace.txt").write_text(repr(res.statespace) + "\n", encoding="utf-8")
        out.figure(plots.control_before_after_plot(res), "before_after.png")
        out.figure(plots.control_signal_plot(res), "control_signal.png")
    out.emit(res.summary(), text.control(model, res))
