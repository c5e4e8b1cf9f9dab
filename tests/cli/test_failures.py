"""Issue 14, items 6-8: failures end in one ``error:`` line with the right exit status.

Bad input exits 2, a numerical failure 1, an interrupt 130; never a traceback, never a
flood of warnings, never a hang.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gearctl.cli import _line, main

ROOT = Path(__file__).resolve().parents[2]
STIFF = ["stiffness", "--z1", "20", "--z2", "30", "--module", "2", "--face-width", "10"]


def _one_error(capsys, argv, status):
    code = main(argv)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error:"), err
    assert code == status, err
    return lines[0]


@pytest.mark.parametrize(
    ("argv", "status", "names"),
    [
        (["control", "wang2017", "--method", "dlqr", "--periods", "0"], 2, "periods"),
        (["control", "wang2017", "--method", "dlqr", "--holds", "0"], 2, "holds"),
        (["control", "wang2017", "--method", "pyragas", "--gain", "1e200"], 2, "gain"),
        (["control", "wang2017", "--method", "dlqr", "--gain", "nan"], 2, "--gain"),
        (STIFF[:5] + ["1e300"] + STIFF[6:], 2, "module"),
        (STIFF + ["--torque", "nan"], 2, "--torque"),
        (STIFF + ["--E", "inf"], 2, "--E"),
        (["stiffness", "--z1", "35.5"] + STIFF[3:], 2, "--z1"),
        (["simulate", "wang2017", "--x0=nan,0"], 2, "--x0"),
        (["continue", "wang2017", "--param", "Omega", "--values=nan:2"], 2, "--values"),
        (["sweep", "wang2017", "--param", "Omega", "--values", "0:inf:3"], 2, "--values"),
        (
            ["sweep", "wang2017", "--param", "Omega", "--values", "1", "--period-tol", "nan"],
            2,
            "tol",
        ),
    ],
)
def test_bad_value_is_one_error_line(capsys, argv, status, names):
    assert names in _one_error(capsys, argv, status)


def test_scipy_failure_is_one_line(capsys):
    argv = ["simulate", "wang2017", "--set", "Fm=1e200", "--method", "scipy"]
    line = _one_error(capsys, argv + ["--transient", "1", "--periods", "1"], 1)
    assert "scipy" in line


def test_cvodes_blowup_ends_quickly_in_one_line():
    """The reported hang: 10**7 steps of 1e-40 and half a million warning lines."""
    cmd = [sys.executable, "-m", "gearctl", "simulate", "wang2017", "--set", "Fm=1e200"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    started = time.monotonic()
    run = subprocess.run(
        cmd + ["--method", "cvodes"], capture_output=True, text=True, timeout=40, env=env
    )
    assert time.monotonic() - started < 40
    assert run.returncode == 1, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: cvodes failed"), run.stderr[:2000]


def test_sigint_during_compiled_run_is_one_line():
    cmd = [
        sys.executable,
        "-m",
        "gearctl",
        "simulate",
        "wang2017",
        "--transient",
        "4000000",
        "--periods",
        "1",
        "--steps",
        "64",
    ]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    time.sleep(4)
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=40)  # a chunk of the run, not the whole run
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    assert proc.returncode == 130, err
    assert err.splitlines() == ["error: interrupted"], err


def test_failed_continuation_exits_1_after_writing(capsys, monkeypatch, tmp_path):
    from gearctl.cli.commands import continue_

    class Branch:
        success, message = False, "corrector failed at Omega = 1.5"

    class Study:
        branch = Branch()

    def write(out, model, st):
        out.path("branch.json").write_text("{}", encoding="utf-8")

    monkeypatch.setattr("gearctl.bifurcation.diagram.study", lambda *a, **k: Study())
    monkeypatch.setattr(continue_, "_payload", lambda model, st: {"success": False})
    monkeypatch.setattr(continue_, "_write", write)
    monkeypatch.setattr(continue_.text, "continuation", lambda model, st: "the branch failed")
    argv = ["continue", "wang2017", "--param", "Omega", "--values", "1:2", "--out", str(tmp_path)]
    assert "corrector failed" in _one_error(capsys, argv, 1)
    assert (tmp_path / "branch.json").exists()


@pytest.mark.parametrize(
    "exc",
    [
        MemoryError(),
        RecursionError("maximum recursion depth exceeded"),
        OverflowError("(34, 'Numerical result out of range')"),
        ZeroDivisionError("float division by zero"),
        FloatingPointError("overflow"),
        RuntimeError("Error in Function::call for 'F'\n  at .../casadi.cpp:1\n" + "x" * 1000),
    ],
)
def test_unexpected_exception_is_one_line(capsys, monkeypatch, exc):
    from gearctl.cli.commands import simulate

    def boom(args):
        raise exc

    monkeypatch.setattr(simulate, "load", boom)
    line = _one_error(capsys, ["simulate", "wang2017"], 1)
    assert len(line) < 400


def test_linalg_error_is_one_line(capsys, monkeypatch):
    import numpy as np

    from gearctl.cli.commands import orbit

    def boom(args):
        raise np.linalg.LinAlgError("Array must not contain infs or NaNs")

    monkeypatch.setattr(orbit, "load", boom)
    assert "LinAlgError" in _one_error(capsys, ["orbit", "wang2017"], 1)


def test_line_collapses_and_cuts():
    assert _line(ValueError("a\n  b\n\nc")) == "a b c"
    assert len(_line(ValueError("y" * 5000))) <= 300


def test_a_warning_is_one_line(capsys):
    """Warnings print as one ``warning:`` line while a command runs; the format is restored."""
    import warnings

    from gearctl.cli import _warning_line, main

    before = warnings.formatwarning
    line = _warning_line(
        RuntimeWarning("the cache /x is\nwritable by others"), RuntimeWarning, "f.py", 3
    )
    assert line == "warning: the cache /x is writable by others\n"
    assert main(["models"]) == 0 and warnings.formatwarning is before
