"""What every study script shares: its command line (``--quick``, ``--out``) and its outputs.

Each study writes ``<out>/<name>.md`` (tables comparing our numbers with the
papers') and its figures as PNG. ``--quick`` is the reduced run CI executes
(``tests/test_studies.py``); the full run writes into ``studies/results``.
"""

import argparse
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def options(description):
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--quick", action="store_true", help="reduced run (what CI executes)")
    parser.add_argument(
        "--out", type=Path, default=RESULTS, help=f"output folder (default {RESULTS})"
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    return args


def markdown_table(head, rows):
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def write(out, name, text):
    path = Path(out) / f"{name}.md"
    path.write_text(text.rstrip() + "\n", encoding="utf-8")
    print(f"wrote {path}")
    return path


def period_logs(model, params, x0, transient, periods, steps, chunk=1):
    """Per-segment logarithms ln|R_ii| of the QR method (Benettin et al. 1980) on the engine.

    ``x0`` is one initial state per lane (rows); each lane runs ``transient`` periods, then
    ``periods`` more in segments of ``chunk`` periods, the orthonormal tangent frame carried
    from one engine call to the next, so that the segments' sums add up to the one-call
    exponent (``tests/verification/test_lyapunov.py``). Returns ``(logs, T)``: an array of shape
    (periods // chunk, lanes, n) and the segment duration.
    """
    import numpy as np

    from gearctl.engine import engine

    eng = engine(model)
    x = np.atleast_2d(np.asarray(x0, float))
    lanes, n = x.shape
    pv = np.asarray(model.parameter_values(dict(model.defaults, **params)), float)
    p = np.ascontiguousarray(np.broadcast_to(pv, (lanes, pv.size)))
    x = eng.run(x, p, steps_per_period=steps, count=transient * steps).x
    S = np.broadcast_to(np.eye(n), (lanes, n, n)).copy()
    out = []
    for k in range(periods // chunk):
        r = eng.run(
            x,
            p,
            steps_per_period=steps,
            count=chunk * steps,
            k0=(transient + k * chunk) * steps,
            tangent="x",
            S0=S,
            lyapunov=True,
        )
        x, S = r.x, r.tangent
        out.append(r.logs.copy())
    T = float(model.functions.period(pv))
    return np.array(out), chunk * T
