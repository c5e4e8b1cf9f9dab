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
