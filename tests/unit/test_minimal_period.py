"""``PeriodicOrbit.minimal_multiple``: an nT orbit that is a shorter orbit traversed n/m times
says so, by both methods, in its file too."""

import json

import numpy as np
import pytest
from variational import flow

import gearctl
from gearctl.orbits import Collocation, Shooting, find_orbit
from gearctl.orbits.find import minimal_multiple

AT = {"Omega": 1.45}  # wang2017: unstable period-1 orbit inside the stable period-2 attractor


@pytest.mark.parametrize("method", [Shooting(), Collocation()], ids=["shooting", "collocation"])
@pytest.mark.parametrize("multiple, minimal", [(1, 1), (2, 2), (3, 1), (4, 2)])
def test_minimal_multiple_by_both_methods(wang, method, multiple, minimal):
    orbit = find_orbit(wang, AT, method=method, multiple=multiple)
    assert orbit.multiple == multiple and orbit.minimal_multiple == minimal
    # independently (SciPy DOP853 from x(0)): x(mT) returns for the minimal m only
    p = wang.parameter_values(AT)
    T = 2 * np.pi / 1.45
    xT, _ = flow(wang, orbit.state0, p, 0.0, minimal * T)
    assert np.abs(xT - orbit.state0).max() < 1e-7
    if minimal > 1:
        x1, _ = flow(wang, orbit.state0, p, 0.0, T)
        assert np.abs(x1 - orbit.state0).max() > 0.1  # a true period-2 orbit


def test_the_nT_multipliers_are_powers_of_the_minimal_ones(wang):
    p1, p3 = (find_orbit(wang, AT, multiple=n) for n in (1, 3))
    assert np.allclose(
        np.sort_complex(p3.multipliers), np.sort_complex(p1.multipliers**3), rtol=1e-6
    )


def test_a_shorter_return_outside_the_tolerance_is_not_minimal(wang):
    """The tolerance is relative: a period-2 orbit whose x(T) misses x(0) by more than 1e-6 of
    its size is period 2, however close."""
    orbit = find_orbit(wang, AT, multiple=2)
    p = wang.parameter_values(AT)
    assert minimal_multiple(wang, orbit, p) == 2
    near = orbit.x.copy()
    near[:, 256] = orbit.state0 + 2e-6 * np.abs(orbit.x).max()  # x(T) 2e-6 away
    moved = type(orbit)(**{**orbit.__dict__, "x": near})
    assert minimal_multiple(wang, moved, p) == 2
    near[:, 256] = orbit.state0 + 5e-7 * np.abs(orbit.x).max()  # within 1e-6: returns at T
    moved = type(orbit)(**{**orbit.__dict__, "x": near})
    assert minimal_multiple(wang, moved, p) == 1


def test_minimal_multiple_in_the_file_and_back(wang, tmp_path):
    orbit = find_orbit(wang, AT, multiple=4)
    path = orbit.save(tmp_path / "orbit.json", wang)
    data = json.loads(path.read_text())["data"]
    assert data["minimal_multiple"] == 2 and data["multiple"] == 4
    back = gearctl.load(path)
    assert back.minimal_multiple == 2 and isinstance(back.minimal_multiple, int)
    del data["minimal_multiple"]  # a file written before the field: not checked
    old = tmp_path / "old.json"
    old.write_text(json.dumps({**json.loads(path.read_text()), "data": data}))
    assert gearctl.load(old).minimal_multiple is None


def test_failed_search_is_not_checked(wang):
    orbit = find_orbit(wang, AT, multiple=3, max_iter=1, guess=[3.0, 3.0], throw=False)
    assert not orbit.success and orbit.minimal_multiple is None
