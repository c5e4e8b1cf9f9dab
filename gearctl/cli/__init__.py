"""The ``gearctl`` command line: parse, call the library once, write, print.

Contract shared by every command::

    gearctl [-v] <command> MODEL [--set NAME=VALUE ...] [--json] [--out DIR]

MODEL is a built-in name or a model file. ``--json`` prints exactly one JSON
object on stdout; ``--out DIR`` writes the data (self-describing JSON) and the
figures (PNG). Bad input prints one line ``error: ...`` on stderr and exits 2; a
numerical failure exits 1. ``-v`` logs the library's progress on stderr. Ranges have one
syntax (:mod:`~gearctl.cli.parser`): ``START:STOP:COUNT`` (or ``V1,V2,...``) where values are
sampled, ``START:STOP`` where an interval is followed (continuation); ``gearctl --help`` lists
examples that run as written.

Where each part lives:

* :mod:`~gearctl.cli.parser` -- the commands, their options and argument types;
* :mod:`~gearctl.cli.commands` -- one module per command (``run(args)``), imported only
  when that command runs, so ``gearctl --version`` stays fast;
* :mod:`~gearctl.cli.output` -- the one writer (data files, figures, stdout);
* :mod:`~gearctl.cli.text` -- the human-readable text of each result.
"""

import importlib
import logging
import sys
import warnings
from pathlib import Path

from gearctl.cli.parser import UsageError, build_parser

__all__ = ["build_parser", "main"]


def _verbose():
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(name)s: %(message)s"))
    log = logging.getLogger("gearctl")
    log.addHandler(handler)
    log.setLevel(logging.INFO)


def _run(argv):
    args = build_parser().parse_args(argv)
    if not getattr(args, "command", None):
        raise UsageError("a command is required; see 'gearctl --help'")
    if args.verbose:
        _verbose()
    out = getattr(args, "out", None)
    if out is not None and not out.strip():  # Path("") would be the current folder
        raise UsageError(f"--out: expected a folder name, got {out!r}")
    if out:  # an unusable folder is bad input: say so before computing
        try:
            Path(args.out).mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"--out: cannot create folder {args.out!r}: {exc.strerror}") from None
    importlib.import_module(f"gearctl.cli.commands.{args.command}").run(args)


MAX_ERROR = 300
"""Longest error line printed (CasADi's messages run over several long lines)."""


IN_CLI_TERMS = (
    (
        "pass resume=True to continue it or another checkpoint=",
        "continue it with --resume or write to another --out",
    ),
    (
        "pass another checkpoint= or resume=False",
        "write to another --out, or delete it to start over",
    ),
)
"""The library's advice in Python terms (the checkpoints' refusals), as the command line says it."""


def _line(exc):
    """``exc`` as one line of at most :data:`MAX_ERROR` characters, advice in command-line terms."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    for python, cli in IN_CLI_TERMS:
        text = text.replace(python, cli)
    return text if len(text) <= MAX_ERROR else text[: MAX_ERROR - 3] + "..."


def _warning_line(message, category, filename, lineno, line=None):
    """``warning: <message>`` on one line (Python's default adds the source line)."""
    return f"warning: {_line(message)}\n"


def main(argv=None):
    """Entry point of the ``gearctl`` console script; returns the exit status."""
    from gearctl.errors import InputError, NumericalError  # light: no numerical imports

    default_format, warnings.formatwarning = warnings.formatwarning, _warning_line  # one line
    try:
        _run(argv)
        return 0
    except (UsageError, InputError) as exc:
        print(f"error: {_line(exc)}", file=sys.stderr)
        return 2
    except NumericalError as exc:
        print(f"error: {_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except OSError as exc:  # a file that cannot be read or written
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"error: {_line(f'{where}{exc.strerror or exc}')}", file=sys.stderr)
        return 2
    except (MemoryError, RecursionError, ArithmeticError, RuntimeError, ValueError) as exc:
        # The last line of defence. Each known failure is caught where it arises and raised as
        # InputError/NumericalError with its argument's name; this catch-all exists because the
        # CLI contract is "never a traceback": an unforeseen MemoryError, RecursionError,
        # OverflowError, ZeroDivisionError, FloatingPointError, numpy.linalg.LinAlgError (a
        # ValueError) or CasADi RuntimeError deep in the numerics still ends as one line, exit 1.
        print(f"error: {type(exc).__name__}: {_line(exc)}", file=sys.stderr)
        return 1
    finally:
        warnings.formatwarning = default_format


if __name__ == "__main__":
    sys.exit(main())
