"""``gearctl harmonic`` and ``gearctl orbit --method harmonic``: the JSON contract (the same
fields as ``gearctl continue`` plus the harmonic balance's), the files of ``--out`` read back,
bad input as one line with exit 2, and the HB results against shooting."""

import json

import numpy as np
import pytest
from conftest import json_output, run

import gearctl

RANGE = ["--param", "Omega", "--values", "2.5:1.7"]  # through wang2017's upper PD at 1.92195
H = 12


@pytest.fixture(scope="module")
def harmonic_json():
    return json_output(["harmonic", "wang2017", *RANGE, "--harmonics", str(H), "--json"])


@pytest.fixture(scope="module")
def continue_json():
    return json_output(["continue", "wang2017", *RANGE, "--json"])


POINT_KEYS = {"value", "x_max", "x_min", "stable", "multipliers"}
HB_POINT_KEYS = {
    "amplitudes",
    "residual",
    "harmonics",
    "hill_multipliers",
    "monodromy_multipliers",
    "hill_monodromy_disagreement",
}


def test_json_has_the_fields_of_continue_and_the_harmonic_balance(harmonic_json, continue_json):
    data = harmonic_json
    assert set(continue_json) - {"elapsed_s"} <= set(data)  # every key of continue, none renamed
    assert data["param"] == "Omega" and data["harmonics"] == H and data["multiple"] == 1
    assert data["success"] is True and data["end_reason"] == "bound reached"
    for q in data["branch"]:
        assert set(q) == POINT_KEYS | HB_POINT_KEYS
        assert len(q["amplitudes"]) == H + 1 and q["harmonics"] == H
        assert all(a >= 0 for a in q["amplitudes"])
        assert isinstance(q["residual"], float) and 0 <= q["residual"] < 0.1
        assert len(q["multipliers"]) == 2 and all(len(m) == 2 for m in q["multipliers"])
        assert isinstance(q["stable"], bool)
        # the branch's multipliers are the engine monodromy's (HarmonicBalance's default), and
        # Hill's agree with them to the disagreement reported
        assert np.allclose(q["multipliers"], q["monodromy_multipliers"], atol=1e-12)
        hill = np.array([complex(*m) for m in q["hill_multipliers"]])
        mono = np.array([complex(*m) for m in q["monodromy_multipliers"]])
        assert q["hill_monodromy_disagreement"] == pytest.approx(
            max(min(abs(h - mono)) for h in hill), abs=1e-12
        )
        assert q["hill_monodromy_disagreement"] < 0.1
    cont_sp = continue_json["special_points"][0]
    for s in data["special_points"]:
        assert set(s) == set(cont_sp)  # type, value, x_max, located, precision, bracket
    values = [q["value"] for q in data["branch"]]
    assert values[0] == 2.5 and values[-1] == pytest.approx(1.7, abs=1e-12)


def test_the_special_points_are_shooting_s(harmonic_json, continue_json):
    hb = [(s["type"], s["value"]) for s in harmonic_json["special_points"]]
    sh = [(s["type"], s["value"]) for s in continue_json["special_points"]]
    assert [t for t, _ in hb] == [t for t, _ in sh] == ["PD"]
    # H = 12 on the exact dead zone: the PD within 1e-3 of shooting's 1.921948 (measured 1e-4)
    assert hb[0][1] == pytest.approx(sh[0][1], abs=1e-3)
    assert hb[0][1] != pytest.approx(sh[0][1], abs=1e-12)  # a different method, not a copy


def test_the_harmonics_decay(harmonic_json):
    A = np.array([q["amplitudes"] for q in harmonic_json["branch"]])
    # the mean near b = 1, the first harmonic the largest oscillating one, the last far below
    assert np.all(A[:, 0] > 0.5)
    assert np.all(A[:, -1] < 1e-2 * A[:, 1:].max(axis=1))


