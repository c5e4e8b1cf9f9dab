"""``gearctl map``: the JSON contract against the Python API and per-cell simulations, the
text map, bad input, the files of --out, --resume, --start follow, --curves."""

import json

import numpy as np
import pytest
from conftest import json_output, run
from matplotlib.image import imread

import gearctl
from gearctl.global_dynamics import map_curves

OMEGA, FM = np.linspace(0.5, 2.5, 5), np.linspace(0.05, 0.15, 3)
RUN = ["--transient", "300", "--periods", "64", "--steps", "64"]
ARGV = ["map", "wang2017", "--param", "Omega", "--values", "0.5:2.5:5"]
ARGV += ["--param2", "Fm", "--values2", "0.05:0.15:3", *RUN]
OPTIONS = {"transient": 300, "periods": 64, "steps_per_period": 64}


@pytest.fixture(scope="module")
def api(wang):
    """The same map through the Python API (one thread; the CLI runs two)."""
    return gearctl.parameter_map(wang, ("Omega", OMEGA), ("Fm", FM), **OPTIONS, workers=1)


@pytest.fixture(scope="module")
def cli(tmp_path_factory):
    """``gearctl map ... --json --out DIR`` (two threads): the JSON and the folder."""
    folder = tmp_path_factory.mktemp("map")
    return json_output([*ARGV, "--workers", "2", "--json", "--out", str(folder)]), folder


def test_json_fields_and_shapes(cli):
    data, _ = cli
    assert {"param", "values", "param2", "values2", "period", "lyapunov", "rms", "kind"} <= set(
        data
    )
    assert (data["param"], data["param2"], data["start"]) == ("Omega", "Fm", "fresh")
    np.testing.assert_array_equal(data["values"], OMEGA)
    np.testing.assert_array_equal(data["values2"], FM)
    for key in ("period", "lyapunov", "rms", "kind"):
        assert np.array(data[key]).shape == (3, 5), key  # rows over Fm, columns over Omega
    assert data["computed"] == 15 and data["reused"] == 0 and data["success"]
    assert data["elapsed_s"] > 0 and data["model"] == "wang2017"
    assert {k: data["options"][k] for k in OPTIONS} == OPTIONS
    assert "curves" not in data  # only with --curves


def test_json_is_the_python_apis_map(cli, api):
    data, _ = cli
    np.testing.assert_array_equal(data["period"], api.period)
    np.testing.assert_array_equal(data["kind"], api.kind)
    np.testing.assert_allclose(data["rms"], api.rms, rtol=0, atol=0)
    np.testing.assert_allclose(data["lyapunov"], api.lyapunov, rtol=0, atol=0)


def test_every_cell_is_a_simulation_from_rest(cli, wang):
    """Each cell: the RMS of a simulation with the same settings, and its Poincare samples
    repeat after the period reported (and after no shorter one)."""
    data, _ = cli
    period = np.array(data["period"])
    assert set(period.ravel()) == {1, 2}  # a period-2 response among period-1 ones
    for j, fm in enumerate(FM):
        for i, om in enumerate(OMEGA):
            sim = gearctl.simulate(wang, {"Omega": om, "Fm": fm}, **OPTIONS)
            assert data["rms"][j][i] == pytest.approx(sim.rms, rel=1e-12)
            p, pts = period[j, i], sim.poincare
            scale = np.abs(pts).max()
            assert np.abs(pts[:, p:] - pts[:, :-p]).max() < 1e-6 * scale, (om, fm)
            for q in range(1, p):
                assert np.abs(pts[:, q:] - pts[:, :-q]).max() > 1e-3 * scale, (om, fm, q)
            assert data["kind"][j][i] == "periodic" and data["lyapunov"][j][i] < 0


def test_text_is_one_character_per_cell(capsys, cli):
    data, _ = cli
    code, out, err = run(capsys, *ARGV)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith("wang2017: Omega x Fm map, 5 x 3 cells, fresh start, 15 computed")
    rows = [line.split("|")[1] for line in lines[3:6]]
    assert rows == ["".join(str(p) for p in row) for row in data["period"][::-1]]  # Fm up


def test_out_writes_the_data_the_checkpoint_and_the_figures(cli):
    data, folder = cli
    names = {p.name for p in folder.iterdir()}
    assert {"map.json", "map.jsonl", "map_period.png", "map_lyapunov.png"} <= names
    back = gearctl.load(folder / "map.json")
    assert type(back).__name__ == "ParameterMap"
    np.testing.assert_array_equal(back.period, data["period"])
    np.testing.assert_array_equal(back.rms, data["rms"])
    for name in ("map_period.png", "map_lyapunov.png"):
        image = imread(folder / name)
        assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 400, name
        assert np.ptp(image[..., :3]) > 0.5, name


