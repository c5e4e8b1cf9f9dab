"""Checkpoints under faults: a sweep killed at a random point resumes to the records of an
uninterrupted run; a resume never reuses records of another computation; a second writer is
locked out; a rerun never silently destroys finished records; signals give one error line."""

import json
import os
import random
import signal
import time
from pathlib import Path

import pytest
from fuzzkit import WANG, kill, run_inprocess, run_subprocess, start, subprocess_env

SWEEP = ["sweep", "wang2017", "--param", "Omega", "--values", "0.6:2.4:8"]
CHEAP = ["--transient", "10", "--periods", "10", "--steps", "64"]
SEED = int(os.environ.get("GEARCTL_FUZZ_SEED", random.randrange(10**6)))


def points(out):
    """The data points of ``out/sweep.json`` (what a resume must reproduce)."""
    return json.loads((Path(out) / "sweep.json").read_text())["data"]["points"]


def records(out):
    """The lines of every checkpoint file under ``out``, as a set of strings."""
    lines = set()
    for f in Path(out).rglob("*.jsonl*"):
        lines |= {line for line in f.read_text().splitlines() if line.strip()}
    return lines


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted sweeps, computed once: {extra options: points}."""
    cache = {}

    def get(capsys, extra):
        key = tuple(extra)
        if key not in cache:
            out = tmp_path_factory.mktemp("ref") / "out"
            run = run_inprocess(capsys, [*SWEEP, *CHEAP, *extra, "--out", str(out)])
            run.check({0})
            cache[key] = points(out)
        return cache[key]

    return get


@pytest.mark.parametrize(
    "sig, extra",
    [
        (signal.SIGTERM, ["--workers", "2"]),
        (signal.SIGKILL, ["--workers", "1", "--direction", "both", "--seed", "3"]),
    ],
    ids=["sigterm", "sigkill-seeded-both"],
)
def test_killed_at_random_point_resumes_identical(
    tmp_path, capsys, monkeypatch, reference, sig, extra
):
    rng = random.Random(SEED + sig)
    delay = rng.uniform(1.5, 5.0)
    argv = [*SWEEP, *CHEAP, *extra, "--out", "out"]
    proc = start(argv, tmp_path)
    time.sleep(delay)
    kill(proc, sig)
    _, err = proc.communicate(timeout=60)
    assert "Traceback" not in err, f"seed {SEED}, {sig.name} after {delay:.2f} s:\n{err}"
    monkeypatch.chdir(tmp_path)
    run = run_inprocess(capsys, [*argv, "--resume"])
    run.check({0})
    got = points(tmp_path / "out")
    assert got == reference(capsys, extra), (
        f"resumed records differ from an uninterrupted run (seed {SEED}, {sig.name} after "
        f"{delay:.2f} s){run!r}"
    )


def _check_resume_of_other_computation(capsys, tmp_path, first, second, fresh):
    """``first`` into out, then ``second --resume`` into it: refused (2) or recomputed as
    ``fresh`` (a run into an empty folder)."""
    out = str(tmp_path / "out")
    run_inprocess(capsys, [*first, "--out", out]).check({0})
    run = run_inprocess(capsys, [*second, "--out", out, "--resume"]).check({0, 2})
    if run.code == 0:
        expected_out = str(tmp_path / "fresh")
        run_inprocess(capsys, [*fresh, "--out", expected_out]).check({0})
        assert points(out) == points(expected_out), (
            "--resume reused records of another computation" + repr(run)
        )


SMALL = ["--param", "Omega", "--values", "1:2:3", "--transient", "2", "--periods", "3"]
SMALL += ["--steps", "32", "--workers", "1"]


def test_resume_after_model_equations_edited(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("GEARCTL_COMPILE", "0")
    model = tmp_path / "m.toml"
    model.write_text(WANG)
    first = ["sweep", str(model), *SMALL]
    run_inprocess(capsys, [*first, "--out", str(tmp_path / "out")]).check({0})
    model.write_text(WANG.replace('v = "F + u - 2*zeta*v', 'v = "F + u - 3*zeta*v'))
    run = run_inprocess(capsys, [*first, "--out", str(tmp_path / "out"), "--resume"])
    run.check({0, 2})
    if run.code == 0:
        run_inprocess(capsys, [*first, "--out", str(tmp_path / "fresh")]).check({0})
        assert points(tmp_path / "out") == points(tmp_path / "fresh"), (
            "--resume reused records computed with the old equations" + repr(run)
        )


def test_resume_with_different_set(tmp_path, capsys):
    first = ["sweep", "wang2017", *SMALL, "--set", "Fm=0.05"]
    second = ["sweep", "wang2017", *SMALL, "--set", "Fm=0.1"]
    _check_resume_of_other_computation(capsys, tmp_path, first, second, second)


def test_resume_with_different_options(tmp_path, capsys):
    first = ["sweep", "wang2017", *SMALL]
    second = ["sweep", "wang2017", *SMALL, "--period-tol", "1e-3"]
    _check_resume_of_other_computation(capsys, tmp_path, first, second, second)


def test_checkpoint_line_json_but_not_a_record(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["sweep", "wang2017", *SMALL, "--out", str(out)]
    run_inprocess(capsys, argv).check({0})
    expected = points(out)
    lines = (out / "sweep.jsonl").read_text().splitlines()
    for bad in ("42", '{"chain": "up"}', "[1, 2]", '{"chain": "up", "index": "x"}'):
        (out / "sweep.jsonl").write_text("\n".join([lines[0], bad, *lines[2:]]) + "\n")
        run = run_inprocess(capsys, [*argv, "--resume"]).check({0, 2})
        if run.code == 0:
            assert points(out) == expected, f"checkpoint line {bad!r}" + repr(run)


def test_rerun_without_resume_keeps_finished_records(tmp_path, capsys, monkeypatch):
    argv = [*SWEEP, *CHEAP, "--workers", "1", "--out", "out"]
    monkeypatch.chdir(tmp_path)
    run_inprocess(capsys, argv).check({0})
    finished = records(tmp_path / "out")
    proc = start(argv, tmp_path)  # the same sweep again, without --resume, killed early:
    deadline = time.monotonic() + 40  # as soon as it has touched the checkpoint
    while proc.poll() is None and records(tmp_path / "out") == finished:
        if time.monotonic() > deadline:
            break
        time.sleep(0.05)
    kill(proc)
    proc.communicate(timeout=60)
    lost = finished - records(tmp_path / "out")
    assert not lost, (
        f"a rerun without --resume destroyed {len(lost)} of {len(finished)} finished records"
    )


def test_second_writer_is_locked_out(tmp_path, capsys):
    # long enough (about 2000 x 2000 periods) that the first is still writing when the second starts
    argv = [*SWEEP[:-1], "0.6:2.4:2000", "--transient", "2000", "--periods", "10", "--steps", "64"]
    argv += ["--workers", "1", "--out", "out"]
    first = start(argv, tmp_path)
    try:
        deadline = time.monotonic() + 60
        while not (tmp_path / "out" / "sweep.jsonl").exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert first.poll() is None, "the first sweep ended before the second could start"
        run = run_subprocess([*argv, "--resume"], tmp_path, timeout=60)
        run.check({2})
    finally:
        kill(first)
        first.communicate(timeout=60)


@pytest.mark.parametrize(
    "argv",
    [
        ["simulate", "wang2017", "--transient", "0", "--periods", "400000", "--steps", "64"],
        [*SWEEP[:-1], "0.6:2.4:400", "--transient", "3000", "--workers", "2", "--out", "out"],
    ],
    ids=["simulate", "sweep-threads"],
)
def test_sigint_gives_one_error_line(tmp_path, argv):
    proc = start(argv, tmp_path, subprocess_env())
    time.sleep(5.0)
    kill(proc, signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=60)
    except Exception:
        kill(proc)
        raise
    lines = [line for line in err.splitlines() if line.strip()]
    msg = f"\n  argv: {argv}\n  exit: {proc.returncode}\n  stderr:\n{err[-3000:]}"
    assert "Traceback" not in err, msg
    if proc.returncode != 0:
        assert proc.returncode in (1, 2, 130), msg
        assert len(lines) == 1 and lines[0].startswith("error: "), msg
