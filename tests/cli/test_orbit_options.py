"""``gearctl orbit``: --guess reaches the saddle between two folds; --multiple reports the
minimal orbit; the time printed is the search's, not a compilation's."""

import json
import time

import numpy as np
import pytest
from conftest import run
from variational import flow

from gearctl.orbits import find_orbit

# Wang et al. 2017's pair between the two folds of its period-1 branch (Omega = 0.652 and
# 0.778 at these values): three period-1 orbits coexist at Omega = 0.7
FOLDS = {"Omega": 0.7, "eps": 0.2, "Fm": 0.1, "Fah": 0.1, "zeta": 0.05}
SETS = [a for k, v in FOLDS.items() for a in ("--set", f"{k}={v}")]
SADDLE_GUESS = [1.2, 0.2]


@pytest.fixture(scope="module")
def three(wang):
    """The three period-1 orbits at FOLDS, from three guesses: (large stable, saddle, small stable)."""
    return [find_orbit(wang, FOLDS, guess=g) for g in ([-1.0, 0.0], SADDLE_GUESS, [1.0, 0.0])]


def test_three_coexisting_period_one_orbits(wang, three):
    large, saddle, small = three
    states = np.array([o.state0 for o in three])
    gaps = [np.abs(states[i] - states[j]).max() for i, j in ((0, 1), (0, 2), (1, 2))]
    assert min(gaps) > 0.05, states  # three different orbits
    assert large.stable and small.stable and not saddle.stable
    assert large.y_range[1] - large.y_range[0] > 0.5 > small.y_range[1] - small.y_range[0]
    mu = saddle.multipliers
    assert abs(mu[0].imag) < 1e-12 and mu[0].real > 1 and abs(mu[1]) < 1  # a saddle
    # each closes under an independent integration (SciPy DOP853, restarted at the contacts)
    T = 2 * np.pi / FOLDS["Omega"]
    p = wang.parameter_values(FOLDS)
    for o in three:
        xT, M = flow(wang, o.state0, p, 0.0, T)
        assert np.abs(xT - o.state0).max() < 1e-7
        order = lambda z: (-round(abs(z), 6), z.imag)  # noqa: E731 -- conjugates by sign
        mu_ref = sorted(np.linalg.eigvals(M), key=order)
        mu = sorted(o.multipliers, key=order)
        assert np.allclose(mu, mu_ref, atol=1e-6), (mu, mu_ref)


def test_cli_without_a_guess_returns_the_stable_large_orbit(capsys, three):
    code, out, _ = run(capsys, "orbit", "wang2017", *SETS, "--json")
    assert code == 0
    assert np.allclose(json.loads(out)["state0"], three[0].state0, atol=1e-9)


