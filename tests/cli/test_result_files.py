"""``gearctl.load`` gives back the right result for every data file the CLI writes."""

import json

import numpy as np
import pytest

import gearctl
from gearctl.cli import main

RUNS = {
    "simulate": (
        ["simulate", "wang2017", "--transient", "5", "--periods", "3"],
        {"simulation.json": "SimulationResult"},
    ),
    "sweep": (
        ["sweep", "wang2017", "--param", "Omega", "--values", "1.0:1.2:3"]
        + ["--transient", "5", "--periods", "8", "--steps", "32", "--workers", "1"],
        {"sweep.json": "SweepResult"},
    ),
    "map": (
        ["map", "wang2017", "--param", "Omega", "--values", "1.0:1.2:3", "--param2", "Fm"]
        + ["--values2", "0.1,0.2", "--transient", "5", "--periods", "8", "--steps", "32"],
        {"map.json": "ParameterMap"},
    ),
    "basins": (
        ["basins", "wang2017", "--set", "Omega=0.7", "--grid", "x=-1:1:3", "--grid", "v=-1:1:2"]
        + ["--transient", "40", "--periods", "8", "--workers", "1"],
        {"basins.json": "BasinResult"},
    ),
    "orbit": (["orbit", "wang2017"], {"orbit.json": "PeriodicOrbit"}),
    "continue": (
        ["continue", "wang2017", "--param", "Omega", "--values", "2.5:2.3", "--sweep", "0"]
        + ["--param2", "zeta", "--values2", "0.05,0.06"],
        {"branch.json": "Branch", "curves.json": "Curves"},
    ),
    "harmonic": (
        ["harmonic", "wang2017", "--param", "Omega", "--values", "2.5:2.3", "--harmonics", "6"]
        + ["--sweep", "3"],
        {
            "harmonic.json": "HarmonicBranch",
            "branch.json": "Branch",
            "branch_shooting.json": "Branch",
        },
    ),
    "control": (
        ["control", "wang2017", "--method", "dlqr", "--periods", "20"],
        {"control.json": "ControlResult", "gains.json": "Gains"},
    ),
    "stability": (
        ["stability", "zajicek2017", "--param", "Omega", "--values", "1:2:3"]
        + ["--param2", "kappa", "--values2", "0:1:3"],
        {"stability.json": "StabilityChart"},
    ),
    "steady": (["steady", "zajicek2017"], {"steady.json": "SteadyState"}),
    "stiffness": (
        ["stiffness", "--z1", "20", "--z2", "40", "--module", "2", "--face-width", "10"],
        {"stiffness.json": "MeshStiffness"},
    ),
    "derive": (["derive", "four-dof"], {"four-dof.toml": "Model"}),
}


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (np.isnan(a) and np.isnan(b))
    return a == b


@pytest.mark.parametrize("command", RUNS)
def test_every_file_loads_back_as_its_result(command, tmp_path, capsys):
    argv, files = RUNS[command]
    assert main([*argv, "--out", str(tmp_path)]) in (0, 1)
    capsys.readouterr()
    for name, type_name in files.items():
        back = gearctl.load(tmp_path / name)
        assert type(back).__name__ == type_name, name
        if name.endswith(".json"):  # what it writes again is what was written
            data = json.loads((tmp_path / name).read_text())["data"]
            assert _same(back.to_dict(), data), name


def test_a_file_that_is_not_a_result_is_refused(tmp_path):
    (tmp_path / "x.json").write_text('{"a": 1}')
    with pytest.raises(gearctl.InputError, match="not a gearctl result file"):
        gearctl.load(tmp_path / "x.json")
    (tmp_path / "y.json").write_text('{"gearctl": {"kind": "nonsense"}, "data": {}}')
    with pytest.raises(gearctl.InputError, match="no result type for file kind 'nonsense'"):
        gearctl.load(tmp_path / "y.json")


def test_report_numbers_round_trip(tmp_path):
    from gearctl.report import ReportNumbers

    numbers = ReportNumbers("wang2017", {"Omega": 1.8}, {"Simulation": {"RMS": 0.5}})
    back = gearctl.load(numbers.save(tmp_path / "report.json"))
    assert back == numbers
