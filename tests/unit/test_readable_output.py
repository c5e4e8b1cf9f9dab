"""Output a user can read (issue 15, items 7 and 8): the delay line's closed-loop multipliers
summarised, the control signal named for what it is (OGY's δFm), plain Python types in every
``summary()``, and the cascade's ratios labelled against Feigenbaum's constant."""

import types

import numpy as np

from gearctl.cli import text
from gearctl.feedback.result import ControlResult


def _control(method, closed, actuation=None, params=None):
    return types.SimpleNamespace(
        method=method,
        target=types.SimpleNamespace(multiple=1, state0=np.array([1.05, -0.11])),
        open_loop_multipliers=np.array([-2.44, -0.0117]),
        closed_loop_multipliers=np.asarray(closed),
        message="stabilised",
        final_distance=1e-15,
        control_rms=1e-3,
        control_max=5e-3,
        capture_radius=None,
        elapsed_s=1.0,
        gains={"actuation": actuation} if actuation else {},
        params=params or {"Fm": 0.063},
        signal_label=ControlResult.signal_label.fget(
            types.SimpleNamespace(
                gains={"actuation": actuation} if actuation else {},
                params=params or {"Fm": 0.063},
            )
        ),
    )


def test_the_delay_lines_multipliers_are_summarised():
    rng = np.random.default_rng(1)
    big = [-0.4447 + 8e-6j, -0.4447 - 8e-6j, 0.0554 + 0.106j, 0.0554 - 0.106j]
    small = list(0.05 * rng.random(62) * np.exp(2j * np.pi * rng.random(62)))
    small[-1] = 0.0812  # the largest of the rest
    res = _control("pyragas", big + small)
    line = [
        s for s in text.control(types.SimpleNamespace(name="m"), res).splitlines() if "closed" in s
    ]
    assert len(line) == 1
    line = line[0]
    assert line.count("i,") + 1 == 4  # the four with |mu| >= 0.1, conjugates together
    assert "-0.4447+8e-06i, -0.4447-8e-06i" in line
    assert "the 4 largest in modulus of 66" in line and "64 samples" in line
    assert "the other 62 have |mu| <= 0.081" in line


def test_at_most_six_and_a_pair_kept_whole():
    mu = [0.9 * np.exp(1j * a) for a in (0.1, 0.2, 0.3)]
    mu = mu + [m.conjugate() for m in mu] + [0.5 + 0.2j, 0.5 - 0.2j, 0.01]
    out = text.largest_multipliers(mu, 4)
    shown = out.split(" (")[0].split(", ")
    assert len(shown) == 6 and "of 9" in out and "the other 3" in out
    out = text.largest_multipliers(mu[:6] + [0.95, 0.01, 0.02], 4)  # pair at the cut: kept whole
    assert len(out.split(" (")[0].split(", ")) == 7
    assert text.largest_multipliers([0.5, 0.25], 4) == "0.5+0i, 0.25+0i"  # few: all, as before


def test_the_control_signal_is_named_for_what_it_is():
    ogy = _control("ogy", [0.1, 0.0], actuation="Fm")
    assert ogy.signal_label == "δFm (added to Fm = 0.063)"
    assert "control signal δFm (added to Fm = 0.063): RMS" in text.control(
        types.SimpleNamespace(name="m"), ogy
    )
    assert _control("dlqr", [0.1, 0.0], actuation="u").signal_label == "u (control input)"
    assert _control("linear", [0.1, 0.0]).signal_label == "u (control input)"  # a law


PLAIN = (float, int, bool, str, list, dict, type(None))


def _plain(v, where="summary"):
    assert type(v) in PLAIN, (where, type(v))
    if isinstance(v, dict):
        for k, w in v.items():
            assert type(k) is str
            _plain(w, f"{where}.{k}")
    elif isinstance(v, list):
        for i, w in enumerate(v):
            _plain(w, f"{where}[{i}]")


def test_every_summary_is_plain_python(wang):
    from gearctl.bifurcation.diagram import study
    from gearctl.orbits import Shooting, find_orbit

    fast = Shooting(steps_per_period=64)
    orbit = find_orbit(wang, {"Omega": 1.45}, method=fast)
    _plain(orbit.summary())
    st = study(wang, "Omega", (2.1, 1.8), method=fast, sweep=0)
    assert st.branch.special_points  # a PD: its precision, bracket ... are numbers too
    _plain(st.branch.summary())
    fake = types.SimpleNamespace(
        method="dlqr",
        target=orbit,
        open_loop_multipliers=np.array([-2.4 + 0j, 0.1 + 0j]),
        closed_loop_multipliers=np.array([0.1 + 0.2j, 0.1 - 0.2j]),
        stabilized=np.bool_(True),
        final_distance=np.float64(1e-15),
        control_rms=np.float64(1e-3),
        control_max=np.float64(5e-3),
    )
    _plain(ControlResult.summary(fake))


def _cascade(pd_first, pd_other):
    br = [
        types.SimpleNamespace(
            special_points=[
                types.SimpleNamespace(type="PD", value=a, located=True),
                types.SimpleNamespace(type="PD", value=b, located=True),
            ]
        )
        for a, b in zip(pd_first, pd_other)
    ]
    from gearctl.bifurcation.switching import feigenbaum_ratios

    return types.SimpleNamespace(
        branches=br, pd_values=tuple(pd_first), ratios=feigenbaum_ratios(pd_first)
    )


def test_the_cascade_ratios_are_labelled_against_feigenbaums_constant():
    # wang2017's cascade (studies/results/continuation.md)
    casc = _cascade([1.92194814, 1.81213125, 1.74039767], [1.32461069, 1.56561087, 1.66242064])
    lines = text.cascade_lines(casc)
    assert "estimates of Feigenbaum's delta" in lines[1]
    assert "4.6692016" in lines[1] and "Feigenbaum 1978" in lines[1]
    d1 = (1.81213125 - 1.92194814) / (1.74039767 - 1.81213125)
    assert f": {d1:.4g} (" in lines[1]
    d2 = (1.56561087 - 1.32461069) / (1.66242064 - 1.56561087)
    assert lines[2].endswith(f"): {d2:.4g}")
    # the logistic map's first four PD values: two estimates, both printed
    r = [3.0, 3.449489742783178, 3.544090359551922, 3.564407266095432]
    lines = text.cascade_lines(_cascade(r, [9, 9, 9, 9]))
    assert "4.751, 4.656" in lines[1]
    assert len(lines) == 2  # no second sequence: the other PDs are all one value
