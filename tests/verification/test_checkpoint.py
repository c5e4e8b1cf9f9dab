"""The sweep checkpoint (issue 14): a fingerprint of the model's content and every option, a lock against
a second writer, no silent destruction of finished records, one-line errors for damaged lines; the
perturbations bounded (tiny bounds, admissible ranges) and a lost dask scheduler."""

import hashlib
import time

import numpy as np
import pytest

from gearctl.cli import main
from gearctl.errors import InputError, NumericalError
from gearctl.model.files import load_model
from gearctl.sweeps import perturbed_parameters, sweep
from gearctl.sweeps.checkpoint import Checkpoint
from gearctl.sweeps.noise import value_generator

TINY = dict(transient=4, periods=4, steps_per_period=32)
VALUES = [1.0, 1.4, 1.8]


def _toml(tmp_path, name, old=None, new=None):
    """A copy of wang2017's model file, ``old`` replaced by ``new``."""
    text = _source("wang2017")
    if old is not None:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def _source(name):
    from pathlib import Path

    import gearctl

    return (Path(gearctl.__file__).parent.parent / "models" / f"{name}.toml").read_text()


def _one_line(err):
    text = str(err.value)
    assert "\n" not in text and "--" not in text
    return text


# -- the fingerprint -----------------------------------------------------------------------------
def test_resume_refuses_a_checkpoint_of_edited_equations(tmp_path):
    path = tmp_path / "sweep.jsonl"
    first = load_model(str(_toml(tmp_path, "a")))
    sweep(first, "Omega", VALUES, checkpoint=path, **TINY)
    edited = load_model(
        str(_toml(tmp_path, "b", 'v = "F + u - 2*zeta*v', 'v = "F + u - 2.5*zeta*v'))
    )
    assert edited.name == first.name and edited.defaults == first.defaults
    with pytest.raises(InputError, match="different sweep") as err:
        sweep(edited, "Omega", VALUES, checkpoint=path, resume=True, **TINY)
    assert "model content" in _one_line(err)
    again = sweep(first, "Omega", VALUES, checkpoint=path, resume=True, **TINY)
    assert again.reused == 3 and again.computed == 0


def test_resume_refuses_other_parameters_seed_noise_or_backlash(wang, tmp_path):
    path = tmp_path / "sweep.jsonl"
    sweep(wang, "Omega", VALUES, {"zeta": 0.05}, checkpoint=path, **TINY)
    cases = [
        (dict(params={"zeta": 0.06}), "params.zeta"),
        (
            dict(params={"zeta": 0.05}, stochastic="model", seed=1),
            "options.seed, options.stochastic",
        ),
        (dict(params={"zeta": 0.05}, transient=5), "options.transient"),
    ]
    for kwargs, what in cases:
        with pytest.raises(InputError, match="different sweep") as err:
            sweep(wang, "Omega", VALUES, checkpoint=path, resume=True, **{**TINY, **kwargs})
        assert what in _one_line(err)
    with pytest.raises(InputError, match="model content"):
        sweep(
            wang.with_backlash("smooth"),
            "Omega",
            VALUES,
            {"zeta": 0.05},
            checkpoint=path,
            resume=True,
            **TINY,
        )


