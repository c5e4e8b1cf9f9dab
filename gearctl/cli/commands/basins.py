"""``gearctl basins``: the attractor each initial state of a grid over two states settles on."""

import sys

from gearctl.cli.commands import load, workers


def _grid(model, axes):
    """The two ``--grid`` axes, checked against the model: two different states."""
    from gearctl import limits
    from gearctl.cli.parser import UsageError

    if len(axes) != 2:
        raise UsageError(
            f"--grid: give exactly two (NAME=START:STOP:COUNT, one per state), got {len(axes)}"
        )
    for name, _ in axes:
        if name not in model.state_names:
            raise UsageError(
                f"--grid {name}: not a state of {model.name} (states: {', '.join(model.state_names)})"
            )
    if axes[0][0] == axes[1][0]:
        raise UsageError(f"--grid: the two states must differ, got {axes[0][0]} twice")
    cells = len(axes[0][1]) * len(axes[1][1])
    limits.check("basin_cells", "--grid", cells, "COUNT x COUNT2")
    return tuple((name, values) for name, values in axes)


def _mark(k: int) -> str:
    """The character of attractor ``k`` in the text map: 0-9, then a-z, A-Z, then +."""
    marks = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
    return marks[k] if k < len(marks) else "+"


MAP_COLUMNS = 100
"""Widest grid (columns) drawn as characters in the text output."""


def _text(model, r) -> str:
    """The attractors as a table, and the labels as characters when the grid is narrow."""
    from gearctl.cli.text import character_grid, named

    (n1, v1), (n2, v2) = r.grid
    lines = [
        f"{model.name}: basins over {n1} x {n2}, {v1.size} x {v2.size} cells, "
        f"{r.computed} computed + {r.reused} reused in {r.elapsed_s:.2f} s",
        f"  {'mark':4}  {'label':9}  {'kind':14}  {'period':>6}  {'fraction':>8}  "
        f"{'stable':6}  {'max |mu|':>9}  state at t = 0",
    ]
    for k, a in enumerate(r.attractors):
        mu = "" if a.multipliers is None else f"{max(abs(m) for m in a.multipliers):9.4g}"
        stable = {True: "yes", False: "no", None: ""}[a.stable]
        where = "" if a.kind == "divergent" else named(model.state_names, a.state0, 6)
        lines.append(
            f"  {_mark(k):4}  {a.label:9}  {a.kind:14}  {a.period or '':>6}  "
            f"{a.fraction:8.1%}  {stable:6}  {mu:>9}  {where}"
        )
    if not r.attractors:
        lines.append("  (no attractor: no cell settled)")
    unsettled = int((r.labels < 0).sum())
    if unsettled:
        lines.append(
            f"  {'.':4}  {unsettled} cells settled on nothing ({r.unsettled_fraction:.1%})"
        )
    if v1.size <= MAP_COLUMNS:
        lines.append(f"  cells ({n2} down the rows, the largest on top; {n1} along them):")
        rows = ["".join(_mark(k) if k >= 0 else "." for k in row) for row in r.labels]
        lines += character_grid(rows, v2, n1, v1)
    return "\n".join(lines)


def run(args):
    """Label every cell of the ``--grid`` by the attractor it settles on."""
    from gearctl.cli.output import Output
    from gearctl.cli.parser import UsageError
    from gearctl.global_dynamics import basins
    from gearctl.progress import ProgressBar

    if args.resume and not args.out:
        raise UsageError("--resume needs --out DIR (the folder holding basins.jsonl)")
    model, params = load(args)
    grid = _grid(model, args.grid)
    out = Output(args)
    bar = ProgressBar(f"basins {grid[0][0]} x {grid[1][0]}")
    try:
        r = basins(
            model,
            params,
            grid,
            x0=args.x0,
            transient=args.transient,
            periods=args.periods,
            steps_per_period=args.steps,
            workers=workers(args),
            scheduler=args.scheduler,
            checkpoint=out.path("basins.jsonl") if out else None,
            resume=args.resume,
            period_tol=args.period_tol,
            progress=bar,
        )
    finally:
        bar.close()
    if out:
        from gearctl.plots import attractor_phase_plot, basins_plot

        out.data("basins.json", r, model)
        out.figure(basins_plot(r), "basins.png")
        for a in r.attractors:
            if a.kind != "divergent":  # no orbit, no points to draw
                out.figure(attractor_phase_plot(r, a.label), f"attractor_{a.label}.png")
    out.emit(r.summary(), _text(model, r))
    if not r.success:  # -1 is a label of the answer, not a failure: say so, exit 0
        print(f"warning: basins: {r.message}; raise --transient or --periods", file=sys.stderr)
