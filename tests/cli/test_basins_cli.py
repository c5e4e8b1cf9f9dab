"""``gearctl basins``: the JSON contract against the Python API and an independent SciPy
integration, the text table, every bad --grid, the files of --out, --resume, the figures."""

import json

import numpy as np
import pytest
from conftest import json_output, run, wang_rhs
from matplotlib.image import imread
from scipy.integrate import solve_ivp

import gearctl
from gearctl import plots

# wang2017 between its two folds: two stable period-1 responses (the brief's example point)
POINT = {"Omega": 0.7, "eps": 0.2, "Fm": 0.1, "Fah": 0.1, "zeta": 0.05}
SETS = [a for k, v in POINT.items() for a in ("--set", f"{k}={v}")]
GRID = ["--grid", "x=-3:3:9", "--grid", "v=-3:3:7"]
RUN = ["--transient", "100", "--periods", "16"]
ARGV = ["basins", "wang2017", *SETS, *GRID, *RUN]


@pytest.fixture(scope="module")
def api(wang):
    """The same call through the Python API (one thread; the CLI runs two)."""
    grid = (("x", np.linspace(-3, 3, 9)), ("v", np.linspace(-3, 3, 7)))
    return gearctl.basins(wang, POINT, grid, transient=100, periods=16, workers=1)


@pytest.fixture(scope="module")
def cli(tmp_path_factory):
    """``gearctl basins ... --json --out DIR`` (two threads): the JSON and the folder."""
    folder = tmp_path_factory.mktemp("basins")
    return json_output([*ARGV, "--workers", "2", "--json", "--out", str(folder)]), folder


def test_json_fields_and_shapes(cli):
    data, _ = cli
    assert {"grid", "attractors", "labels", "elapsed_s"} <= set(data)
    assert [g["name"] for g in data["grid"]] == ["x", "v"]
    np.testing.assert_array_equal(data["grid"][0]["values"], np.linspace(-3, 3, 9))
    np.testing.assert_array_equal(data["grid"][1]["values"], np.linspace(-3, 3, 7))
    labels = np.array(data["labels"])
    assert labels.shape == (7, 9)  # rows over v (the second --grid), columns over x
    assert data["computed"] == 63 and data["reused"] == 0 and data["success"]
    assert data["elapsed_s"] > 0
    found = data["attractors"]
    assert [a["label"] for a in found] == ["P1-a", "P1-b"]
    for k, a in enumerate(found):
        assert {"label", "kind", "period", "state0", "multipliers", "fraction"} <= set(a)
        assert a["kind"] == "periodic" and a["period"] == 1 and a["stable"] is True
        assert len(a["state0"]) == 2
        mu = np.array(a["multipliers"])
        assert mu.shape == (2, 2)  # [[re, im], ...]: one pair per state
        assert np.all(np.hypot(mu[:, 0], mu[:, 1]) < 1)  # stable
        assert a["fraction"] == pytest.approx(np.mean(labels == k), abs=0)
        assert a["cells"] == int(np.sum(labels == k))
    assert labels.min() >= 0 and labels.max() == 1  # every cell settled; both basins seen


def test_json_labels_and_attractors_are_the_python_apis(cli, api):
    data, _ = cli
    np.testing.assert_array_equal(data["labels"], api.labels)
    assert [a["label"] for a in data["attractors"]] == [a.label for a in api.attractors]
    for got, want in zip(data["attractors"], api.attractors):
        np.testing.assert_allclose(got["state0"], want.state0, rtol=0, atol=1e-12)
        mu = np.array([complex(re, im) for re, im in got["multipliers"]])
        np.testing.assert_allclose(mu, want.multipliers, rtol=0, atol=1e-12)
        assert got["fraction"] == want.fraction


def test_attractors_are_fixed_points_of_the_period_map(cli, wang):
    """Each state0 returns onto itself after one period T = 2 pi / Omega (SciPy, tight)."""
    data, _ = cli
    T = 2 * np.pi / POINT["Omega"]
    p = wang.parameter_dict(wang.parameter_values(POINT))
    for a in data["attractors"]:
        sol = solve_ivp(
            wang_rhs, (0, T), a["state0"], args=tuple(p.values()), rtol=1e-12, atol=1e-13
        )
        np.testing.assert_allclose(sol.y[:, -1], a["state0"], rtol=0, atol=1e-7)