def test_cli_two_sweeps_with_different_set_share_one_out(tmp_path, capsys):
    args = ["sweep", "wang2017", "--param", "Omega", "--values", "1:2:3", "--transient", "4"]
    args += ["--periods", "4", "--steps", "32", "--out", str(tmp_path), "--json"]
    assert main([*args, "--set", "zeta=0.05"]) == 0
    capsys.readouterr()
    assert main([*args, "--set", "zeta=0.06", "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "params.zeta" in err and len(err.strip().splitlines()) == 1


# -- no silent destruction, the lock -----------------------------------------------------------
def test_a_new_run_refuses_a_checkpoint_with_finished_records(wang, tmp_path):
    path = tmp_path / "sweep.jsonl"
    sweep(wang, "Omega", VALUES, checkpoint=path, **TINY)
    before = path.read_bytes()
    with pytest.raises(InputError, match=r"holds 3 finished records \(refused") as err:
        sweep(wang, "Omega", VALUES, checkpoint=path, transient=5, periods=4)
    assert "resume=True" in _one_line(err) and "not replaced" in str(err.value)
    assert path.read_bytes() == before  # untouched
    path.write_text(before.decode().splitlines()[0] + "\n")  # a header alone: nothing to lose
    res = sweep(wang, "Omega", VALUES, checkpoint=path, transient=5, periods=4)
    assert res.computed == 3 and len(path.read_text().splitlines()) == 4


def test_a_second_writer_is_refused(wang, tmp_path, capsys):
    path = tmp_path / "sweep.jsonl"
    holder = Checkpoint(path, {"model": "other"})
    try:
        with pytest.raises(InputError, match="another sweep is writing") as err:
            sweep(wang, "Omega", VALUES, checkpoint=path, **TINY)
        assert str(tmp_path) in _one_line(err)
        code = main(
            ["sweep", "wang2017", "--param", "Omega", "--values", "1:2:3", "--out", str(tmp_path)]
        )
        err = capsys.readouterr().err
        assert code == 2 and "another sweep is writing" in err
        assert len(err.strip().splitlines()) == 1
    finally:
        holder.close()
    assert sweep(wang, "Omega", VALUES, checkpoint=path, **TINY).computed == 3  # released


# -- damaged lines -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "line, at",
    [("[1, 2]", 3), ('{"chain": "up"}', 3), ("42", 3), ("{not json", 3), ('{"x": 1}', 5)],
)
def test_a_line_that_is_not_a_record_is_one_error_naming_file_and_line(wang, tmp_path, line, at):
    path = tmp_path / "sweep.jsonl"
    sweep(wang, "Omega", VALUES, checkpoint=path, **TINY)
    lines = path.read_text().splitlines()
    lines.insert(at - 1, line)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=rf"{path.name} line {at} is not") as err:
        sweep(wang, "Omega", VALUES, checkpoint=path, resume=True, **TINY)
    _one_line(err)


def test_a_record_with_bad_contents_is_one_error(wang, tmp_path):
    path = tmp_path / "sweep.jsonl"
    sweep(wang, "Omega", VALUES, checkpoint=path, **TINY)
    lines = path.read_text().splitlines()
    lines[2] = lines[2].replace('"states": [', '"states": "x", "was": [', 1)
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"line 3 is not a sweep record"):
        sweep(wang, "Omega", VALUES, checkpoint=path, resume=True, **TINY)


