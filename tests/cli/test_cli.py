"""The command line: contracts (JSON fields), files, and every bad input."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import run

import gearctl


def test_version_is_light():
    # --version must answer without importing the numerical stack (it stays well under a second)
    code = (
        "import sys, runpy; sys.argv = ['gearctl', '--version']\n"
        "try:\n    runpy.run_module('gearctl', run_name='__main__')\nexcept SystemExit: pass\n"
        "print(sorted(m for m in ('casadi', 'numpy', 'scipy', 'control', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.splitlines() == [f"gearctl {gearctl.__version__}", "[]"]


def test_models_json(capsys):
    code, out, _ = run(capsys, "models", "--json")
    assert code == 0
    data = json.loads(out)
    names = [m["name"] for m in data["models"]]
    assert names == [
        "samani2021-case1",
        "samani2021-case2",
        "template",  # the model file the README walks through
        "wang2017",
        "wang2017-gears",
        "zajicek2017",
    ]
    wang = data["models"][names.index("wang2017")]
    assert wang["states"] == ["x", "v"]
    assert [p["name"] for p in wang["parameters"]] == ["zeta", "eps", "Fm", "Fah", "b", "Omega"]
    assert set(wang["parameters"][0]) >= {"name", "default", "unit", "description"}


def test_simulate_json_contract(capsys, wang):
    code, out, _ = run(
        capsys,
        "simulate",
        "wang2017",
        "--set",
        "Omega=1.2",
        "--transient",
        "50",
        "--periods",
        "7",
        "--x0",
        "0.5,0",
        "--json",
    )
    assert code == 0
    data = json.loads(out)
    assert len(data["poincare"]) == 7 and len(data["poincare"][0]) == 2
    from gearctl.simulation import simulate

    ref = simulate(wang, {"Omega": 1.2}, transient=50, periods=7, x0=[0.5, 0])
    np.testing.assert_allclose(data["poincare"], ref.poincare.T, rtol=0, atol=0)
    assert data["rms"] == ref.rms and data["x_range"] == list(ref.x_range)


def test_simulate_out_writes_self_describing_data(capsys, tmp_path):
    code, out, _ = run(
        capsys, "simulate", "wang2017", "--periods", "3", "--transient", "2", "--out", str(tmp_path)
    )
    assert code == 0 and "RMS" in out
    data = json.loads((tmp_path / "simulation.json").read_text())
    head = data["gearctl"]
    assert (
        head["model"] == "wang2017"
        and head["version"] == gearctl.__version__
        and head["parameters"]["Omega"] == 1.8
    )
    assert "casadi" in head["versions"] and head["citation"]
    assert len(data["data"]["poincare"]) == 3
    for png in ("time_series.png", "phase_portrait.png", "poincare.png"):
        assert (tmp_path / png).read_bytes()[:4] == b"\x89PNG"


def test_report(capsys, tmp_path):
    code, _, _ = run(capsys, "report", "wang2017", "--out", str(tmp_path))
    assert code == 0
    page = (tmp_path / "index.html").read_text()
    assert "wang2017" in page and "RMS of the DTE" in page and "phase_portrait.png" in page
    assert (tmp_path / "excitation.png").exists()


def test_user_model_file(capsys, tmp_path):
    f = tmp_path / "duffing.toml"
    f.write_text(
        'name = "forced"\nperiod = "2*pi/W"\noutput = "x"\n'
        '[[states]]\nname = "x"\n[[states]]\nname = "v"\n'
        '[[parameters]]\nname = "W"\ndefault = 1.4\nmin = 0.0\nstrict_min = true\n'
        '[equations]\nx = "v"\nv = "-0.2*v - x + cos(W*t)"\n'
    )
    code, out, _ = run(capsys, "simulate", str(f), "--periods", "2", "--transient", "40", "--json")
    assert code == 0
    A = 1 / (1 - 1.4**2 + 0.2j * 1.4)  # closed-form steady state
    np.testing.assert_allclose(
        json.loads(out)["poincare"][-1], [A.real, (1.4j * A).real], atol=1e-9
    )


BAD = [
    (["simulate", "nosuchmodel"], "unknown model 'nosuchmodel'"),
    (["simulate", "wang2017", "--set", "nosuch=1"], "has no parameter 'nosuch'"),
    (["simulate", "wang2017", "--set", "zeta=abc"], "parameter zeta: 'abc' is not a number"),
    (["simulate", "wang2017", "--set", "zeta=-0.1"], "parameter zeta: -0.1 is outside"),
    (["simulate", "wang2017", "--set", "b=-1"], "parameter b: -1 is outside"),
    (["simulate", "wang2017", "--set", "Omega=0"], "parameter Omega: 0 is outside"),
    (["simulate", "wang2017", "--set", "Omega=-2"], "parameter Omega: -2 is outside"),
    (
        ["simulate", "wang2017", "--set", "Omega=nan"],
        "parameter Omega: 'nan' is not a finite number",
    ),
    (["simulate", "wang2017", "--set", "zeta"], "--set: expected NAME=VALUE"),
    (["simulate", "wang2017", "--x0", "1,a"], "--x0: expected comma-separated numbers"),
    (["simulate", "wang2017", "--x0", "1,2,3"], "x0: expected 2 finite numbers"),
    (["simulate", "wang2017", "--periods", "x"], "expected a whole number"),
    (["simulate", "wang2017", "--periods", "0"], "periods: expected a whole number >= 1"),
    (["simulate", "wang2017", "--steps", "100"], "must be a multiple of samples_per_period"),
    (["simulate"], "the following arguments are required: MODEL"),
    (["frobnicate"], "invalid choice"),
    ([], "a command is required"),
    (["report", "wang2017"], "the following arguments are required: --out"),
]


@pytest.mark.parametrize("argv,message", BAD)
def test_bad_input_one_line_exit_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err, err


MALFORMED = {
    "syntax.toml": ("name = 'x'\n[[states]\n", "malformed TOML"),
    "noeq.toml": (
        "name = 'x'\nperiod = '1'\noutput = 'x'\n[[states]]\nname = 'x'\n",
        "missing field 'equations'",
    ),
    "badexpr.toml": (
        "name = 'x'\nperiod = '1'\noutput = 'x'\n[[states]]\nname = 'x'\n[equations]\nx = 'x +* 2'\n",
        "equations.x: cannot parse",
    ),
    "badparam.toml": (
        "name = 'x'\nperiod = '1'\noutput = 'x'\n[[states]]\nname = 'x'\n"
        "[[parameters]]\nname = 'k'\ndefault = -1.0\nmin = 0.0\n[equations]\nx = '-k*x'\n",
        "parameter k: -1 is outside",
    ),
}


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_model_file(capsys, tmp_path, name):
    text, message = MALFORMED[name]
    (tmp_path / name).write_text(text)
    code, out, err = run(capsys, "simulate", str(tmp_path / name))
    assert (
        code == 2
        and err.count("\n") == 1
        and err.startswith(f"error: model file {name}")
        and message in err
    ), err


def test_blow_up_exit_1_no_traceback():
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "gearctl",
            "simulate",
            "wang2017",
            "--set",
            "eps=3",
            "--set",
            "zeta=0",
            "--set",
            "b=0",
            "--set",
            "Omega=1",
            "--transient",
            "400",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 1 and proc.stdout == ""
    assert proc.stderr.startswith("error: numerical blow-up") and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1


def test_derive_and_export_commands(capsys, tmp_path):
    code, out, _ = run(
        capsys, "derive", "models/trains/four-dof.toml", "--json", "--out", str(tmp_path)
    )
    assert code == 0
    data = json.loads(out)
    assert data["coordinates"] == ["phi1", "phi2", "delta"] and data["rigid_body_mode_removed"]
    code, out, _ = run(
        capsys, "simulate", data["model_file"], "--transient", "20", "--periods", "2", "--json"
    )
    assert code == 0 and len(json.loads(out)["poincare"][0]) == 6
    for fmt, ending in [
        ("c", ".c"),
        ("casadi", ".casadi"),
        ("matlab", ".m"),
        ("latex", ".tex"),
        ("text", ".txt"),
    ]:
        code, out, _ = run(
            capsys, "export", "wang2017", "--format", fmt, "--out", str(tmp_path / fmt), "--json"
        )
        files = json.loads(out)["files"]
        assert code == 0 and files and any(f.endswith(ending) for f in files)
        assert all((tmp_path / fmt / f.rsplit("/", 1)[-1]).exists() for f in files)


@pytest.mark.parametrize(
    "argv,message",
    [
        (["derive", "nosuch.toml"], "train file nosuch.toml: no such file"),
        (["export", "wang2017", "--format", "pdf", "--out", "x"], "invalid choice: 'pdf'"),
        (["export", "wang2017", "--format", "c"], "the following arguments are required: --out"),
    ],
)
def test_derive_export_bad_input(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and err.startswith("error: ") and message in err and err.count("\n") == 1
