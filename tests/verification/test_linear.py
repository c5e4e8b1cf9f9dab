"""Linear periodic analysis: PGF steady state and stability borders against independent references."""

import json

import numpy as np
import pytest
from scipy.special import mathieu_a, mathieu_b

from gearctl import linear
from gearctl.cli import main
from gearctl.errors import InputError
from gearctl.model.files import load_model
from gearctl.simulation import simulate


@pytest.fixture(scope="module")
def zaj():
    return load_model("zajicek2017")


LINEAR_WANG = {"b": 0.0}


def shooting(model, overrides, steps=1024):
    """Newton on the period map with the engine's monodromy: x = x - (M - I)^-1 (x_T(x) - x)."""
    from gearctl.engine import engine

    p = model.parameter_values(overrides)
    x = np.full(len(model.states), 0.3)
    for _ in range(3):
        run = engine(model).run(x[None], p, steps_per_period=steps, count=steps, tangent="x")
        x = x - np.linalg.solve(run.tangent[0] - np.eye(len(x)), run.x[0] - x)
    return x


# -- linearity ------------------------------------------------------------------------------
def test_linearity_is_detected_symbolically(wang, zaj):
    assert np.all(linear.linear_state(zaj, zaj.parameter_values()) == 0)
    x_ref = linear.linear_state(
        wang, wang.parameter_values(LINEAR_WANG)
    )  # exact dead zone, b = 0: identity
    assert np.all(x_ref != 0)
    smooth = wang.with_backlash("smooth", 300)
    linear.linear_state(smooth, smooth.parameter_values(LINEAR_WANG))  # tanh terms cancel (CSE)
    with pytest.raises(InputError, match="not linear in its state.*b = 0"):
        linear.linear_state(wang, wang.parameter_values())


def test_fourier_form_of_the_harmonic_stiffness(wang):
    p = wang.parameter_values({"b": 0, "eps": 0.3, "Omega": 1.3, "zeta": 0.05})
    x_ref = linear.linear_state(wang, p)
    (T,), A, f = linear.fourier_form(wang, p[None, :], x_ref, 64)
    assert T == pytest.approx(2 * np.pi / 1.3, rel=1e-15)
    np.testing.assert_allclose(A[0, 0], [[0, 1], [-1, -0.1]], atol=1e-14)
    np.testing.assert_allclose(A[0, 1], [[0, 0], [-0.15, 0]], atol=1e-14)  # eps/2 e^{i Omega t}
    np.testing.assert_allclose(f[0, 1], [0, 0.05 * 1.3**2 / 2], atol=1e-14)
    assert np.abs(A[0, 2:-1]).max() < 1e-14 and linear.bandwidth(A, f) == 1


# -- borders against Mathieu's characteristic values ----------------------------------------------
@pytest.mark.parametrize("q", [0.3, 1.0, 2.5])
def test_undamped_borders_are_mathieu_characteristic_values(wang, q):
    # x'' + (1 + eps cos Omega t) x = 0  <=>  y'' + (a - 2 q cos 2s) y = 0, a = 4/Omega^2, q = -2 eps/Omega^2
    checked = 0
    for m in range(0, 5):
        for fn in (mathieu_a, mathieu_b) if m else (mathieu_a,):
            a = fn(m, q)
            if a <= 0.2:
                continue
            Om = 2 / np.sqrt(a)
            eps = q * Om**2 / 2
            borders = linear.fluctuation_borders(
                wang, "eps", {"b": 0, "zeta": 0, "Omega": Om}, harmonics=30, all=True
            )
            values = np.array([b for b, _ in borders])
            i = np.argmin(np.abs(values - eps))
            assert abs(values[i] - eps) < 1e-8, (m, fn.__name__, values[i], eps)
            assert borders[i][1] == ("2T" if m % 2 else "T")  # odd m: period 2T (multiplier -1)
            checked += 1
    assert checked >= 6


