"""Models: construction, validation, compiled Functions against hand-derived forms."""

import casadi as ca
import numpy as np
import pytest

from gearctl import InputError, Model, Parameter, State
from gearctl.model.files import builtin_names, list_models, load_model, model_from_dict


def test_builtin_models_load_with_citations():
    assert builtin_names() == [
        "samani2021-case1",
        "samani2021-case2",
        "template",  # the model file the README walks through
        "wang2017",
        "wang2017-gears",
        "zajicek2017",
    ]
    for m in list_models():
        assert m.meta["citation"] and m.meta["equation"] and m.meta["notes"]
        assert all(q.source for q in m.parameters), m.name
        assert m.state_names == ["x", "v"] and m.input_names == ["u"]


def test_wang2017_parameter_names_and_defaults(wang):
    assert wang.defaults == {
        "zeta": 0.04,
        "eps": 0.08,
        "Fm": 0.05,
        "Fah": 0.05,
        "b": 1.0,
        "Omega": 1.8,
    }
    assert wang.excitation_period(wang.parameter_values()) == pytest.approx(
        2 * np.pi / 1.8, rel=1e-15
    )


@pytest.mark.parametrize("x", [-2.5, -0.3, 0.4, 1.7])
def test_wang2017_rhs_and_jacobians_by_hand(wang, x):
    zeta, eps, Fm, Fah, b, Om = 0.1, 0.3, 0.2, 0.07, 1.0, 1.3
    p = np.array([zeta, eps, Fm, Fah, b, Om])
    t, v, u = 0.77, -0.4, 0.05
    k = 1 + eps * np.cos(Om * t)
    f = x - b if x > b else (x + b if x < -b else 0.0)
    fp = 0.0 if abs(x) <= b else 1.0
    f_ = wang.functions
    np.testing.assert_allclose(
        np.array(f_.rhs(t, [x, v], p, u)).ravel(),
        [v, Fm + Fah * Om**2 * np.cos(Om * t) + u - 2 * zeta * v - k * f],
        rtol=1e-14,
    )
    np.testing.assert_allclose(
        np.array(f_.jac_x(t, [x, v], p, u)), [[0, 1], [-k * fp, -2 * zeta]], atol=1e-14
    )
    np.testing.assert_allclose(np.array(f_.jac_u(t, [x, v], p, u)), [[0], [1]], atol=1e-15)
    dfdp = np.array(f_.jac_p(t, [x, v], p, u))[1]
    sign = 0.0 if abs(x) <= b else (-1.0 if x > b else 1.0)  # df/db
    expect = [
        -2 * v,
        -np.cos(Om * t) * f,
        1.0,
        Om**2 * np.cos(Om * t),
        -k * sign,
        2 * Fah * Om * np.cos(Om * t)
        - Fah * Om**2 * t * np.sin(Om * t)
        + eps * t * np.sin(Om * t) * f,
    ]
    np.testing.assert_allclose(dfdp, expect, rtol=1e-12, atol=1e-14)
    g, gdot, gddot = f_.switches(t, [x, v], p, u)
    np.testing.assert_allclose(np.array(g).ravel(), [x - b, x + b])
    np.testing.assert_allclose(np.array(gdot).ravel(), [v, v])
    acc = Fm + Fah * Om**2 * np.cos(Om * t) + u - 2 * zeta * v - k * f
    np.testing.assert_allclose(np.array(gddot).ravel(), [acc, acc], rtol=1e-13)


def test_smooth_variant_has_no_switches_and_converges(wang):
    smooth = wang.with_backlash("smooth", 1e4)
    assert smooth.functions.switches.size1_out(0) == 0
    p = wang.parameter_values()
    for x in (-1.3, 0.2, 1.6):
        a = np.array(wang.functions.rhs(0.1, [x, 0.0], p, 0)).ravel()
        b = np.array(smooth.functions.rhs(0.1, [x, 0.0], p, 0)).ravel()
        assert abs(a[1] - b[1]) < 1e-3


def test_python_defined_model():
    m = Model(
        "oscillator",
        [State("x"), State("v")],
        [Parameter("zeta", 0.05, min=0), Parameter("Omega", 1.0, min=0, strict_min=True)],
        rhs=lambda s: [s.v, ca.cos(s.Omega * s.t) - 2 * s.zeta * s.v - s.backlash(s.x, 0.5)],
        period=lambda s: 2 * ca.pi / s.Omega,
        output=lambda s: s.x,
    )
    assert m.functions.switches.size1_out(0) == 2
    assert float(m.functions.period(m.parameter_values({"Omega": 2.0}))) == pytest.approx(np.pi)


def test_parameter_checks(wang):
    with pytest.raises(InputError, match="parameter zeta: -0.1 is outside"):
        wang.parameter_values({"zeta": -0.1})
    with pytest.raises(InputError, match=r"parameter Omega: 0 is outside the admissible range \(0"):
        wang.parameter_values({"Omega": 0})
    with pytest.raises(InputError, match="parameter b: 'x' is not a number"):
        wang.parameter_values({"b": "x"})
    with pytest.raises(InputError, match="has no parameter 'nope'"):
        wang.parameter_values({"nope": 1})
    assert wang.with_defaults(eps=0.5).defaults["eps"] == 0.5


