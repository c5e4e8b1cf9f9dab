"""Two-parameter maps (gearctl.global_dynamics.parameter_map) against the one-parameter sweep,
periodic orbits found by shooting with their Floquet multipliers, and the two-parameter
continuation; identical numbers with 2 threads, after an interruption and on a dask cluster."""

import json

import numpy as np
import pytest

import gearctl
from gearctl import limits
from gearctl.errors import InputError
from gearctl.global_dynamics import ParameterMap, map_curves, parameter_map
from gearctl.orbits import find_orbit
from gearctl.sweeps import sweep

OMEGA = np.linspace(0.5, 2.5, 5)
FM = np.linspace(0.02, 0.2, 3)
SHORT = dict(transient=100, periods=64)


def _same(a: ParameterMap, b: ParameterMap) -> None:
    np.testing.assert_array_equal(a.period, b.period)
    np.testing.assert_array_equal(a.lyapunov, b.lyapunov)
    np.testing.assert_array_equal(a.rms, b.rms)
    np.testing.assert_array_equal(a.kind, b.kind)


@pytest.fixture(scope="module")
def fresh(wang):
    return parameter_map(wang, ("Omega", OMEGA), ("Fm", FM), **SHORT)


@pytest.mark.parametrize("start, chain", [("fresh", "fresh"), ("follow", "carry")])
def test_each_row_is_the_one_parameter_sweep(wang, fresh, start, chain):
    m = (
        fresh
        if start == "fresh"
        else parameter_map(wang, ("Omega", OMEGA), ("Fm", FM), start=start, **SHORT)
    )
    assert m.period.shape == m.lyapunov.shape == m.rms.shape == m.kind.shape == (3, 5)
    for j, fm in enumerate(FM):
        row = sweep(wang, "Omega", OMEGA, {"Fm": fm}, start=chain, workers=1, **SHORT).points
        assert [q.multiple or 0 for q in row] == m.period[j].tolist()
        assert [q.lyapunov for q in row] == m.lyapunov[j].tolist()  # exactly: the same lanes
        assert [q.rms for q in row] == m.rms[j].tolist()
        assert [q.kind for q in row] == m.kind[j].tolist()
    assert m.success and m.computed == 15 and m.reused == 0
    assert (m.period == 1).any() and (m.period != 1).any()  # not one class everywhere


def test_period_one_cells_are_the_stable_orbits(wang):
    """Where shooting finds a stable period-1 orbit (the only one: above the folds, and above
    Fm = 0.1 where no period-2 response coexists with it), the map's cell is period 1 with the
    orbit's DTE RMS and its largest exponent is ln|mu_1| / T of the orbit's largest Floquet
    multiplier."""
    omega, fm = np.array([1.2, 1.9, 2.2]), np.array([0.12, 0.18])
    m = parameter_map(wang, ("Omega", omega), ("Fm", fm))
    for (j, i), p in np.ndenumerate(m.period):
        orbit = find_orbit(wang, {"Omega": omega[i], "Fm": fm[j]})
        assert orbit.stable and p == 1 and m.kind[j, i] == "periodic"
        rms = np.sqrt(np.trapezoid(orbit.y**2, orbit.t) / orbit.period)
        assert abs(m.rms[j, i] - rms) < 1e-6 * rms  # measured <= 2e-9
        # the multipliers are a complex pair (|mu| = exp(-zeta T)): the QR estimate of one
        # exponent of a pair converges like 1/K (K = 100 kept periods; measured up to 9e-4)
        lam = np.log(np.abs(orbit.multipliers).max()) / orbit.period
        assert abs(m.lyapunov[j, i] - lam) < 2e-3


def test_pd_curve_lies_between_period_one_and_two(wang):
    """Each period-doubling point of the two-parameter continuation lies between map cells of
    period 1 and period 2 on its row (0.06 either side)."""
    fm = np.array([0.045, 0.055])
    curves = map_curves(wang, ("Omega", np.linspace(0.5, 2.5, 3)), ("Fm", fm), samples=2)
    assert curves.message == "ok"
    pd = [tuple(p) for c in curves.curves if c.type == "PD" for p in c.points]
    right = {f: w for w, f in pd if w > 1.7}  # the period-2 window's upper end, Omega ~ 1.9
    assert sorted(right) == fm.tolist()
    delta = 0.06
    omega = np.sort([w + s for w in right.values() for s in (-delta, delta)])
    m = parameter_map(wang, ("Omega", omega), ("Fm", fm))
    for j, f in enumerate(fm):
        i = int(np.searchsorted(omega, right[f]))
        below, above = m.period[j, i - 1], m.period[j, i]
        assert omega[i - 1] < right[f] < omega[i]
        assert (below, above) == (2, 1), (f, right[f], m.period[j])


def test_workers_and_resume_identical(wang, fresh, tmp_path):
    _same(fresh, parameter_map(wang, ("Omega", OMEGA), ("Fm", FM), workers=2, **SHORT))
    # an interruption after two rounds of a followed map, then resume: the same numbers
    path = tmp_path / "map.jsonl"
    args = dict(start="follow", checkpoint=path, **SHORT)
    whole = parameter_map(wang, ("Omega", OMEGA), ("Fm", FM), start="follow", **SHORT)

    def stop(done, total):
        if done >= 6:  # two rounds of 3 rows
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        parameter_map(wang, ("Omega", OMEGA), ("Fm", FM), progress=stop, **args)
    lines = path.read_text().splitlines()
    assert len(lines) == 1 + 6 and json.loads(lines[0])["sweep"]["param2"] == "Fm"
    path.write_text("\n".join(lines) + "\n" + lines[-1][:40])  # a line cut mid-write
    again = parameter_map(wang, ("Omega", OMEGA), ("Fm", FM), resume=True, **args)
    assert (again.reused, again.computed) == (6, 9)
    _same(whole, again)
    # another map's checkpoint is refused, naming what differs
    with pytest.raises(InputError, match="values2"):
        parameter_map(wang, ("Omega", OMEGA), ("Fm", FM[:2]), resume=True, **args)


def test_dask_cluster_identical(wang, fresh):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        remote = parameter_map(
            wang, ("Omega", OMEGA), ("Fm", FM), scheduler=cluster.scheduler_address, **SHORT
        )
    _same(fresh, remote)


def test_result_file_and_summary(fresh, tmp_path):
    path = fresh.save(tmp_path / "map.json")
    back = gearctl.load(path)
    assert isinstance(back, ParameterMap)
    _same(fresh, back)
    assert back.period.dtype.kind == "i" and back.values2.tolist() == FM.tolist()
    s = fresh.summary()
    json.dumps(s)  # plain types
    assert s["cells"] == 15 and sum(s["classes"].values()) == 15
    d = fresh.to_dict()
    assert np.array(d["period"]).shape == (3, 5) and isinstance(d["kind"][0][0], str)


def test_bad_input(wang):
    with pytest.raises(InputError, match="param2"):
        parameter_map(wang, ("Omega", OMEGA), ("Omega", FM))
    with pytest.raises(InputError, match="nope"):
        parameter_map(wang, ("Omega", OMEGA), ("nope", FM))
    with pytest.raises(InputError, match="at least 2"):
        parameter_map(wang, ("Omega", OMEGA), ("Fm", [0.1]))
    with pytest.raises(InputError, match="start"):
        parameter_map(wang, ("Omega", OMEGA), ("Fm", FM), start="carry")
    with limits.override(map_cells=10), pytest.raises(InputError, match="map_cells"):
        parameter_map(wang, ("Omega", OMEGA), ("Fm", FM))
