"""The report's equations (inline SVG, wrapped, never clipped), its sections that fit the model
(a linear model: no dead zone, no stabilisation of a stable orbit, a bounded continuation), its
honest labels and notes, and its progress."""

import json
import re

import numpy as np
import pytest

from gearctl import report as R
from gearctl import typeset as T
from gearctl.model.export import latex
from gearctl.model.files import load_model, models_dir

BUILT_IN = ["wang2017", "wang2017-gears", "zajicek2017"]


def _svg_boxes(svg):
    """(viewBox, every coordinate of the path data, in user units with y down)."""
    vb = [float(v) for v in re.search(r'viewBox="([^"]+)"', svg).group(1).split()]
    d = re.search(r' d="([^"]+)"', svg).group(1)
    nums = np.array([float(v) for v in re.findall(r"-?\d+\.?\d*", d)]).reshape(-1, 2)
    return vb, nums


@pytest.mark.parametrize(
    "tex",
    [r"T = \frac{2\,\pi}{\Omega}", r"\dot{v} = F - k_{\mathrm{mesh}}\,f_{1}(x)", r"y_{j}^{2}"],
)
def test_equation_svg_is_sized_in_em_and_contains_every_glyph(tex):
    """The numerator of 2 pi / Omega was clipped in the PNGs; the viewBox holds all outlines."""
    svg = T.svg(tex)
    w, h = (float(re.search(rf'{a}="([\d.]+)em"', svg).group(1)) for a in ("width", "height"))
    (x0, y0, vw, vh), pts = _svg_boxes(svg)
    assert w == pytest.approx(vw / T.SIZE, abs=2e-3) and h == pytest.approx(vh / T.SIZE, abs=2e-3)
    assert 0.5 < h < 3  # a line of text, not 13-19 px of bitmap
    assert (pts[:, 0] >= x0).all() and (pts[:, 0] <= x0 + vw).all()
    assert (pts[:, 1] >= y0).all() and (pts[:, 1] <= y0 + vh).all()
    assert pts[:, 1].min() - y0 >= 0.9 * T.PAD * T.SIZE  # a margin above the highest glyph


def test_fraction_numerator_is_inside_the_box():
    svg = T.svg(r"T = \frac{2\,\pi}{\Omega}")
    (_, y0, _, vh), pts = _svg_boxes(svg)
    assert -pts[:, 1].max() < 0 < -pts[:, 1].min()  # ink above and below the baseline
    base = float(re.search(r"vertical-align:(-?[\d.]+)em", svg).group(1))
    assert base == pytest.approx(-(y0 + vh) / T.SIZE, abs=2e-3)  # baseline on the text's


def test_long_equation_is_wrapped_and_keeps_every_term():
    """wang2017-gears' first row was a 4138 x 15 px streak."""
    row = latex(load_model("wang2017-gears")).split(" \\\\\n")[0].replace("&", "")
    assert T.width_em(row) > 100
    lines = T.wrap(row, 40)
    assert len(lines) > 3 and all(T.width_em(ln) <= 40 for ln in lines)
    assert "".join(lines).replace(" ", "") == T.plain_delimiters(row).replace(" ", "")
    assert T.wrap("x = v", 40) == ["x = v"]


def test_report_equations_are_svg_with_whole_names(tmp_path):
    sec = R.equations_section(load_model("wang2017-gears"), {}, tmp_path)
    assert "<svg" in sec.body and "<img" not in sec.body and not list(tmp_path.iterdir())
    assert r"k_{\mathrm{mesh}}" in sec.body and "k_mesh}" not in sec.body.split("<pre>")[0]


def test_linear_report_has_no_dead_zone_and_no_stabilisation(tmp_path):
    """zajicek2017 (linear, no backlash) said "exact dead zone" and "stabilises" a stable orbit."""
    model = load_model("zajicek2017")
    body = (
        "".join(R.SECTIONS[i](model, {}, tmp_path).body for i in (0, 1))
        + R.control_section(model, {}, tmp_path).body
    )
    low = body.lower()
    assert "dead zone" not in low and "stabilis" not in low and "stabiliz" not in low
    assert "already stable" in body
    wang = R.equations_section(load_model("wang2017"), {}, tmp_path).body
    assert "dead zone" in wang  # a model with backlash says how it is written