def test_cli_guess_returns_the_saddle_with_its_multipliers(capsys, wang, three):
    guess = ",".join(map(str, SADDLE_GUESS))
    code, out, err = run(capsys, "orbit", "wang2017", *SETS, "--guess", guess, "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    saddle = three[1]
    assert data["stable"] is False
    assert np.allclose(data["state0"], saddle.state0, rtol=0, atol=1e-12)  # the Python API's
    assert np.abs(np.array(data["state0"]) - three[0].state0).max() > 0.05
    assert np.abs(np.array(data["state0"]) - three[2].state0).max() > 0.05
    mu = [complex(*m) for m in data["multipliers"]]
    assert np.allclose(mu, saddle.multipliers, atol=1e-12)
    assert mu[0].real > 1 and abs(mu[0].imag) < 1e-12
    code, out, _ = run(capsys, "orbit", "wang2017", *SETS, "--guess", guess)
    assert code == 0 and "->  fold" in out and f"x={saddle.state0[0]:.10g}" in out


@pytest.mark.parametrize(
    "guess, message",
    [
        (
            "1,2,3",
            "error: --guess: expected 2 numbers, one per state (x, v) of model wang2017, got 3",
        ),
        ("1", "error: --guess: expected 2 numbers, one per state (x, v) of model wang2017, got 1"),
        ("1,a", "error: argument --guess: expected comma-separated numbers, got '1,a'"),
        ("1,inf", "error: argument --guess: expected finite numbers, got '1,inf'"),
    ],
)
def test_cli_guess_of_the_wrong_size(capsys, guess, message):
    code, out, err = run(capsys, "orbit", "wang2017", "--guess", guess)
    assert code == 2 and out == "" and err == message + "\n"


def test_python_guess_of_the_wrong_size_names_the_argument(wang):
    from gearctl.errors import InputError

    with pytest.raises(InputError, match="^guess: expected 2 values, got 3$"):
        find_orbit(wang, guess=[1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    "multiple, minimal, traversed",
    [(3, 1, 3), (4, 2, 2), (6, 2, 3)],
)
def test_cli_multiple_reports_the_minimal_orbit(
    capsys, wang, tmp_path, multiple, minimal, traversed
):
    """At Omega = 1.45 the attractor is the period-2 orbit and the period-1 orbit is unstable:
    no period-3 or period-4 orbit is found, the period-1 (3T) or period-2 (4T) one is."""
    code, out, err = run(
        capsys,
        *("orbit", "wang2017", "--set", "Omega=1.45", "--multiple", str(multiple), "--json"),
        *("--out", str(tmp_path)),
    )
    assert code == 0
    assert err == (
        f"note: the orbit found for --multiple {multiple} has minimal period {minimal}T, not "
        f"{multiple}T (it is the period-{minimal} orbit traversed {traversed} times); "
        f"reported: that period-{minimal} orbit and its own multipliers\n"
    )
    data = json.loads(out)
    ref = find_orbit(wang, {"Omega": 1.45}, multiple=minimal)  # the minimal orbit itself
    assert ref.minimal_multiple == minimal
    assert data["multiple"] == minimal and data["requested_multiple"] == multiple
    assert data["period"] == pytest.approx(minimal * 2 * np.pi / 1.45, rel=1e-14)
    # the same orbit, from one of its Poincare points x(kT) (6T may start at the other one)
    k = int(
        np.argmin([np.abs(data["state0"] - x).max() for x in ref.x[:, : 256 * minimal : 256].T])
    )
    assert np.allclose(data["state0"], ref.x[:, 256 * k], atol=1e-9)
    assert np.allclose([complex(*m) for m in data["multipliers"]], ref.multipliers, atol=1e-7)
    assert data["stable"] is ref.stable
    saved = json.loads((tmp_path / "orbit.json").read_text())["data"]
    assert saved["multiple"] == saved["minimal_multiple"] == minimal


def test_cli_true_period_two_orbit_has_no_note(capsys, tmp_path):
    code, out, err = run(
        capsys,
        *("orbit", "wang2017", "--set", "Omega=1.45", "--multiple", "2", "--json"),
        *("--out", str(tmp_path)),
    )
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["multiple"] == 2 and "requested_multiple" not in data and data["stable"]
    saved = json.loads((tmp_path / "orbit.json").read_text())["data"]
    assert saved["minimal_multiple"] == 2


def test_the_time_printed_does_not_count_the_engine_build(capsys, monkeypatch):
    """A slow first engine build (as a compilation is) happens before the search's clock; the
    text says how long it took, on its own line."""
    import gearctl.engine as eng
    from gearctl.model.files import load_model

    model = load_model("wang2017")  # a fresh Model object: no engine yet in this process
    real, built = eng.engine, []

    def slow_first(m):
        if m not in built:
            built.append(m)
            time.sleep(0.6)
        return real(m)

    monkeypatch.setattr(eng, "engine", slow_first)
    orbit = find_orbit(model, {"Omega": 1.2})
    assert built == [model] and orbit.elapsed_s < 0.5  # the 0.6 s build is not search time

    built.clear()  # the command's first engine call is slow again
    code, out, _ = run(capsys, "orbit", "wang2017")
    assert code == 0
    first, *_, last = out.splitlines()
    seconds = float(first.rsplit(", ", 1)[1].split(" s)")[0])
    assert seconds < 0.5
    assert last.startswith("  not counted in that time: 0.6 s building the model's compiled ")


def test_if_the_minimal_orbit_cannot_be_closed_the_found_one_is_labelled(capsys, monkeypatch):
    import dataclasses

    import gearctl.orbits

    real = gearctl.orbits.find_orbit

    def failing_second(*args, **kwargs):
        orbit = real(*args, **kwargs)
        return dataclasses.replace(orbit, success=False) if kwargs["multiple"] == 1 else orbit

    monkeypatch.setattr(gearctl.orbits, "find_orbit", failing_second)
    code, out, err = run(
        capsys, "orbit", "wang2017", "--set", "Omega=1.45", "--multiple", "3", "--json"
    )
    assert code == 0 and err.count("\n") == 1
    assert err.startswith("note: the orbit found for --multiple 3 has minimal period 1T, not 3T")
    assert err.endswith("; reported as found: its multipliers are those of the 3T map\n")
    data = json.loads(out)
    assert data["multiple"] == 3 and "requested_multiple" not in data
