"""Progress bars of the commands (issue 15, "no silent waits"): with GEARCTL_PROGRESS=1 each
long command draws its bar on stderr and its stdout is unchanged (one JSON object); unset, on
a stream that is no terminal, nothing is drawn. --method scipy warns that it is slow."""

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from gearctl.cli import main

ROOT = Path(__file__).resolve().parents[2]

COMMANDS = {
    "simulate": (
        ["simulate", "wang2017", "--transient", "4000", "--periods", "100"],
        "simulate wang2017 [",
    ),
    "continue": (
        ["continue", "wang2017", "--param", "Omega", "--values", "1.2:1.6"],
        "continue Omega [",
    ),
    "harmonic": (
        ["harmonic", "wang2017", "--param", "Omega", "--values", "2.5:1.7", "--harmonics", "8"],
        "harmonic Omega [",
    ),
    "stability": (
        ["stability", "zajicek2017", "--param", "Omega", "--values", "0.5:3:6"]
        + ["--param2", "kappa", "--values2", "0:0.5:5"],
        "stability Omega [",
    ),
    "control": (["control", "wang2017", "--method", "ogy"], "control ogy ["),
    "basins": (
        ["basins", "wang2017", "--set", "Omega=0.7", "--set", "eps=0.2", "--set", "Fah=0.1"]
        + ["--grid", "x=-3:3:300", "--grid", "v=-1:1:2", "--transient", "60", "--periods", "8"],
        "basins x x v [",
    ),
    "map": (
        ["map", "wang2017", "--param", "Omega", "--values", "0.5:2.5:5", "--param2", "Fm"]
        + ["--values2", "0.05:0.15:3", "--transient", "40", "--periods", "8", "--steps", "32"],
        "map Omega x Fm [",
    ),
}


def _without_timings(data):
    if isinstance(data, dict):
        return {k: _without_timings(v) for k, v in data.items() if k != "elapsed_s"}
    if isinstance(data, list):
        return [_without_timings(v) for v in data]
    return data


def _run(capsys, argv):
    code = main(argv + ["--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out), err


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_bar_on_stderr_only_when_asked(capsys, monkeypatch, name):
    argv, label = COMMANDS[name]
    monkeypatch.delenv("GEARCTL_PROGRESS", raising=False)  # pytest's stderr is no terminal
    quiet, err = _run(capsys, argv)
    assert err == ""
    monkeypatch.setenv("GEARCTL_PROGRESS", "1")
    shown, err = _run(capsys, argv)
    assert _without_timings(shown) == _without_timings(quiet)  # stdout: the same one object
    draws = err.split("\r")
    assert draws[0] == "" and all(d.startswith(label) for d in draws[1:]), err[:300]
    assert len(draws) >= 3 and err.endswith(" s)\n") and err.count("\n") == 1
    assert "s left" in draws[-1]
    monkeypatch.setenv("GEARCTL_PROGRESS", "0")
    assert _run(capsys, argv)[1] == ""


def test_scipy_warns_that_it_is_the_slow_reference():
    env = {k: v for k, v in os.environ.items() if k != "GEARCTL_PROGRESS"}
    env["PYTHONPATH"] = str(ROOT)
    argv = [sys.executable, "-m", "gearctl", "simulate", "wang2017", "--method", "scipy"]
    proc = subprocess.run(
        argv + ["--transient", "18", "--periods", "2", "--json"],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["method"] == "scipy"
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: --method scipy is the slow reference")
    assert "--method rk4" in lines[0] and "20 periods" in lines[0]


def test_a_short_scipy_run_is_not_warned_about(capsys, monkeypatch):
    monkeypatch.delenv("GEARCTL_PROGRESS", raising=False)
    argv = ["simulate", "wang2017", "--method", "scipy", "--transient", "1", "--periods", "2"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _run(capsys, argv)[1] == ""


def test_a_slow_steady_state_is_announced(capsys, monkeypatch):
    from gearctl.cli.commands.steady import _announce

    monkeypatch.setenv("GEARCTL_PROGRESS", "1")
    _announce(20, 2)  # the default: 0.01 s, nothing to say
    assert capsys.readouterr().err == ""
    _announce(1000, 2)  # 348 s measured
    err = capsys.readouterr().err
    assert err.startswith("gearctl: steady state with 1000 harmonics") and "about 6 min" in err
    monkeypatch.delenv("GEARCTL_PROGRESS")
    _announce(1000, 2)
    assert capsys.readouterr().err == ""
