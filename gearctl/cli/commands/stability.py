"""``gearctl stability``: the stability chart of a linear periodic model."""

from gearctl.cli import text
from gearctl.cli.commands import load
from gearctl.cli.output import Output

_KEYS = (
    "model",
    "param",
    "param2",
    "values",
    "values2",
    "unstable",
    "borders",
    "method",
    "affine",
    "params",
    "elapsed_s",
)


def run(args):
    """Compute the chart over ``--param`` x ``--param2`` and print its unstable points and borders."""
    from gearctl.linear import stability_chart
    from gearctl.progress import ProgressBar

    model, params = load(args)
    bar = ProgressBar(f"stability {args.param}")
    try:
        chart = stability_chart(
            model,
            args.param,
            args.values,
            args.param2,
            args.values2,
            params,
            method=args.method,
            harmonics=args.harmonics,
            steps=args.steps,
            progress=bar,
        )
    finally:
        bar.close()
    out = Output(args)
    if out:
        from gearctl import plots

        out.data("stability.json", chart, model)
        out.figure(plots.stability_chart_plot(chart), "stability.png")
    data = chart.to_dict()
    out.emit({k: data[k] for k in _KEYS}, text.stability(model, chart))