def test_resume_reuses_the_checkpoint(capsys, cli, tmp_path):
    data, folder = cli
    code, out, _ = run(capsys, *ARGV, "--out", str(folder), "--resume", "--json")
    assert code == 0
    again = json.loads(out)
    assert again["computed"] == 0 and again["reused"] == 15
    for key in ("period", "kind", "rms", "lyapunov"):
        assert again[key] == data[key], key
    # an interrupted run: the checkpoint without its last 6 cells
    lines = (folder / "map.jsonl").read_text().splitlines(keepends=True)
    assert len(lines) == 16  # the header and one line per cell
    (tmp_path / "map.jsonl").write_text("".join(lines[:10]))
    code, out, _ = run(capsys, *ARGV, "--out", str(tmp_path), "--resume", "--json")
    assert code == 0
    resumed = json.loads(out)
    assert resumed["computed"] == 6 and resumed["reused"] == 9
    for key in ("period", "kind", "rms", "lyapunov"):
        assert resumed[key] == data[key], key


def test_follow_carries_the_state_along_each_row(capsys, wang, api):
    code, out, _ = run(capsys, *ARGV, "--start", "follow", "--json", "--workers", "2")
    assert code == 0
    data = json.loads(out)
    assert data["start"] == "follow"
    ref = gearctl.parameter_map(
        wang, ("Omega", OMEGA), ("Fm", FM), start="follow", **OPTIONS, workers=1
    )
    np.testing.assert_array_equal(data["period"], ref.period)
    np.testing.assert_allclose(data["rms"], ref.rms, rtol=0, atol=0)
    # the first cell of each row starts from rest, as in the fresh map
    np.testing.assert_allclose(np.array(data["rms"])[:, 0], api.rms[:, 0], rtol=0, atol=0)


def test_curves_are_the_continuations(capsys, tmp_path, wang):
    argv = ["map", "wang2017", "--param", "Omega", "--values", "0.5:2.5:5", "--param2", "Fm"]
    argv += ["--values2", "0.05:0.15:3", "--transient", "20", "--periods", "8", "--steps", "32"]
    code, out, err = run(capsys, *argv, "--curves", "--json", "--out", str(tmp_path))
    assert code == 0, err
    data = json.loads(out)
    assert data["curves_message"] == "ok"
    ref = map_curves(wang, ("Omega", OMEGA), ("Fm", FM))
    assert [c["type"] for c in data["curves"]] == [c.type for c in ref.curves]
    assert {"LP", "PD"} <= {c["type"] for c in data["curves"]}
    for got, want in zip(data["curves"], ref.curves):
        np.testing.assert_allclose(got["points"], np.reshape(want.points, (-1, 2)), atol=1e-9)
        for omega, fm in got["points"]:
            assert 0.5 <= omega <= 2.5 and 0.05 <= fm <= 0.15
    for name in ("map_period.png", "map_lyapunov.png"):
        assert (tmp_path / name).stat().st_size > 10_000


BAD = [
    (["--resume"], "--resume needs --out DIR"),
    (["--set", "Omega=1"], "--set Omega: Omega is mapped"),
    (["--curves-at", "0.1"], "--curves-at needs --curves"),
    (["--values", "1:2"], "argument --values: expected START:STOP:COUNT"),
    (["--values", "1"], "values: a map needs at least 2 values of Omega, got 1"),
    (["--param", "nope"], "has no parameter 'nope'"),
    (["--param2", "Omega"], "param2: 'Omega' is the first parameter too"),
    (["--start", "up"], "argument --start: invalid choice"),
    (["--values", "0:1:3000", "--values2", "0:1:2000"], "exceed the limit 4,000,000 (map_cells)"),
    (["--x0", "1,2,3"], "x0: expected 2 finite numbers"),
    (["--transient", "-1"], "argument --transient: expected a whole number >= 0"),
    (["--workers", "0"], "workers: expected a whole number >= 1"),
]


@pytest.mark.parametrize("extra, message", BAD, ids=[m for _, m in BAD])
def test_bad_input_is_one_line_and_exit_2(capsys, extra, message):
    argv = ["map", "wang2017", "--param", "Omega", "--values", "0.5:2.5:5"]
    argv += ["--param2", "Fm", "--values2", "0.05:0.15:3", "--transient", "2", "--periods", "2"]
    code, out, err = run(capsys, *argv, *extra)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert message in err and "Traceback" not in err


def test_required_options(capsys):
    code, out, err = run(capsys, "map", "wang2017", "--param", "Omega", "--values", "0.5:2.5:5")
    assert code == 2 and out == ""
    assert "the following arguments are required: --param2, --values2" in err


def test_scheduler_gives_the_same_map(capsys, cli):
    distributed = pytest.importorskip("distributed")
    data, _ = cli
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0"
    ) as cluster:
        code, out, err = run(capsys, *ARGV, "--scheduler", cluster.scheduler_address, "--json")
    assert code == 0, err
    remote = json.loads(out)
    for key in ("period", "kind", "rms", "lyapunov"):
        assert remote[key] == data[key], key