def test_continuation_stays_in_the_declared_range(tmp_path):
    """zajicek2017's continuation ran 2000 points up a resonance to a DTE of 260 (28.9 s)."""
    model = load_model("zajicek2017")
    lo, hi = sorted(R.report_setup(model).continuation)
    assert (lo, hi) == (1.1, 2.5)
    sec = R.continuation_section(model, {}, tmp_path)
    assert sec.numbers["points"] < 100 and "declared range" in sec.body
    pds = [v for k, v in sec.numbers.items() if k.startswith("PD")]
    assert len(pds) == 2 and all(lo <= v <= hi for v in pds)  # the principal parametric zone


def test_continuation_without_a_range_is_bounded_in_the_response(tmp_path, monkeypatch):
    """Without a declared range, a branch that runs off up a resonance is cut at a DTE bound."""
    text = (models_dir() / "zajicek2017.toml").read_text(encoding="utf-8")
    f = tmp_path / "lin.toml"
    f.write_text(re.sub(r"\ncontinuation = .*", "", text).replace('"zajicek2017"', '"lin"'))
    model = load_model(str(f))
    assert R.report_setup(model).continuation == (2.5, 0.5)
    monkeypatch.setattr(R, "CONTINUATION_POINTS", 120)
    sec = R.continuation_section(model, {}, tmp_path)
    assert sec.numbers["points"] == 120 and "climbs without bound near Omega = 1.0" in sec.body


def test_report_table_takes_a_continuation_range(tmp_path):
    from gearctl.errors import InputError

    text = (models_dir() / "zajicek2017.toml").read_text(encoding="utf-8")
    f = tmp_path / "bad.toml"
    f.write_text(text.replace("continuation = [2.5, 1.1]", "continuation = [1.1, 1.1]"))
    with pytest.raises(InputError, match="continuation must be"):
        load_model(str(f))


@pytest.mark.parametrize("name", BUILT_IN)
def test_model_notes_are_for_users(name):
    """No internal provenance ("Our copy of the paper lost its equations"), no "seed"."""
    meta = load_model(name).meta
    text = " ".join(str(meta.get(k, "")) for k in ("notes", "description", "citation"))
    text += " ".join(q.source for q in load_model(name).parameters)
    for bad in ("seed", "our copy", "not recoverable", "lost its", "chaotic example"):
        assert bad not in text.lower(), bad
    assert re.search(r"eqs?\. \d", meta["notes"]) or name == "wang2017-gears"


def test_wang2017_notes_say_what_the_reconstruction_leaves_out():
    notes = " ".join(load_model("wang2017").meta["notes"].split())
    assert "initial phase (eqs. 7-8) is zero" in notes
    assert "stochastic disturbance (eq. 5) has no value in the paper and is absent" in notes
    assert "period-12" in notes


def test_orbit_times_are_of_a_warm_run(tmp_path, monkeypatch):
    """ "shooting 2.19 s vs collocation 0.145 s" was compile time; the second run is timed."""
    import gearctl.orbits as orbits

    calls, real = [], orbits.find_orbit

    def counting(*a, **k):
        o = real(*a, **k)
        calls.append(o)
        return o

    monkeypatch.setattr(orbits, "find_orbit", counting)
    sec = R.orbit_section(load_model("wang2017"), {}, tmp_path)
    assert len(calls) == 4  # each method twice
    for o in calls[1::2]:
        assert f"<td>{o.elapsed_s:.3f}</td>" in sec.body


def test_write_report_reports_progress(tmp_path, monkeypatch):
    def one(model, params, out):
        return R.Section("one", "<p>1</p>", {})

    monkeypatch.setattr(R, "SECTIONS", [one, lambda m, p, o: None, one])
    seen = []
    R.write_report(load_model("wang2017"), {}, tmp_path, progress=lambda d, n: seen.append((d, n)))
    assert seen == [(0, 3), (1, 3), (2, 3), (3, 3)]