# -- steady state -----------------------------------------------------------------------------------
def test_pgf_steady_state_against_shooting_and_long_simulation(wang):
    o = {"b": 0, "Omega": 1.2, "eps": 0.3, "zeta": 0.05}
    ss = linear.steady_state(wang, o, harmonics=15)
    x_shoot = shooting(wang, o)
    np.testing.assert_allclose(ss.state0, x_shoot, atol=1e-10)
    sim = simulate(wang, o, transient=300, periods=1, steps_per_period=512, samples_per_period=64)
    np.testing.assert_allclose(ss.evaluate(sim.t - sim.t[0]), sim.x, atol=1e-9)
    assert sim.y.max() - 1e-9 <= ss.y_range[1] < sim.y.max() + 1e-4  # ss: 1024 samples, sim: 64
    assert ss.residual < 1e-12 and ss.tail < 1e-12


def test_pgf_steady_state_converges_in_the_harmonics(zaj):
    x_shoot = shooting(zaj, {}, steps=2048)
    errors = [
        np.abs(linear.steady_state(zaj, harmonics=N).state0 - x_shoot).max()
        for N in (10, 20, 40, 80)
    ]
    assert all(e2 < e1 for e1, e2 in zip(errors, errors[1:])), errors
    assert (
        errors[-1] < 1e-7 and errors[0] > 1e-2
    )  # 40-harmonic stiffness: converged at two bandwidths
    assert linear.steady_state(zaj).harmonics >= 80  # the default follows the bandwidth


def test_pgf_steady_state_singular_and_bad_input(zaj, wang):
    with pytest.raises(InputError, match="harmonics"):
        linear.steady_state(zaj, harmonics=0)
    with pytest.raises(InputError, match="not linear"):
        linear.steady_state(wang)


# -- the three methods and the implicit parameter -----------------------------------------------------
def test_monodromy_of_the_linear_map_matches_ad_and_liouville(zaj):
    p = zaj.parameter_values({"Omega": 0.8, "kappa": 1.5})
    M = linear.monodromy(zaj, p[None, :], 2048)[0]  # the 40th stiffness harmonic needs fine steps
    from variational import flow

    _, M_ref = flow(zaj, np.zeros(2), p, 0.0, 2 * np.pi / 0.8)  # DOP853 on the variational equation
    np.testing.assert_allclose(M, M_ref, atol=1e-9)
    assert np.linalg.det(M) == pytest.approx(np.exp(-2 * 0.03 * 2 * np.pi / 0.8), rel=1e-9)


@pytest.mark.parametrize(
    "name, fluct, grid, atol",
    [
        (
            "wang2017",
            "eps",
            (np.linspace(0.5, 2.4, 6), np.linspace(0.05, 1.2, 10)),
            1e-7,
        ),  # smooth: converged
        (
            "zajicek2017",
            "kappa",
            (np.array([0.48, 0.66, 0.95, 1.02, 1.9, 2.1]), np.linspace(0.1, 3.0, 10)),
            5e-4,
        ),
    ],
)
def test_three_methods_agree_on_a_damped_grid(name, fluct, grid, atol):
    model = load_model(name)
    o = {"zeta": 0.03, **({"b": 0} if name == "wang2017" else {})}
    charts = {
        m: linear.stability_chart(
            model, "Omega", grid[0], fluct, grid[1], o, method=m, harmonics=20, steps=256
        )
        for m in ("pgf", "hill", "floquet")
    }
    pgf = charts["pgf"]
    assert pgf.affine and 5 < pgf.unstable.sum() < pgf.unstable.size - 5
    for m in ("hill", "floquet"):
        assert np.array_equal(charts[m].unstable, pgf.unstable), m
    floq = charts["floquet"]
    assert {(b.value, b.kind) for b in floq.borders} == {(b.value, b.kind) for b in pgf.borders}
    for v in grid[0]:
        np.testing.assert_allclose(floq.borders_at(v), pgf.borders_at(v), rtol=0, atol=atol)
    assert {b.kind for b in pgf.borders} == {"T", "2T"}
    for b in charts["hill"].borders:  # hill: midpoints of the brackets, of the same kind
        assert any(
            abs(b.value2 - c.value2) < np.diff(grid[1])[0] / 2 + 1e-12 and b.kind == c.kind
            for c in pgf.borders
            if c.value == b.value
        )


