"""``gearctl harmonic``: the frequency response by harmonic balance, continued, with Hill stability.

One library call, :func:`gearctl.bifurcation.harmonic_response`; with ``--out`` it also
continues the same branch by shooting and runs the brute-force sweep the figure draws beneath.
"""

from gearctl.cli import text
from gearctl.cli.commands import load
from gearctl.cli.output import Output


def _payload(model, hb):
    return {
        "model": model.name,
        **hb.summary(),
        "success": hb.success,
        "message": hb.message,
        "elapsed_s": hb.elapsed_s,
    }


def _write(out, model, hb):
    from gearctl import plots

    out.data("harmonic.json", hb, model)
    out.data("branch.json", hb.branch, model)
    if hb.shooting is not None:
        out.data("branch_shooting.json", hb.shooting, model)
    out.figure(plots.harmonic_response_plot(hb), "harmonic_response.png")
    out.figure(plots.harmonic_amplitudes_plot(hb), "harmonic_amplitudes.png")
    out.figure(plots.branch_multipliers_plot(hb.branch), "multipliers.png")


def run(args):
    """Continue the harmonic-balance branch and print its special points and accuracy."""
    from gearctl.bifurcation import ContinuationOptions
    from gearctl.bifurcation.harmonic import harmonic_response
    from gearctl.progress import ProgressBar

    model, params = load(args)
    out = Output(args)
    bar = ProgressBar(f"harmonic {args.param}", percent=True)
    try:
        hb = harmonic_response(
            model,
            args.param,
            args.values,
            params,
            harmonics=args.harmonics,
            multiple=args.multiple,
            adaptive=args.adaptive,
            options=ContinuationOptions(max_points=args.max_points),
            compare=bool(out),
            sweep=args.sweep if out else 0,
            progress=bar if bar.enabled else None,
        )
    finally:
        bar.close()
    if out:
        _write(out, model, hb)
    out.emit(_payload(model, hb), text.harmonic(model, hb))
    if not hb.success:  # its files and summary are written: then the failure's exit 1
        from gearctl.errors import NumericalError

        raise NumericalError(f"the harmonic-balance branch in {args.param} failed: {hb.message}")
