"""``gearctl map``: a two-parameter map of the period, the largest Lyapunov exponent and the RMS."""

import sys

from gearctl.cli.commands import load, workers
from gearctl.cli.output import Output

_KEYS = (
    "param",
    "values",
    "param2",
    "values2",
    "start",
    "params",
    "options",
    "x0",
    "period",
    "lyapunov",
    "rms",
    "kind",
    "elapsed_s",
    "computed",
    "reused",
    "success",
    "message",
)


def _text(model, m) -> str:
    """The map as text: one character per cell (rows over values2, the largest on top)."""
    from gearctl.cli.text import character_grid

    symbols = {"chaotic": "C", "quasi-periodic": "Q", "long-period": ".", "failed": "!"}
    lines = [
        f"{model.name}: {m.param} x {m.param2} map, {m.values.size} x {m.values2.size} cells, "
        f"{m.start} start, {m.computed} computed + {m.reused} reused in {m.elapsed_s:.2f} s",
        "  cells: " + ", ".join(f"{k} {n}" for k, n in m.classes().items()),
        "  legend: 1-9 period, + period 10..32, C chaotic, Q quasi-periodic, "
        ". no period up to the limit, ! failed",
    ]
    rows = [
        "".join(
            (str(p) if p < 10 else "+") if p > 0 else symbols.get(str(k), "!")
            for p, k in zip(m.period[j], m.kind[j])
        )
        for j in range(m.values2.size)
    ]
    lines += character_grid(rows, m.values2, m.param, m.values)
    for c in m.curves:
        lines.append(f"  {c.type} curve: {len(c.points)} points")
    if m.curves_message not in ("", "ok"):
        lines.append(f"  curves: {m.curves_message}")
    return "\n".join(lines)


def _curves(model, m, params, args):
    """The LP and PD curves over the map, or the map unchanged (with a warning) when they fail."""
    from gearctl.errors import NumericalError
    from gearctl.global_dynamics import map_curves
    from gearctl.progress import ProgressBar

    bar = ProgressBar(f"curves {m.param} x {m.param2}")
    try:
        curves = map_curves(
            model,
            (m.param, m.values),
            (m.param2, m.values2),
            params,
            at=args.curves_at,
            progress=bar,
        )
    except NumericalError as exc:
        print(f"warning: curves: the continuation failed: {exc}; no curves drawn", file=sys.stderr)
        import dataclasses

        return dataclasses.replace(m, curves_message=f"failed: {exc}")
    finally:
        bar.close()
    if curves.message != "ok":
        print(
            f"warning: curves: {curves.message}; drawing the {len(curves.curves)} curves found",
            file=sys.stderr,
        )
    return m.with_curves(curves)


def run(args):
    """Map ``--param`` x ``--param2``; a map with failed cells exits 1 after writing."""
    from gearctl.cli.parser import UsageError
    from gearctl.global_dynamics import parameter_map
    from gearctl.progress import ProgressBar

    if args.resume and not args.out:
        raise UsageError("--resume needs --out DIR (the folder holding map.jsonl)")
    if args.curves_at is not None and not args.curves:
        raise UsageError("--curves-at needs --curves")
    model, params = load(args)
    for name in (args.param, args.param2):
        if name in params:
            raise UsageError(f"--set {name}: {name} is mapped (--param/--param2); do not set it")
    out = Output(args)
    bar = ProgressBar(f"map {args.param} x {args.param2}")
    try:
        m = parameter_map(
            model,
            (args.param, args.values),
            (args.param2, args.values2),
            params,
            start=args.start,
            x0=args.x0,
            transient=args.transient,
            periods=args.periods,
            steps_per_period=args.steps,
            period_tol=args.period_tol,
            workers=workers(args),
            scheduler=args.scheduler,
            checkpoint=out.path("map.jsonl") if out else None,
            resume=args.resume,
            progress=bar,
        )
    finally:
        bar.close()
    if args.curves:
        m = _curves(model, m, params, args)
    if out:
        from gearctl.plots import map_lyapunov_plot, map_period_plot

        out.data("map.json", m, model)
        out.figure(map_period_plot(m), "map_period.png")
        out.figure(map_lyapunov_plot(m), "map_lyapunov.png")
    data = m.to_dict()
    payload = {"model": model.name, **{k: data[k] for k in _KEYS}}
    if args.curves:
        payload["curves"] = [{"type": c["type"], "points": c["points"]} for c in data["curves"]]
        payload["curves_message"] = m.curves_message
    out.emit(payload, _text(model, m))
    if not m.success:  # every finished cell is written above; the exit status tells a script
        from gearctl.errors import NumericalError

        raise NumericalError(f"map: {m.message}")