def test_interior_cells_reach_their_attractor_in_scipy(cli, wang):
    """A cell whose four neighbours share its label, integrated by SciPy for 60 periods, ends on
    the stroboscopic point of its own attractor (the multipliers' modulus 0.64 per period)."""
    data, _ = cli
    labels = np.array(data["labels"])
    xs, vs = (np.array(g["values"]) for g in data["grid"])
    T = 2 * np.pi / POINT["Omega"]
    p = tuple(wang.parameter_dict(wang.parameter_values(POINT)).values())
    targets = np.array([a["state0"] for a in data["attractors"]])
    for k in range(len(targets)):
        cell = next(
            (j, i)
            for j in range(1, labels.shape[0] - 1)
            for i in range(1, labels.shape[1] - 1)
            if labels[j, i] == k
            and labels[j - 1, i] == labels[j + 1, i] == labels[j, i - 1] == labels[j, i + 1] == k
        )
        z0 = [xs[cell[1]], vs[cell[0]]]
        sol = solve_ivp(wang_rhs, (0, 60 * T), z0, args=p, rtol=1e-10, atol=1e-12)
        dist = np.linalg.norm(targets - sol.y[:, -1], axis=1)
        assert np.argmin(dist) == k and dist[k] < 1e-6, (cell, dist)


def test_text_is_a_table_of_the_attractors_and_a_map_of_the_cells(capsys, cli):
    data, _ = cli
    code, out, err = run(capsys, *ARGV)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith("wang2017: basins over x x v, 9 x 7 cells, 63 computed + 0 reused")
    assert lines[1].split()[:4] == ["mark", "label", "kind", "period"]
    for k, a in enumerate(data["attractors"]):
        row = lines[2 + k].split()
        assert row[:5] == [str(k), a["label"], "periodic", "1", f"{a['fraction']:.1%}"]
        assert row[5] == "yes"
        mu = max(np.hypot(re, im) for re, im in a["multipliers"])
        assert float(row[6]) == pytest.approx(mu, rel=1e-3)
    top = next(i for i, line in enumerate(lines) if line.startswith("  cells (v down the rows"))
    cells = [line.split("|")[1] for line in lines[top + 1 : top + 8]]
    labels = np.array(data["labels"])
    assert cells == ["".join(str(k) for k in row) for row in labels[::-1]]  # the largest v on top


def test_out_writes_the_data_the_checkpoint_and_the_figures(cli):
    data, folder = cli
    names = {p.name for p in folder.iterdir()}
    assert {"basins.json", "basins.jsonl", "basins.png"} <= names
    assert {f"attractor_{a['label']}.png" for a in data["attractors"]} <= names
    back = gearctl.load(folder / "basins.json")
    assert type(back).__name__ == "BasinResult"
    np.testing.assert_array_equal(back.labels, data["labels"])
    assert [a.label for a in back.attractors] == [a["label"] for a in data["attractors"]]
    for name in ["basins.png"] + [f"attractor_{a['label']}.png" for a in data["attractors"]]:
        image = imread(folder / name)
        assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 400, name
        assert np.ptp(image[..., :3]) > 0.5, name  # not blank