def test_implicit_parameter_borders_against_floquet_bisection(zaj):
    o = {"zeta": 0.02, "kappa": 2.0}
    chart = linear.stability_chart(
        zaj, "Omega", [1.0], "contact_ratio", np.linspace(1.3, 1.6, 4), o, harmonics=50
    )
    assert not chart.affine
    borders = chart.borders_at(1.0, "T")
    assert len(borders) == 2 and not chart.borders_at(1.0, "2T")

    def det_one_minus_M(s):
        p = zaj.parameter_values(dict(o, Omega=1.0, contact_ratio=s))
        return np.linalg.det(np.eye(2) - linear.monodromy(zaj, p[None], 1024)[0])

    assert 1.3 < borders[0] < 1.4 < borders[1] < 1.5
    for (
        border
    ) in borders:  # Floquet: det(I - M) changes sign within 1e-3 of it; bisect that bracket
        lo, hi = border - 1e-3, border + 1e-3
        g_lo = det_one_minus_M(lo)
        assert np.sign(g_lo) != np.sign(det_one_minus_M(hi))
        for _ in range(22):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.sign(det_one_minus_M(mid)) == np.sign(g_lo) else (lo, mid)
        assert border == pytest.approx(0.5 * (lo + hi), abs=1e-9)
    # the unstable flags from the determinant signs, against the monodromy's multipliers
    M = linear.monodromy(
        zaj, [zaj.parameter_values(dict(o, Omega=1.0, contact_ratio=s)) for s in chart.values2], 512
    )
    np.testing.assert_array_equal(
        chart.unstable[:, 0], np.abs(np.linalg.eigvals(M)).max(axis=1) > 1
    )
    assert chart.unstable[:, 0].tolist() == [
        True,
        False,
        True,
        True,
    ]  # the T tongue of Omega = 1, kappa = 2


def test_chart_input_errors(zaj, wang):
    with pytest.raises(InputError, match="method"):
        linear.stability_chart(zaj, "Omega", [1], "kappa", [1], method="magic")
    with pytest.raises(InputError, match="no parameter 'kapa'"):
        linear.stability_chart(zaj, "Omega", [1], "kapa", [1])
    with pytest.raises(InputError, match="contact_ratio"):
        linear.stability_chart(zaj, "Omega", [1], "contact_ratio", [0.5, 1.5])
    with pytest.raises(InputError, match="not linear"):
        linear.stability_chart(wang, "Omega", [1], "eps", [0.1])


