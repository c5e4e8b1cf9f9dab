"""Progress on stderr (issue 15, "no silent waits"): the compile notice, the bar's rule and its
stages. The commands' bars are tested in tests/cli/test_progress_bars.py."""

import io
import os

import casadi as ca
import pytest

from gearctl import progress
from gearctl.engine import codegen

needs_cc = pytest.mark.skipif(codegen.compiler() is None, reason="no C compiler")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh private cache folder, its memos of earlier tests forgotten."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("GEARCTL_CACHE", str(folder))
    monkeypatch.delenv("GEARCTL_COMPILE", raising=False)
    monkeypatch.setattr(codegen, "_warned", set())
    monkeypatch.setattr(codegen, "_private", {})
    monkeypatch.setattr(codegen, "_verified", {})
    return folder


def cube():
    x = ca.SX.sym("x")
    return ca.Function(f"gc_progress_test_{os.getpid()}", [x], [x**3 - 2])


@needs_cc
def test_compile_notice_on_a_fresh_cache_and_none_on_a_warm_one(cache, monkeypatch, capsys):
    monkeypatch.setenv("GEARCTL_PROGRESS", "1")
    f = codegen.compiled(cube())
    assert float(f(3.0)) == 25.0
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1, lines
    line = lines[0]
    assert line.startswith(f"gearctl: compiling the functions {cube().name()} to C (")
    assert " s; cached in " in line and str(cache) in line and "next run starts at once" in line
    codegen._verified.clear()  # a new process: the library is found on disk, not in the memo
    g = codegen.compiled(cube())
    assert float(g(3.0)) == 25.0
    assert capsys.readouterr().err == ""  # a cached load is silent


@needs_cc
def test_compile_notice_follows_the_bar_rule(cache, monkeypatch, capsys):
    monkeypatch.delenv("GEARCTL_PROGRESS", raising=False)  # pytest's stderr is no terminal
    codegen.compiled(cube())
    assert capsys.readouterr().err == ""
    assert any(cache.glob("gearctl_*.so"))  # it was compiled all the same


def test_expected_seconds_follow_the_measured_rates():
    low, high = codegen.expected_seconds(86_399)  # wang2017's engine: 18 s measured
    assert low <= 18 <= high and high < 60
    low, high = codegen.expected_seconds(158_000)  # zajicek2017's: 46 s measured
    assert low <= 46 <= high
    low, high = codegen.expected_seconds(640_000)  # -O1 above 200 kB: 10 s measured
    assert low <= 10 <= high < 60


def test_notice_ends_an_open_bar_line(monkeypatch):
    monkeypatch.setenv("GEARCTL_PROGRESS", "1")
    out = io.StringIO()
    bar = progress.ProgressBar("continue Omega", stream=out, width=4)
    bar(1, 4)
    assert progress.notice("compiling x", stream=out)
    bar(2, 4)
    bar.close()
    lines = out.getvalue().split("\n")
    assert lines[0].startswith("\rcontinue Omega [#...] 1/4")
    assert lines[1] == "gearctl: compiling x"
    assert lines[2].startswith("\rcontinue Omega [##..] 2/4") and lines[2].endswith(" s)")
    monkeypatch.setenv("GEARCTL_PROGRESS", "0")
    quiet = io.StringIO()
    assert not progress.notice("compiling x", stream=quiet) and quiet.getvalue() == ""


def test_percent_bar_and_stages(monkeypatch):
    monkeypatch.setenv("GEARCTL_PROGRESS", "1")
    out = io.StringIO()
    bar = progress.ProgressBar("continue Omega", stream=out, width=10, percent=True)
    # two stages of 1 and 3 units: the second's half is (1 + 1.5) / 4 of the whole
    progress.part(bar, 1, 3, 4)(5, 10)
    assert "[######....]  62.5 %" in out.getvalue()
    calls = []
    progress.part(lambda d, n: calls.append((d, n)), 0, 1, 2)(3, 3)
    assert calls == [(1000, 2000)]
    assert progress.part(None, 0, 1, 1) is None


def test_simulate_in_chunks_is_the_same_run(wang, monkeypatch):
    from gearctl import simulation

    whole = simulation.simulate(wang, {"Omega": 1.4}, transient=30, periods=20, steps_per_period=64)
    monkeypatch.setattr(simulation, "CHUNK_STEPS", 7 * 64)  # chunks of 7 periods, the last short
    calls = []
    parts = simulation.simulate(
        wang,
        {"Omega": 1.4},
        transient=30,
        periods=20,
        steps_per_period=64,
        progress=lambda d, n: calls.append((d, n)),
    )
    assert calls == [(0, 50), (7, 50), (14, 50), (21, 50), (28, 50), (30, 50)] + [
        (37, 50),
        (44, 50),
        (50, 50),
    ]
    assert (parts.x == whole.x).all() and parts.rms == whole.rms and (parts.y == whole.y).all()


def test_helical_pem_in_blocks_is_the_same_waveform():
    import numpy as np

    from gearctl.gears.geometry import GearPair
    from gearctl.gears.stiffness import mesh_stiffness

    pair = GearPair(z1=30, z2=40, module=3, face_width=20, helix_angle=20)
    whole = mesh_stiffness(pair, "pem", samples=41)
    calls = []
    blocks = mesh_stiffness(pair, "pem", samples=41, progress=lambda d, n: calls.append((d, n)))
    assert calls == [(j, 20) for j in range(1, 21)]
    np.testing.assert_allclose(blocks.k, whole.k, rtol=1e-14, atol=0)
    assert blocks.k_mean == whole.k_mean