def test_report_command_draws_a_bar_on_stderr(tmp_path, monkeypatch, capsys):
    from gearctl.cli import main

    monkeypatch.setattr(R, "SECTIONS", [lambda m, p, o: R.Section("one", "<p>1</p>", {})])
    monkeypatch.setenv("GEARCTL_PROGRESS", "1")
    code = main(["report", "wang2017", "--out", str(tmp_path / "r"), "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and "report wang2017 [" in err and "1/1" in err
    assert set(json.loads(out)) == {"model", "index"}  # stdout: the one JSON object


def test_simulation_says_what_the_response_is(tmp_path):
    """The default Omega = 1.8 was labelled the paper's chaotic example; the page shows period 12."""
    from gearctl.simulation import simulate
    from gearctl.sweeps.analysis import detect_period

    sec = R.simulation_section(load_model("wang2017"), {}, tmp_path)
    sim = simulate(load_model("wang2017"), {}, transient=300, periods=100)
    x = sim.poincare[0, -24:]
    assert np.abs(x[12:] - x[:12]).max() < 1e-6 and np.ptp(x[:12]) > 1e-3  # period 12 indeed
    assert detect_period(sim.poincare) == 12
    assert sec.numbers["response period (T)"] == 12 and "<b>period 12</b>" in sec.body


def test_harmonic_section_is_shooting_s_branch_by_harmonic_balance(tmp_path, monkeypatch):
    """The report's HB frequency response, on a short range through wang2017's upper PD."""
    import dataclasses

    model = load_model("wang2017")
    setup = R.report_setup(model)
    short = dataclasses.replace(setup, continuation=(2.5, 1.8))
    monkeypatch.setattr(R, "report_setup", lambda m, p=None: short)
    sec = R.harmonic_section(model, {}, tmp_path)
    assert R.harmonic_section in R.SECTIONS and sec.title == "Harmonic balance"
    assert sec.numbers["harmonics"] == R.REPORT_HARMONICS
    # H = 16 on the exact dead zone: 1.4e-6 from shooting's 1.921948139 (256 RK4 steps)
    assert sec.numbers["PD 1 (Omega)"] == pytest.approx(1.921948139, abs=1e-5)
    assert sec.numbers["max Hill-monodromy disagreement"] < 0.1
    assert "harmonic_response.png" in sec.body and "(shooting)" in sec.body
    assert (tmp_path / "harmonic_response.png").stat().st_size > 0
    assert (tmp_path / "harmonic_amplitudes.png").stat().st_size > 0


def test_basins_section_between_wang2017_s_folds(tmp_path):
    """The report's basins: midway between the folds of wang2017's period-1 branch (shooting's
    0.5767677 and 0.7500015) two stable period-1 responses share the grid, each the orbit
    find_orbit converges to from its state."""
    from gearctl.orbits import find_orbit

    model = load_model("wang2017")
    sec = R.basins_section(model, {}, tmp_path)
    assert R.basins_section in R.SECTIONS and sec.title == "Basins of attraction"
    value = sec.numbers["Omega of the basins"]
    assert value == pytest.approx(0.5 * (0.5767677 + 0.7500015), abs=1e-4)
    p1 = [k for k in sec.numbers if k.startswith("fraction P1")]
    assert len(p1) == 2 and sum(sec.numbers[k] for k in p1) > 0.99
    assert (tmp_path / "basins.png").stat().st_size > 0 and "basins.png" in sec.body
    from gearctl.global_dynamics import basins

    res = basins(model, {"Omega": value}, grid=(("x", [0.5, 1.5]), ("v", [0.0, 0.1])))
    for a in res.attractors:
        orbit = find_orbit(model, {"Omega": value}, guess=a.state0)
        assert np.abs(orbit.x[:, 0] - a.state0).max() < 1e-8
    # the branch's two stable orbits there (interpolated between its points) are these two
    from gearctl.global_dynamics import attractors

    branch = R._report_study(model, {}, R.report_setup(model)).branch
    found = attractors(model, {"Omega": value})  # the zero state and 31 Halton starts
    peaks = sorted(a.orbit.y_range[1] for a in found if a.period == 1 and a.stable)
    np.testing.assert_allclose(branch.stable_at(value), peaks, atol=1e-3)


def test_basins_section_without_coexistence(tmp_path):
    sec = R.basins_section(load_model("zajicek2017"), {}, tmp_path)
    assert sec.numbers == {} and "No two stable period-1 responses coexist" in sec.body