def test_resume_reuses_the_checkpoint(capsys, cli):
    data, folder = cli
    code, out, _ = run(capsys, *ARGV, "--out", str(folder), "--resume", "--json")
    assert code == 0
    again = json.loads(out)
    assert again["computed"] == 0 and again["reused"] == 63
    assert again["labels"] == data["labels"]
    assert [a["label"] for a in again["attractors"]] == [a["label"] for a in data["attractors"]]
    for got, want in zip(again["attractors"], data["attractors"]):
        np.testing.assert_allclose(got["state0"], want["state0"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got["multipliers"], want["multipliers"], rtol=0, atol=1e-12)


def test_resume_finishes_an_interrupted_run(capsys, tmp_path):
    """300 columns x 2 rows are two blocks; with the second block's line removed, --resume
    computes that block only and ends with the labels of the uninterrupted run."""
    argv = ["basins", "wang2017", *SETS, "--grid", "x=-3:3:300", "--grid", "v=-1:1:2", *RUN]
    argv += ["--out", str(tmp_path), "--json", "--workers", "2"]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    full = json.loads(out)
    lines = (tmp_path / "basins.jsonl").read_text().splitlines(keepends=True)
    assert len(lines) == 3  # the header and one line per block
    (tmp_path / "basins.jsonl").write_text("".join(lines[:2]))
    code, out, _ = run(capsys, *argv, "--resume")
    assert code == 0
    resumed = json.loads(out)
    assert resumed["computed"] == 300 and resumed["reused"] == 300
    assert resumed["labels"] == full["labels"]
    assert [a["fraction"] for a in resumed["attractors"]] == [
        a["fraction"] for a in full["attractors"]
    ]


def test_resume_of_a_different_run_is_refused(capsys, cli):
    _, folder = cli
    argv = [*ARGV[:-3], "90", "--periods", "16", "--out", str(folder), "--resume"]  # transient 90
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1 and "transient" in err


BAD = [
    (["--grid", "x=-3:3", "--grid", "v=-3:3:7"], "argument --grid: expected NAME=START:STOP:COUNT"),
    (
        ["--grid", "x-3:3:9", "--grid", "v=-3:3:7"],
        "argument --grid: expected NAME=START:STOP:COUNT",
    ),
    (
        ["--grid", "x=a:3:9", "--grid", "v=-3:3:7"],
        "argument --grid: expected NAME=START:STOP:COUNT",
    ),
    (["--grid", "x=-3:3:2.5", "--grid", "v=-3:3:7"], "argument --grid: expected NAME="),
    (["--grid", "x=-3:3:1", "--grid", "v=-3:3:7"], "COUNT must be at least 2"),
    (["--grid", "x=3:3:9", "--grid", "v=-3:3:7"], "START and STOP must differ"),
    (
        ["--grid", "y=-3:3:9", "--grid", "v=-3:3:7"],
        "--grid y: not a state of wang2017 (states: x, v)",
    ),
    (
        ["--grid", "x=-3:3:9", "--grid", "x=-1:1:7"],
        "--grid: the two states must differ, got x twice",
    ),
    (["--grid", "x=-3:3:9"], "--grid: give exactly two"),
    (["--grid", "x=-3:3:9", "--grid", "v=-3:3:7", "--grid", "v=0:1:2"], "give exactly two"),
    (
        ["--grid", "x=-3:3:3000", "--grid", "v=-3:3:2000"],
        "exceed the limit 4,000,000 (basin_cells)",
    ),
    (["--grid", "x=-3:3:5000000", "--grid", "v=-3:3:7"], "COUNT: 5,000,000 initial states"),
    ([], "the following arguments are required: --grid"),
    ([*GRID, "--resume"], "--resume needs --out DIR"),
    ([*GRID, "--x0", "1,2,3"], "x0: expected 2 finite numbers"),
    ([*GRID, "--set", "Omega=-1"], "Omega"),
    ([*GRID, "--transient", "0"], "transient: expected a whole number >= 1"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[m for _, m in BAD])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run(capsys, "basins", "wang2017", *argv)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert message in err and "Traceback" not in err


def test_cells_that_settle_on_nothing_are_labelled_minus_1_with_a_warning(capsys, tmp_path):
    argv = ["basins", "wang2017", *SETS, *GRID, "--transient", "8", "--periods", "0"]
    code, out, err = run(capsys, *argv, "--json", "--out", str(tmp_path))
    assert code == 0  # -1 is a label of the answer
    data = json.loads(out)
    assert data["attractors"] == [] and np.all(np.array(data["labels"]) == -1)
    assert not data["success"] and data["unsettled_fraction"] == 1.0
    assert (
        err.startswith("warning: basins: 63 of 63 cells settled on nothing")
        and err.count("\n") == 1
    )
    fig = plots.basins_plot(gearctl.load(tmp_path / "basins.json"))
    texts = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert texts == ["settled on nothing (100%)"]


def _offsets(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    return {
        axis.get_major_formatter().get_offset() for a in fig.axes for axis in (a.xaxis, a.yaxis)
    }


def test_basin_figure_shows_the_labels_points_and_fractions(api):
    fig = plots.basins_plot(api)
    ax = fig.axes[0]
    mesh = ax.collections[0]
    np.testing.assert_array_equal(
        np.asarray(mesh.get_array()).reshape(api.labels.shape), api.labels + 1
    )
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == [f"{a.label}: period 1 ({a.fraction:.0%})" for a in api.attractors] + [
        "Poincare points x(kT)"
    ]
    points = [line for line in ax.lines if line.get_marker() == "o"]
    assert len(points) == len(api.attractors)
    for line, a in zip(points, api.attractors):
        np.testing.assert_array_equal(line.get_xydata(), a.samples.T)
    colours = mesh.get_cmap().colors
    assert len(set(colours)) == len(api.attractors) + 1  # one per attractor, and the -1 grey
    assert ax.get_xlabel() == "x at t = 0" and ax.get_ylabel() == "v at t = 0"
    assert _offsets(fig) == {""}


def test_attractor_portrait_is_the_shooting_orbit(api, tmp_path):
    a = api.attractors[0]
    fig = plots.attractor_phase_plot(api, a.label)
    ax = fig.axes[0]
    orbit = next(line for line in ax.lines if line.get_linestyle() == "-")
    np.testing.assert_array_equal(orbit.get_xydata(), a.orbit.x.T)
    moduli = ", ".join(f"{m:.4g}" for m in np.sort(np.abs(a.multipliers))[::-1])
    assert (
        ax.get_title()
        == f"wang2017: P1-a, period 1, {a.fraction:.0%} of the cells\n|mu| = {moduli}"
    )
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x", "v")
    assert _offsets(fig) == {""}
    # read back from a file: no orbit, the Poincare points only
    api.save(tmp_path / "b.json")
    back = gearctl.load(tmp_path / "b.json")
    ax = plots.attractor_phase_plot(back, a.label).axes[0]
    assert [line.get_marker() for line in ax.lines] == ["o"]
    with pytest.raises(gearctl.InputError, match="no attractor 'P2-a' .attractors: P1-a, P1-b"):
        plots.attractor_phase_plot(api, "P2-a")


def test_scheduler_gives_the_same_labels(capsys, cli):
    distributed = pytest.importorskip("distributed")
    data, _ = cli
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0"
    ) as cluster:
        code, out, err = run(capsys, *ARGV, "--scheduler", cluster.scheduler_address, "--json")
    assert code == 0, err
    remote = json.loads(out)
    assert remote["labels"] == data["labels"]
    for got, want in zip(remote["attractors"], data["attractors"]):
        assert {k: v for k, v in got.items() if k != "elapsed_s"} == want


def test_basin_figure_widens_to_show_points_outside_the_grid(api):
    import dataclasses

    far = dataclasses.replace(api.attractors[0], samples=np.array([[5.0], [-6.0]]))
    fig = plots.basins_plot(dataclasses.replace(api, attractors=(far, *api.attractors[1:])))
    ax = fig.axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 == -3.375 and x1 > 5 and y0 < -6 and y1 == 3.5  # half a cell beyond the grid
    assert plots.basins_plot(api).axes[0].get_xlim() == (-3.375, 3.375)


def test_a_finished_checkpoint_is_not_overwritten_without_resume(capsys, cli):
    _, folder = cli
    before = (folder / "basins.jsonl").read_text()
    code, out, err = run(capsys, *ARGV, "--out", str(folder))
    assert code == 2 and out == ""
    assert err.startswith("error: checkpoint: ") and err.count("\n") == 1
    assert (folder / "basins.jsonl").read_text() == before