def test_out_files_load_back_and_round_trip(capsys, tmp_path):
    code, out, err = run(
        capsys,
        "harmonic",
        "wang2017",
        "--param",
        "Omega",
        "--values",
        "2.2:2.0",
        "--harmonics",
        "6",
        "--sweep",
        "5",
        "--out",
        str(tmp_path),
    )
    assert code == 0, err
    assert out.startswith("wang2017: harmonic balance (H = 6), period-1T branch in Omega")
    assert "Hill against the engine's monodromy multipliers" in out
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [
        "branch.json",
        "branch_shooting.json",
        "harmonic.json",
        "harmonic_amplitudes.png",
        "harmonic_response.png",
        "multipliers.png",
    ]
    from gearctl.bifurcation import Branch, HarmonicBranch

    hb = gearctl.load(tmp_path / "harmonic.json")
    assert isinstance(hb, HarmonicBranch) and hb.harmonics == 6
    assert isinstance(hb.branch, Branch) and hb.branch.method == "harmonic"
    assert isinstance(hb.shooting, Branch) and hb.shooting.method == "shooting"
    assert hb.sweep is not None and len(hb.sweep.values) == 5
    assert hb.hill_multipliers.dtype.kind == "c" and hb.amplitudes.shape[1] == 7
    again = HarmonicBranch.from_dict(hb.to_dict())
    assert json.dumps(again.to_dict(), sort_keys=True) == json.dumps(hb.to_dict(), sort_keys=True)
    br = gearctl.load(tmp_path / "branch.json")
    assert isinstance(br, Branch) and len(br.points) == len(hb.branch.points)
    assert br.summary() == hb.branch.summary()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--harmonics", "0"], "--harmonics: expected a whole number >= 1, got '0'"),
        (["--harmonics", "x"], "--harmonics: expected a whole number, got 'x'"),
        (["--adaptive", "-1e-3"], "--adaptive: expected a positive number"),
        (["--adaptive", "0"], "--adaptive: expected a positive number"),
        (["--multiple", "0"], "--multiple: expected a whole number >= 1"),
        (["--values", "1:2:3"], "--values: expected START:STOP (e.g. 2.5:0.5)"),
        (["--param", "nope"], "unknown parameter 'nope'"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    base = {"--param": "Omega", "--values": "2.5:2.4"}
    args = dict(zip(argv[::2], argv[1::2]))
    full = ["harmonic", "wang2017"]
    for k, v in {**base, **args}.items():
        full += [k, v]
    code, out, err = run(capsys, *full)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err, err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--method", "harmonic", "--harmonics", "0"], "--harmonics: expected a whole number >= 1"),
        (["--harmonics", "10"], "--harmonics: only with --method harmonic, not shooting"),
    ],
)
def test_orbit_harmonics_bad_input(capsys, argv, message):
    code, out, err = run(capsys, "orbit", "wang2017", *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and message in err, err


def test_orbit_method_harmonic_against_shooting(capsys):
    code, out, err = run(
        capsys, "orbit", "wang2017", "--set", "Omega=1.45", "--method", "harmonic", "--json"
    )
    assert code == 0, err
    hb = json.loads(out)
    code, out, err = run(capsys, "orbit", "wang2017", "--set", "Omega=1.45", "--json")
    assert code == 0, err
    sh = json.loads(out)
    assert hb["method"] == "harmonic" and hb["harmonics"] == 20
    assert set(sh) <= set(hb)  # the orbit's fields, then the harmonic balance's
    mu_hb = np.array([complex(*m) for m in hb["multipliers"]])
    mu_hill = np.array([complex(*m) for m in hb["hill_multipliers"]])
    mu_mono = np.array([complex(*m) for m in hb["monodromy_multipliers"]])
    mu_sh = np.array([complex(*m) for m in sh["multipliers"]])
    # the unstable period-1 orbit at Omega = 1.45 (PD side): -1.2521612 and -0.5646611
    np.testing.assert_allclose(mu_mono, mu_hb, atol=1e-12)  # the orbit's: the engine's
    np.testing.assert_allclose(mu_hill, mu_sh, atol=1e-2)  # H = 20: 3.5e-3 measured
    np.testing.assert_allclose(mu_mono, mu_sh, atol=1e-4)  # 1.4e-5 measured
    assert hb["hill_monodromy_disagreement"] == pytest.approx(
        np.abs(mu_hill - mu_mono).max(), abs=1e-12
    )
    assert hb["stable"] is False and np.allclose(hb["state0"], sh["state0"], atol=1e-3)
    code, out, err = run(capsys, "orbit", "wang2017", "--set", "Omega=1.45", "--method", "harmonic")
    assert code == 0 and "by harmonic balance (" in out and "Hill's multipliers:" in out
    assert "engine monodromy of the reconstructed orbit:" in out


def test_adaptive_raises_h_until_the_residual_is_below_the_tolerance(capsys):
    argv = ["harmonic", "wang2017", *RANGE, "--harmonics", "8", "--adaptive", "5e-3", "--json"]
    code, out, err = run(capsys, *argv)
    assert code == 0, err
    data = json.loads(out)
    assert data["adaptive"] == 5e-3 and data["harmonics"] == 8
    hs = [q["harmonics"] for q in data["branch"]]
    assert min(hs) >= 8 and max(hs) > 8  # raised where H = 8 does not resolve the orbit
    for q in data["branch"]:
        assert q["residual"] <= 5e-3 and len(q["amplitudes"]) == q["harmonics"] + 1
    assert data["max_residual"] == max(q["residual"] for q in data["branch"])
