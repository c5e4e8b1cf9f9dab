"""The harmonic-balance frequency response as a library: :class:`HarmonicBranch` round-trips
through its file, its figures draw into given axes, its per-point numbers are those of the HB
problem, and bad arguments name themselves."""

import numpy as np
import pytest
from matplotlib.figure import Figure

import gearctl
from gearctl.bifurcation import Branch, HarmonicBranch, harmonic_response
from gearctl.bifurcation.harmonic import diagnostics, disagreement
from gearctl.errors import InputError
from gearctl.plots import harmonic_amplitudes_plot, harmonic_response_plot

H = 6


@pytest.fixture(scope="module")
def hb():
    model = gearctl.load_model("wang2017")
    return harmonic_response(model, "Omega", (2.2, 2.0), harmonics=H, compare=True)


def test_fields_and_shapes(hb):
    n = len(hb.branch.points)
    assert isinstance(hb.branch, Branch) and hb.branch.method == "harmonic" and n >= 3
    assert hb.amplitudes.shape == (n, H + 1) and np.all(hb.harmonics_used == H)
    assert hb.hill_multipliers.shape == hb.monodromy_multipliers.shape == (n, 2)
    assert hb.residual.shape == hb.disagreement.shape == (n,)
    assert isinstance(hb.shooting, Branch) and hb.shooting.method == "shooting"
    # the branch's multipliers are the engine monodromy's (HarmonicBalance's default)
    mu = np.array([q.multipliers for q in hb.branch.points])
    np.testing.assert_allclose(mu, hb.monodromy_multipliers, atol=1e-12)


def test_per_point_numbers_are_the_problem_s(hb):
    """Recompute the last point from a fresh HB solve at its parameter value."""
    from gearctl.orbits import find_orbit
    from gearctl.orbits.harmonic import HarmonicBalance

    model = gearctl.load_model("wang2017")
    q = hb.branch.points[-1]
    o = find_orbit(model, {"Omega": q.value}, method=HarmonicBalance(harmonics=H))
    p = model.parameter_values({"Omega": q.value})
    d = diagnostics(o.discretisation, o.unknowns, p, np.zeros(len(model.inputs)))
    np.testing.assert_allclose(d["amplitudes"], hb.amplitudes[-1], rtol=1e-7, atol=1e-10)
    assert d["residual"] == pytest.approx(hb.residual[-1], rel=1e-5)
    np.testing.assert_allclose(d["hill"], hb.hill_multipliers[-1], atol=1e-7)
    assert d["disagreement"] == pytest.approx(hb.disagreement[-1], rel=1e-4, abs=1e-10)


def test_round_trip_through_the_file(hb, tmp_path):
    path = hb.save(tmp_path / "harmonic.json")
    back = gearctl.load(path)
    assert isinstance(back, HarmonicBranch)
    for name in ("amplitudes", "residual", "harmonics_used", "disagreement"):
        np.testing.assert_array_equal(getattr(back, name), getattr(hb, name))
    for name in ("hill_multipliers", "monodromy_multipliers"):
        got = getattr(back, name)
        assert got.dtype.kind == "c"
        np.testing.assert_array_equal(got, getattr(hb, name))
    assert back.branch.summary() == hb.branch.summary()
    assert back.shooting.summary() == hb.shooting.summary()
    assert back.summary() == hb.summary() and back.harmonics == H and back.adaptive is None


def test_summary_extends_the_branch_summary(hb):
    s, b = hb.summary(), hb.branch.summary()
    assert {k: s[k] for k in b if k != "branch"} == {k: b[k] for k in b if k != "branch"}
    for row, base in zip(s["branch"], b["branch"]):
        assert {k: row[k] for k in base} == base
        assert len(row["amplitudes"]) == H + 1 and row["harmonics"] == H


def test_amplitudes_plot_draws_into_the_given_axes(hb):
    fig = Figure()
    ax = fig.add_subplot()
    assert harmonic_amplitudes_plot(hb, ax=ax) is fig
    lines = ax.get_lines()
    assert len(lines) == H + 1  # one per harmonic 0..H (fewer than SHOWN_HARMONICS)
    v = [q.value for q in hb.branch.points]
    for k, line in enumerate(lines):
        np.testing.assert_array_equal(line.get_xdata(), v)
        np.testing.assert_array_equal(line.get_ydata(), hb.amplitudes[:, k])
    assert ax.get_yscale() == "log" and ax.get_xlabel() == "Omega"


def test_amplitudes_plot_bands_the_high_harmonics(hb):
    import dataclasses

    from gearctl.plots.harmonic import SHOWN_HARMONICS

    wide = np.hstack([hb.amplitudes] * 3)  # 21 harmonics: the last ones as one band
    fig = harmonic_amplitudes_plot(dataclasses.replace(hb, amplitudes=wide))
    ax = fig.axes[0]
    assert len(ax.get_lines()) == SHOWN_HARMONICS and len(ax.collections) == 1


def test_response_plot_draws_both_branches_into_the_given_axes(hb):
    fig = Figure()
    ax = fig.add_subplot()
    assert harmonic_response_plot(hb, ax=ax) is fig
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0].startswith("shooting") and labels[1].startswith(f"harmonic balance, H = {H}")


def test_disagreement_matches_sets_not_orders():
    assert disagreement([1.0, -0.5], [-0.5 + 1e-3, 1.0]) == pytest.approx(1e-3)
    assert disagreement([0.5 + 0.2j, 0.5 - 0.2j], [0.5 - 0.2j, 0.5 + 0.2j]) == 0.0
    assert disagreement([], [1.0]) == 0.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"harmonics": 0}, "harmonics: expected a whole number >= 1"),
        ({"harmonics": 2.5}, "harmonics: expected a whole number >= 1"),
        ({"adaptive": -1e-3}, "adaptive: expected a positive tolerance"),
        ({"options": {"step": 1}}, "options: expected a ContinuationOptions"),
    ],
)
def test_bad_arguments_name_themselves(kwargs, message):
    model = gearctl.load_model("wang2017")
    with pytest.raises(InputError, match=message):
        harmonic_response(model, "Omega", (2.2, 2.0), **kwargs)


def _leaves(x):
    if isinstance(x, dict):
        for v in x.values():
            yield from _leaves(v)
    elif isinstance(x, list):
        for v in x:
            yield from _leaves(v)
    else:
        yield x


def test_summary_is_plain_python(hb):
    import json

    leaves = list(_leaves(hb.summary()))
    assert all(type(v) in (int, float, bool, str, type(None)) for v in leaves)
    json.dumps(hb.summary(), allow_nan=False)