BASE = {
    "name": "m",
    "period": "2*pi/W",
    "output": "x",
    "states": [{"name": "x"}, {"name": "v"}],
    "parameters": [{"name": "W", "default": 1.0, "min": 0.0, "strict_min": True}],
    "equations": {"x": "v", "v": "-x + cos(W*t)"},
}


def test_model_from_dict_minimal():
    m = model_from_dict(BASE)
    np.testing.assert_allclose(
        np.array(m.functions.rhs(0.0, [1.0, 2.0], [1.0], [])).ravel(), [2.0, 0.0]
    )


@pytest.mark.parametrize(
    "change,message",
    [
        ({"equations": {"x": "v"}}, "one equation per state"),
        ({"equations": {"x": "v", "v": "-x + cos(W*t"}}, "equations.v: cannot parse"),
        ({"equations": {"x": "v", "v": "-y"}}, "unknown name 'y'"),
        ({"equations": {"x": "v", "v": "__import__('os')"}}, "unknown function '__import__'"),
        ({"equations": {"x": "v", "v": "x.real"}}, "is not allowed"),
        ({"period": "2*pi/x"}, "period may depend on the parameters only"),
        (
            {"parameters": [{"name": "W", "default": -1.0, "min": 0.0}]},
            "parameter W: -1 is outside",
        ),
        ({"parameters": [{"name": "W"}]}, "parameters.W: missing field 'default'"),
        ({"parameters": [{"name": "W", "default": "one"}]}, "field 'default' must be a number"),
        ({"bogus": 1}, "unknown field"),
        ({"backlash": "soft"}, "backlash must be one of"),
        ({"states": []}, "states: expected a non-empty array"),
    ],
)
def test_malformed_model_dicts(change, message):
    with pytest.raises(InputError, match=message):
        model_from_dict({**BASE, **change})


def test_model_file_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[[states]\n")
    with pytest.raises(InputError, match="bad.toml: malformed TOML"):
        load_model(bad)
    with pytest.raises(InputError, match="unknown model 'nope'"):
        load_model("nope")
    with pytest.raises(InputError, match="no such file"):
        load_model(tmp_path / "missing.toml")


def test_schema_checks_name_the_table_and_the_field():
    from gearctl.model import schema

    with pytest.raises(
        InputError, match=r"^f\.toml: states\[0\]: unknown field\(s\) kind; allowed"
    ):
        schema.parse_states([{"name": "x", "kind": 1}], "f.toml: states")
    with pytest.raises(InputError, match=r"^w: field 'name' must be str"):
        schema.need({"name": 3}, "name", str, "w")
    with pytest.raises(InputError, match=r"^w: field 'n' must be a number"):
        schema.need({"n": True}, "n", (int, float), "w")  # a boolean is no number
    with pytest.raises(InputError, match=r"^p\.zeta: missing field 'default'"):
        schema.parse_parameters([{"name": "zeta"}], "p")
    (q,) = schema.parse_parameters(
        [{"name": "Omega", "default": 1, "min": 0, "strict_min": True}], "p"
    )
    assert q.default == 1.0 and q.min == 0.0 and q.strict_min and q.max == float("inf")
    with pytest.raises(InputError, match=r"^w: field 'default' must be a number, got 'x'"):
        schema.number({"default": "x"}, "default", "w", None)


def test_dead_zone_and_jump_inside_definitions_match_the_equations(tmp_path):
    # A rectangular (jumping) stiffness and the dead zone written as [definitions] were refused
    # ("different dead zones on a second evaluation"): the mode-frozen pass reused the first
    # pass's parsed definitions, so it recorded no jumps and left the dead zone unfrozen.
    import tomllib

    from gearctl.model.files import models_dir
    from gearctl.simulation import simulate

    data = tomllib.loads((models_dir() / "template.toml").read_text(encoding="utf-8"))
    inline = model_from_dict(data)
    data["definitions"]["k"] = "rectangular_mesh(Omega*t, contact_ratio, ratio)"
    data["definitions"]["f"] = "backlash(x - e, b)"
    data["equations"]["v"] = "F + u - 2*zeta*(v - ddt(e)) - k*f"
    named = model_from_dict(data)
    a, b = inline.symbolic, named.symbolic
    assert len(b.jumps) == len(a.jumps) > 0 and len(b.switches) == len(a.switches) == 2
    # the frozen field selects the side by sigma, not by the sign of x - e
    assert ca.depends_on(b.frozen_rhs_expr, ca.vertcat(*b.sides))
    ra = simulate(inline, {"Omega": 1.3}, transient=20, periods=10)
    rb = simulate(named, {"Omega": 1.3}, transient=20, periods=10)
    np.testing.assert_array_equal(ra.poincare, rb.poincare)