# -- command line ---------------------------------------------------------------------------------------
def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_stability_contract(capsys, tmp_path, zaj):
    code, out, _ = run(
        capsys,
        "stability",
        "zajicek2017",
        "--param",
        "Omega",
        "--values",
        "0.8:1.2:3",
        "--param2",
        "kappa",
        "--values2",
        "0:3:4",
        "--json",
        "--out",
        str(tmp_path),
    )
    assert code == 0
    data = json.loads(out)
    assert data["param"] == "Omega" and data["param2"] == "kappa"
    assert data["values"] == pytest.approx([0.8, 1.0, 1.2]) and data["values2"] == pytest.approx(
        [0, 1, 2, 3]
    )
    assert len(data["unstable"]) == 4 and all(
        len(r) == 3 and all(isinstance(c, bool) for c in r) for r in data["unstable"]
    )
    assert data["borders"] and set(data["borders"][0]) == {"value", "value2", "kind"}
    ref = linear.stability_chart(zaj, "Omega", [0.8, 1.0, 1.2], "kappa", [0, 1, 2, 3])
    assert data["unstable"] == ref.unstable.tolist()
    assert [b["value2"] for b in data["borders"]] == [b.value2 for b in ref.borders]
    assert (tmp_path / "stability.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "stability.json").read_text())["gearctl"]["kind"] == "stability"


def test_cli_steady_contract(capsys, tmp_path):
    code, out, _ = run(
        capsys,
        "steady",
        "wang2017",
        "--set",
        "b=0",
        "--harmonics",
        "12",
        "--json",
        "--out",
        str(tmp_path),
    )
    assert code == 0
    data = json.loads(out)
    assert data["period"] == pytest.approx(2 * np.pi / 1.8) and len(data["state0"]) == 2
    assert len(data["harmonics"]) == 13 and all(len(h) == 2 for h in data["harmonics"])
    assert data["x_range"][0] < data["x_range"][1]
    assert (tmp_path / "steady_state.png").exists() and (tmp_path / "steady.json").exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["steady", "wang2017"], "not linear in its state"),
        (
            [
                "stability",
                "zajicek2017",
                "--param",
                "Omega",
                "--values",
                "1:2",
                "--param2",
                "kappa",
                "--values2",
                "0:1:3",
            ],
            "--values: expected START:STOP:COUNT",
        ),
        (
            [
                "stability",
                "zajicek2017",
                "--param",
                "Omega",
                "--values",
                "1:2:3",
                "--param2",
                "kappa",
                "--values2",
                "0:x:3",
            ],
            "--values2: expected START:STOP:COUNT",
        ),
        (
            [
                "stability",
                "zajicek2017",
                "--param",
                "W",
                "--values",
                "1:2:3",
                "--param2",
                "kappa",
                "--values2",
                "0:1:3",
            ],
            "no parameter 'W'",
        ),
    ],
)
def test_cli_bad_input_is_one_line(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert (
        code == 2
        and message in err
        and len(err.strip().splitlines()) == 1
        and "Traceback" not in err
    )


def test_report_section_only_for_linear_models(wang, tmp_path):
    from gearctl.report import linear_section

    assert linear_section(wang, {}, tmp_path) is None  # backlash b = 1: nonlinear, skipped
    sec = linear_section(wang, {"b": 0}, tmp_path)
    assert sec.title == "Linear periodic analysis" and "stability.png" in sec.body
    assert sec.numbers["max |x(0) PGF - x(300 T) RK4|"] < 1e-8
    assert 0 < sec.numbers["unstable fraction of the chart"] < 1
    assert (tmp_path / "stability.png").exists() and (tmp_path / "steady_state.png").exists()


# -- the result contract ----------------------------------------------------------------------
def _same_fields(a, b):
    import dataclasses

    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        else:
            assert x == y, f.name


def test_steady_state_saves_and_loads_back(zaj, tmp_path):
    import gearctl

    ss = linear.steady_state(zaj, {"Omega": 0.5}, harmonics=25)
    path = ss.save(tmp_path / "steady.json", zaj)
    back = gearctl.load(path)
    assert isinstance(back, linear.SteadyState)
    _same_fields(ss, back)
    assert back.x_range == ss.y_range
    data = json.loads(path.read_text())["data"]
    assert data["harmonics_kept"] == 25 and len(data["harmonics"]) == 26
    assert data["harmonics"][1] == [ss.output_harmonics[1].real, ss.output_harmonics[1].imag]
    for key in ("model", "params", "period", "state0", "x_range", "tail", "residual", "elapsed_s"):
        assert key in data
    head = json.loads(path.read_text())["gearctl"]
    assert head["kind"] == "steady" and head["options"] == {"harmonics": 25}


def test_stability_chart_saves_and_loads_back(zaj, tmp_path):
    import gearctl

    chart = linear.stability_chart(
        zaj, "Omega", [0.8, 1.0, 1.9], "kappa", [0, 1.5, 3], harmonics=10
    )
    assert chart.borders and chart.unstable.any()
    back = gearctl.load(chart.save(tmp_path / "stability.json", zaj))
    assert isinstance(back, linear.StabilityChart)
    assert all(isinstance(b, linear.Border) for b in back.borders)
    _same_fields(chart, back)
    data = chart.to_dict()
    assert data["borders"][0] == {
        "value": chart.borders[0].value,
        "value2": chart.borders[0].value2,
        "kind": chart.borders[0].kind,
    }
    assert "success" not in data  # stability_chart raises instead of returning a failure
