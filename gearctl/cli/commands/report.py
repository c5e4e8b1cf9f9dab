"""``gearctl report``: the main analyses of a model in one HTML page."""

from pathlib import Path

from gearctl.cli.commands import load
from gearctl.cli.output import Output


def run(args):
    """Write the report into ``--out`` and print where its index is."""
    from gearctl.progress import ProgressBar
    from gearctl.report import write_report

    model, params = load(args)
    bar = ProgressBar(f"report {model.name}")
    try:
        path = write_report(model, params, Path(args.out), progress=bar)
    finally:
        bar.close()
    Output(args).emit({"model": model.name, "index": str(path)}, f"report written to {path}")