def test_cli_damaged_checkpoint_is_one_line(tmp_path, capsys):
    args = ["sweep", "wang2017", "--param", "Omega", "--values", "1:2:3", "--transient", "4"]
    args += ["--periods", "4", "--steps", "32", "--out", str(tmp_path), "--json"]
    assert main(args) == 0
    path = tmp_path / "sweep.jsonl"
    lines = path.read_text().splitlines()
    path.write_text("\n".join([lines[0], '{"a": 1}', *lines[1:]]) + "\n")
    capsys.readouterr()
    assert main([*args, "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "line 2" in err and len(err.strip().splitlines()) == 1


# -- perturbations -------------------------------------------------------------------------------
def test_seeded_draws_are_those_of_gearctl_main():
    """The draws of gearctl before the bounded sampler (hash taken on main): unchanged bit for bit."""
    h = hashlib.sha256()
    for seed in range(20):
        rng = np.random.default_rng([seed, 3, 1, 0])
        table = [(0.01, 0.04), (0.01, 0.005), (5e-6, 2e-5)]
        P = perturbed_parameters(np.array([0.04, 0.08, 1.2, 0.05]), table, [0, 1, 2], 200, rng)
        h.update(P.tobytes())
    assert h.hexdigest() == "42edd7bff7faab0e60ed94e7dc5b9abdcd57970f8851e2647c1bf99ee8992c20"


@pytest.mark.parametrize("bound", [1e-300, 1e-8, 1e-3, 0.05])
def test_a_tiny_bound_is_sampled_in_bounded_time_strictly_inside(bound):
    rng = np.random.default_rng(1)
    t = time.perf_counter()
    P = perturbed_parameters(np.array([0.08]), [(1.0, bound)], [0], 5000, rng)
    assert time.perf_counter() - t < 2.0
    d = P[0] - 0.08
    assert np.isfinite(d).all() and (np.abs(P[0] - 0.08) <= bound).all()
    if bound >= 1e-3:  # resolvable: the draws fill the interval, symmetric
        assert np.abs(d).max() > 0.9 * bound and abs(d.mean()) < 0.1 * bound


def test_cli_tiny_noise_bound_finishes(tmp_path, capsys):
    code = main(
        [
            "sweep",
            "wang2017",
            "--param",
            "Omega",
            "--values",
            "1:2:3",
            "--noise",
            "eps=1,1e-300",
            "--transient",
            "4",
            "--periods",
            "4",
            "--json",
        ]
    )
    assert code in (0, 1)


@pytest.mark.parametrize(
    "spec", [(0.01, 0.0), (0.01, -1.0), (0.01, float("inf")), (0.01, float("nan"))]
)
def test_a_bound_not_positive_and_finite_is_refused(wang, spec):
    with pytest.raises(InputError, match="stochastic eps: sigma and bound must be positive") as err:
        sweep(wang, "Omega", [1.0], stochastic={"eps": spec}, **TINY)
    _one_line(err)


def test_noise_is_clipped_to_the_admissible_range(wang):
    """zeta = 0.001 +- 0.04 would make the damping negative in some periods: clipped at 0, never below."""
    from gearctl.sweeps import SweepPlan

    options = dict(
        transient=200,
        periods=100,
        steps_per_period=32,
        start="carry",
        direction="up",
        seed=5,
        max_period=32,
        period_tol=1e-6,
        chaos_tol=2e-3,
    )
    table = {"zeta": (0.01, 0.04), "Omega": (0.5, 1.0)}
    plan = SweepPlan.build(wang, "zeta", [0.001, 0.2], {"Omega": 0.6}, None, options, table)
    low, high = plan.parameters("up", 0, 0), plan.parameters("up", 0, 1)
    z, om = wang.parameter_names.index("zeta"), wang.parameter_names.index("Omega")
    assert low[z].min() == 0.0 and (low[z] == 0.0).sum() > 10  # clipped at the minimum
    assert (low[om] > 0).all() and (low[om] == np.nextafter(0.0, 1.0)).any()  # strict: above 0
    for i, P in ((0, low), (1, high)):  # the draws themselves are unchanged, only clipped
        p = plan.base.copy()
        p[z] = plan.values[i]
        raw = perturbed_parameters(
            p, list(table.values()), [z, om], 300, value_generator(5, i, "up", 0)
        )
        np.testing.assert_array_equal(P[z], np.clip(raw[z], 0.0, None))
    np.testing.assert_array_equal(high[z], raw[z])  # zeta = 0.2 +- 0.04: nothing to clip
    res = sweep(wang, "zeta", [0.001, 0.2], {"Omega": 0.6}, stochastic=table, seed=5, **TINY)
    assert len(res.points) == 2


# -- a lost dask scheduler ---------------------------------------------------------------------
def test_a_lost_scheduler_is_one_error_and_keeps_the_finished_records(wang, tmp_path):
    distributed = pytest.importorskip("distributed")
    path = tmp_path / "sweep.jsonl"
    args = dict(stochastic="model", seed=3, transient=8, periods=6, steps_per_period=32)
    values = np.linspace(1.0, 2.0, 4)
    cluster = distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    )
    calls = []

    def kill_after_two_rounds(done, total):
        calls.append(done)
        if done >= 2:
            cluster.close()

    with pytest.raises(NumericalError, match="scheduler: the dask cluster failed mid-run") as err:
        sweep(
            wang,
            "Omega",
            values,
            checkpoint=path,
            scheduler=cluster.scheduler_address,
            progress=kill_after_two_rounds,
            **args,
        )
    assert "\n" not in str(err.value) and "resume=True" in str(err.value)
    assert len(path.read_text().splitlines()) == 3  # header + the two finished values
    resumed = sweep(wang, "Omega", values, checkpoint=path, resume=True, **args)
    whole = sweep(wang, "Omega", values, **args)
    assert resumed.reused == 2 and resumed.computed == 2
    for a, b in zip(whole.points, resumed.points):
        np.testing.assert_array_equal(a.poincare, b.poincare)
        assert a.rms == b.rms and np.array_equal(a.exponents, b.exponents)
