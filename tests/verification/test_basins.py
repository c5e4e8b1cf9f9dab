"""Basins of attraction and the attractor catalogue (gearctl.global_dynamics) against closed forms,
an independent SciPy integration and shooting.

The forced linear oscillator (one attractor everywhere, its steady state and multipliers in
closed form; undamped at an incommensurate frequency, one quasi-periodic attractor on the
closed-form circles); the unforced bistable Duffing oscillator, whose basins are separated by
the stable manifold of the saddle, cell by cell against ``solve_ivp``; ``wang2017`` where two
period-1 or two period-2 responses coexist, against :func:`gearctl.find_orbit` and
``solve_ivp``, and where it is chaotic, its section points and largest exponent against
``solve_ivp`` and Benettin's QR; identical results with 2 threads, after an interruption and on
a dask cluster; per-cell stopping, divergence and cells that settled on nothing; bad input.
"""

import json

import numpy as np
import pytest
from conftest import wang_rhs
from scipy.integrate import solve_ivp

import gearctl
from gearctl import limits
from gearctl.errors import InputError
from gearctl.global_dynamics import BasinResult, attractors, basins
from gearctl.global_dynamics.identify import Catalogue, Entry, refine
from gearctl.model.files import model_from_dict
from gearctl.orbits import find_orbit


def oscillator(accel: str, **params):
    """x' = v, v' = ``accel``, excitation period 2 pi / W (a model written for the test)."""
    return model_from_dict(
        {
            "name": "oscillator",
            "period": "2*pi/W",
            "output": "x",
            "states": [{"name": "x"}, {"name": "v"}],
            "parameters": [{"name": k, "default": v} for k, v in params.items()],
            "equations": {"x": "v", "v": accel},
        }
    )


def sorted_mu(mu) -> np.ndarray:
    mu = np.asarray(mu, complex)
    return mu[np.lexsort((mu.imag, mu.real))]


def same_result(a: BasinResult, b: BasinResult) -> None:
    """Identical labels, periods run and attractors (bit for bit)."""
    np.testing.assert_array_equal(a.labels, b.labels)
    np.testing.assert_array_equal(a.periods_run, b.periods_run)
    assert [x.label for x in a.attractors] == [y.label for y in b.attractors]
    for x, y in zip(a.attractors, b.attractors):
        assert (x.kind, x.period, x.fraction, x.cells, x.stable, x.lyapunov, x.message) == (
            y.kind, y.period, y.fraction, y.cells, y.stable, y.lyapunov, y.message,
        )  # fmt: skip
        np.testing.assert_array_equal(x.state0, y.state0)
        np.testing.assert_array_equal(x.multipliers, y.multipliers)
        np.testing.assert_array_equal(x.samples, y.samples)


# -- the forced linear oscillator: x'' + 2 zeta x' + x = F cos(W t) ---------------------------------
LIN = {"W": 1.3, "zeta": 0.1, "F": 0.5}


@pytest.fixture(scope="module")
def linear():
    return oscillator("F*cos(W*t) - 2*zeta*v - x", **LIN)


@pytest.fixture(scope="module")
def linear_basins(linear):
    return basins(linear, grid=(("x", np.linspace(-2, 2, 9)), ("v", np.linspace(-2, 2, 7))))


def test_linear_oscillator_one_attractor_everywhere(linear_basins):
    r, (W, z, F) = linear_basins, LIN.values()
    assert r.success and r.message == "ok" and r.computed == 63 and r.reused == 0
    assert r.labels.shape == (7, 9) and (r.labels == 0).all()
    (a,) = r.attractors
    assert (a.label, a.kind, a.period, a.stable, a.cells, a.fraction) == (
        "P1-a",
        "periodic",
        1,
        True,
        63,
        1.0,
    )
    # steady state x = Re(X e^{iWt}), X = F / (1 - W^2 + 2i zeta W)
    X = F / (1 - W**2 + 2j * z * W)
    np.testing.assert_allclose(a.state0, [X.real, (1j * W * X).real], rtol=0, atol=1e-8)
    np.testing.assert_array_equal(a.samples[:, 0], a.state0)
    # constant coefficients: multipliers exp(lambda T), lambda = -zeta +- i sqrt(1 - zeta^2)
    lam = -z + np.array([-1j, 1j]) * np.sqrt(1 - z**2)
    mu = np.exp(lam * 2 * np.pi / W)
    np.testing.assert_allclose(sorted_mu(a.multipliers), sorted_mu(mu), rtol=0, atol=1e-8)  # 3e-9
    assert a.lyapunov == pytest.approx(-z, rel=1e-6)  # ln|mu| / T


def test_undamped_incommensurate_oscillator_is_quasi_periodic(linear):
    # zeta = 0, W = sqrt(2): x = X cos(W t) + a free rotation at frequency 1, X = F / (1 - W^2);
    # at t = kT each cell's section points lie on the circle (x - X)^2 + v^2 = r0^2 of its start
    W, F = 2**0.5, LIN["F"]
    xs, vs = [-1.0, 0.5, 1.0], [0.0, 1.0]
    r = basins(linear, {"zeta": 0.0, "W": W}, grid=(("x", xs), ("v", vs)), transient=16, periods=64)
    (a,) = r.attractors
    assert (a.label, a.kind, a.period, a.cells) == ("Q-a", "quasi-periodic", None, 6)
    assert abs(a.lyapunov) < 1e-6 and (r.periods_run == 16 + 64).all()
    X = F / (1 - W**2)
    radius = np.hypot(a.samples[0] - X, a.samples[1]).reshape(6, 64)  # 64 per cell, in order
    Xg, Vg = np.meshgrid(xs, vs)  # the cells in the labels' (row-major) order
    start = np.hypot(Xg - X, Vg).reshape(6, 1)
    # RK4 (144 steps per period) loses 1.7e-7 of the radius over the 80 periods (measured)
    np.testing.assert_allclose(radius, np.repeat(start, 64, axis=1), rtol=0, atol=1e-6)


# -- the unforced bistable Duffing oscillator: x'' + 2 zeta x' - x + x^3 = A cos(W t), A = 0 -------
ZETA = 0.15
DUF = {"W": 1.0, "zeta": ZETA, "A": 0.0}
XS, VS = np.linspace(-2, 2, 15), np.linspace(-2, 2, 11)


def duffing_rhs(t, y):
    x, v = np.reshape(y, (2, -1))
    return np.concatenate([v, -2 * ZETA * v + x - x**3])


def energy(x, v):
    """E = v^2/2 - x^2/2 + x^4/4, non-increasing (dE/dt = -2 zeta v^2); E(saddle) = 0."""
    return v**2 / 2 - x**2 / 2 + x**4 / 4


@pytest.fixture(scope="module")
def duffing():
    return oscillator("A*cos(W*t) - 2*zeta*v + x - x**3", **DUF)


@pytest.fixture(scope="module")
def duffing_basins(duffing):
    return basins(duffing, grid=(("x", XS), ("v", VS)))


def stable_manifold() -> np.ndarray:
    """Points of the saddle's stable manifold: both branches integrated backward from the
    origin along the stable eigenvector until they leave the level E = 5 (beyond the grid's
    box, E <= 4 there; E grows backward, so they do not come back)."""
    lam = -ZETA - np.sqrt(ZETA**2 + 1)
    e = np.array([1.0, lam]) / np.hypot(1.0, lam)

    def out(t, y):
        return energy(*y) - 5.0

    out.terminal = True
    branches = []
    for s in (1, -1):
        sol = solve_ivp(
            duffing_rhs, (0, -100), s * 1e-9 * e, rtol=1e-11, atol=1e-13, events=out,
            dense_output=True,
        )  # fmt: skip
        assert sol.status == 1
        branches.append(sol.sol(np.linspace(0, sol.t[-1], 100_000)).T)
    return np.vstack(branches)


def test_duffing_basins_against_scipy(duffing_basins):
    r = duffing_basins
    X, V = np.meshgrid(XS, VS)  # rows over v, columns over x: the labels' layout
    assert r.labels.shape == X.shape and (r.labels >= 0).all() and r.success
    # the independent reference: every cell by solve_ivp until E < 0; from there it stays in
    # one well (E non-increasing, the wells are the two lobes of E < 0) and tends to its focus
    saddle = (X == 0) & (V == 0)
    sol = solve_ivp(
        duffing_rhs, (0, 40), np.concatenate([X.ravel(), V.ravel()]), rtol=1e-10, atol=1e-12
    )
    xe, ve = np.reshape(sol.y[:, -1], (2, *X.shape))
    assert (energy(xe, ve)[~saddle] < -1e-3).all()  # all trapped by t = 40
    side = np.sign(xe).astype(int)
    # the separatrix: only the saddle cell lies within 1e-3 of it, the next is 6e-3 away, far
    # beyond the error of the engine's RK4 (h = T/144) that might carry a cell across; so no
    # cell but the saddle is excluded
    M = stable_manifold()
    cells = np.stack([X.ravel(), V.ravel()], axis=1)
    dist = np.array([np.hypot(*(M - c).T).min() for c in cells]).reshape(X.shape)
    assert np.array_equal(dist < 1e-3, saddle) and dist[~saddle].min() > 5e-3
    # the attractors: the foci at -1 and +1, then the saddle (a cell exactly on it stays there)
    lo, hi, s = r.attractors
    assert [a.label for a in r.attractors] == ["P1-a", "P1-b", "P1-c"]
    assert (lo.stable, hi.stable, s.stable) == (True, True, False)
    np.testing.assert_allclose(lo.state0, [-1, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(hi.state0, [1, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.state0, [0, 0], rtol=0, atol=1e-12)
    sign = np.array([-1, 1, 0])[r.labels]
    np.testing.assert_array_equal(sign[~saddle], side[~saddle])
    assert (r.labels[saddle] == 2).all()
    assert (lo.cells, hi.cells, s.cells) == (82, 82, 1)  # the symmetry x, v -> -x, -v
    assert sum(a.fraction for a in r.attractors) == pytest.approx(1, abs=1e-15)
    # multipliers exp(lambda T) of the linearisations: x'' + 2 zeta x' + 2 x = 0 at the foci,
    # x'' + 2 zeta x' - x = 0 at the saddle
    T = 2 * np.pi
    focus = np.exp((-ZETA + np.array([-1j, 1j]) * np.sqrt(2 - ZETA**2)) * T)
    for a in (lo, hi):
        # the shooting's RK4 (256 steps per period, h |lambda| = 0.035): 4e-8 measured
        np.testing.assert_allclose(sorted_mu(a.multipliers), sorted_mu(focus), rtol=0, atol=1e-7)
    sad = np.exp((-ZETA + np.array([-1, 1]) * np.sqrt(ZETA**2 + 1)) * T)
    np.testing.assert_allclose(sorted_mu(s.multipliers), sad, rtol=1e-7, atol=0)


def test_grid_layout_and_shared_state(duffing):
    # the grid in the other order: the labels transposed
    r = basins(duffing, grid=(("v", VS), ("x", XS)))
    np.testing.assert_array_equal(r.labels, basins(duffing, grid=(("x", XS), ("v", VS))).labels.T)
    # a third state z' = -a z + x shared by every cell (x0); the grid states take the cells'
    # values. Steady state z = Re(Z e^{iWt}), Z = X / (a + iW); multipliers also exp(-a T)
    W, z, F, a = *LIN.values(), 0.5
    model = model_from_dict(
        {
            "name": "filtered",
            "period": "2*pi/W",
            "output": "x",
            "states": [{"name": "x"}, {"name": "v"}, {"name": "z"}],
            "parameters": [{"name": k, "default": v} for k, v in {**LIN, "a": a}.items()],
            "equations": {"x": "v", "v": "F*cos(W*t) - 2*zeta*v - x", "z": "-a*z + x"},
        }
    )
    r = basins(model, grid=(("v", [-1.0, 1.0]), ("x", [0.0, 2.0])), x0=[9.0, 9.0, 0.7])
    np.testing.assert_array_equal(r.x0, [9.0, 9.0, 0.7])
    (att,) = r.attractors
    X = F / (1 - W**2 + 2j * z * W)
    Z = X / (a + 1j * W)
    np.testing.assert_allclose(att.state0, [X.real, (1j * W * X).real, Z.real], rtol=0, atol=1e-8)
    lam = np.array([-z - 1j * np.sqrt(1 - z**2), -z + 1j * np.sqrt(1 - z**2), -a])
    mu = np.exp(lam * 2 * np.pi / W)
    np.testing.assert_allclose(sorted_mu(att.multipliers), sorted_mu(mu), rtol=0, atol=1e-8)
    with pytest.raises(InputError, match="x0: expected 3 finite numbers"):
        basins(model, grid=(("v", [-1.0, 1.0]), ("x", [0.0, 2.0])), x0=[0.0, 0.0])


def test_attractors_from_starts(duffing):
    # starts inside the wells (E < 0): known without integration
    starts = [[0.5, 0.1], [-0.7, 0.2], [1.3, -0.3], [0.9, 0.0]]
    assert all(energy(*s) < 0 for s in starts)
    found = attractors(duffing, starts=starts, transient=100)
    assert [(a.label, a.cells, a.fraction) for a in found] == [("P1-a", 1, 0.25), ("P1-b", 3, 0.75)]
    np.testing.assert_allclose(found[0].state0, [-1, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(found[1].state0, [1, 0], rtol=0, atol=1e-12)
    # the default: the zero state (the saddle) and Halton points in [-2, 2]^2
    found = attractors(duffing, starts=12)
    assert [a.label for a in found] == ["P1-a", "P1-b", "P1-c"] and found[2].cells == 1
    assert sum(a.cells for a in found) == 12
    with pytest.raises(InputError, match="starts: expected rows of 2 finite numbers"):
        attractors(duffing, starts=[[0.0, np.nan]])
    with pytest.raises(InputError, match="box"):
        attractors(duffing, starts=4, box=[[-1, 1]])
    with limits.override(basin_cells=3), pytest.raises(InputError, match="basin_cells"):
        attractors(duffing, starts=starts)


def test_cycle_of_a_converging_cell_is_its_orbit(linear):
    # a cell spiralling into the P1 orbit can repeat every 2 or 3 periods within the
    # recurrence's tolerance before it repeats every period: the cycle is the P1 orbit
    W, z, F = LIN.values()
    X = F / (1 - W**2 + 2j * z * W)
    star = np.array([X.real, (1j * W * X).real])
    cat = Catalogue(linear, linear.parameter_dict(linear.parameter_values()), np.zeros(0), 1e-5)
    d = np.array([1e-6, -2e-6])
    i = cat.cycle(np.array([star + d, star - d]))
    e = cat.entries[i]
    assert (i, e.kind, e.period, e.stable, e.message) == (0, "periodic", 1, True, "ok")
    np.testing.assert_allclose(e.points, [star], rtol=0, atol=1e-8)
    assert e.orbit.minimal_multiple == 1 and len(e.orbit.multipliers) == 2
    assert cat.cycle(np.array([star + d, star, star - d])) == 0 and len(cat.entries) == 1
    # a resumed run shoots again from the entry's record: the same orbit, bit for bit
    again = Entry.from_record(e.record())
    refine(linear, cat.params, cat.u, again, 1e-5)
    np.testing.assert_array_equal(again.orbit.state0, e.orbit.state0)


def test_no_spurious_subharmonic_in_wang2017(wang):
    # Omega = 2: one P1 orbit (multipliers 0.78 e^{+-i phi}); slow cells once gave a P2 entry
    # whose shooting failed ("an orbit of period 1T instead") beside it
    found = attractors(wang, {"Omega": 2.0, "Fah": 0.05}, starts=8, transient=150)
    assert [(a.label, a.cells, a.message) for a in found] == [("P1-a", 8, "ok")]
    o = find_orbit(wang, {"Omega": 2.0, "Fah": 0.05})
    assert np.abs(o.state0 - found[0].state0).max() < 1e-8


# -- wang2017 where two period-1 responses coexist -----------------------------------------------------
WANG = {"Omega": 0.7, "eps": 0.2, "Fm": 0.1, "Fah": 0.1, "zeta": 0.05}
WGRID = (("x", np.linspace(-3, 3, 25)), ("v", np.linspace(-3, 3, 21)))  # 3 blocks of rows


def wang_variational(t, y, p):
    """The state and the fundamental matrix of ``conftest.wang_rhs`` (the dead zone's slope
    is 0 inside the gap, 1 outside; the field is continuous, so no jump at the contacts)."""
    zeta, eps, Fm, Fah, b, Omega = p
    x, Phi = y[0], y[2:].reshape(2, 2)
    k = 1 + eps * np.cos(Omega * t)
    A = np.array([[0.0, 1.0], [-k * float(abs(x) > b), -2 * zeta]])
    return np.concatenate([wang_rhs(t, y[:2], *p), (A @ Phi).ravel()])


@pytest.fixture(scope="module")
def wang_basins(wang):
    return basins(wang, WANG, grid=WGRID, transient=120)


def test_wang2017_attractors_are_the_shooting_orbits(wang, wang_basins):
    r = wang_basins
    assert [a.label for a in r.attractors] == ["P1-a", "P1-b"]
    assert all(a.stable and a.kind == "periodic" for a in r.attractors)
    assert sum(a.fraction for a in r.attractors) + r.unsettled_fraction == pytest.approx(1)
    assert [a.cells for a in r.attractors] == list(np.bincount(r.labels[r.labels >= 0]))
    assert min(a.fraction for a in r.attractors) > 0.2  # both basins are large
    p = wang.parameter_values(WANG)
    T = wang.excitation_period(p)
    starts = np.array([a.state0 for a in r.attractors])
    api = attractors(wang, WANG, starts=starts, transient=120)
    for a, b in zip(r.attractors, api):
        for guess in (a.state0, a.state0 + 1e-2):  # its own point, and Newton from off it
            o = find_orbit(wang, WANG, guess=guess)
            assert o.success and o.stable and o.minimal_multiple == 1
            assert np.abs(o.state0 - a.state0).max() < 1e-8
            assert np.abs(sorted_mu(o.multipliers) - sorted_mu(a.multipliers)).max() < 1e-8
        assert np.abs(b.state0 - a.state0).max() < 1e-8 and b.cells == 1
        assert np.abs(sorted_mu(b.multipliers) - sorted_mu(a.multipliers)).max() < 1e-8
        # independent of the engine: one period of the hand-written equation and its
        # variational equation by solve_ivp (measured: 7e-9 and 8e-8, the shooting's RK4)
        y0 = np.concatenate([a.state0, np.eye(2).ravel()])
        end = solve_ivp(wang_variational, (0, T), y0, args=(p,), rtol=1e-12, atol=1e-13).y[:, -1]
        assert np.abs(end[:2] - a.state0).max() < 1e-7
        mu = np.linalg.eigvals(end[2:].reshape(2, 2))
        assert np.abs(sorted_mu(mu) - sorted_mu(a.multipliers)).max() < 3e-7
    # the two are different responses (no impact vs impacting): far apart
    assert np.abs(r.attractors[0].state0 - r.attractors[1].state0).max() > 0.1


def test_period_two_attractors_up_to_the_shift(wang):
    # Omega = 1.4, Fah = 0.05: two stable period-2 orbits (neither the other shifted by T)
    P = {"Omega": 1.4, "Fah": 0.05}
    r = basins(wang, P, grid=WGRID, transient=120)
    assert [(a.label, a.period, a.stable) for a in r.attractors] == [
        ("P2-a", 2, True),
        ("P2-b", 2, True),
    ]
    assert r.success and sum(a.cells for a in r.attractors) == r.labels.size
    p = wang.parameter_values(P)
    T = wang.excitation_period(p)
    for a in r.attractors:
        o = find_orbit(wang, P, guess=a.state0, multiple=2)
        assert o.minimal_multiple == 2 and np.abs(o.state0 - a.state0).max() < 1e-8
        assert np.abs(sorted_mu(o.multipliers) - sorted_mu(a.multipliers)).max() < 1e-8
        # its two section points: solve_ivp carries each to the other in one period
        for i in (0, 1):
            y = solve_ivp(wang_rhs, (0, T), a.samples[:, i], args=tuple(p), rtol=1e-11, atol=1e-12)
            assert np.abs(y.y[:, -1] - a.samples[:, 1 - i]).max() < 1e-6
        # started at either phase: one attractor
        (b,) = attractors(wang, P, starts=a.samples.T, transient=120)
        assert (b.label, b.cells) == ("P2-a", 2)
        assert np.abs(b.state0 - a.state0).max() < 1e-10
    a, b = r.attractors
    assert (
        np.abs(a.samples - b.samples).max() > 0.05
        and np.abs(a.samples - b.samples[:, ::-1]).max() > 0.05
    )


def test_chaotic_attractor_against_scipy(wang):
    # Omega = 1.4, Fah = 0.1: chaos everywhere on the grid, one attractor (the clouds merge)
    P, K = {"Omega": 1.4, "Fah": 0.1}, 64
    grid = (("x", np.linspace(-2, 2, 4)), ("v", np.linspace(-2, 2, 3)))
    r = basins(wang, P, grid=grid, transient=40, periods=K)
    (a,) = r.attractors
    assert (a.label, a.kind, a.period, a.multipliers, a.stable, a.cells) == (
        "C-a", "chaotic", None, None, None, 12,
    )  # fmt: skip
    assert (r.labels == 0).all() and (r.periods_run == 40 + K).all()
    assert a.samples.shape == (2, K + 11 * 64)  # the first cell's window, 64 of each other's
    # the first cell's K section points x_1..x_K, one period apart: solve_ivp carries each to
    # the next, and Benettin's QR of the hand-written variational equation along them gives
    # the largest exponent of the same window (less its first period)
    p = wang.parameter_values(P)
    T = wang.excitation_period(p)
    S = a.samples[:, :K].T
    Q, logs, gap = np.eye(2), np.zeros(2), 0.0
    for k in range(K - 1):
        e = solve_ivp(
            wang_variational, (0, T), np.concatenate([S[k], Q.ravel()]), args=(p,), rtol=1e-10,
            atol=1e-12,
        ).y[:, -1]  # fmt: skip
        gap = max(gap, np.abs(e[:2] - S[k + 1]).max())
        Q, R = np.linalg.qr(e[2:].reshape(2, 2))
        logs += np.log(np.abs(np.diag(R)))
    lam = logs / ((K - 1) * T)
    assert gap < 1e-6  # measured 1.4e-8: the engine's RK4 at 144 steps per period
    assert lam.sum() == pytest.approx(-2 * p[0], abs=1e-6)  # Liouville: the trace is -2 zeta
    assert lam[0] > 2e-3 and a.lyapunov == pytest.approx(lam[0], rel=0.03)


def test_workers_resume_and_dask_identical(wang, wang_basins, tmp_path):
    args = dict(grid=WGRID, transient=120)
    same_result(wang_basins, basins(wang, WANG, workers=2, **args))
    # an interruption after the first block of rows, then resume: the same result
    path = tmp_path / "basins.jsonl"

    def stop(done, total):
        if 0 < done < total:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        basins(wang, WANG, checkpoint=path, progress=stop, **args)
    lines = path.read_text().splitlines()
    assert len(lines) == 2 and "basins" in json.loads(lines[0])
    assert json.loads(lines[1])["block"] == 0
    path.write_text("\n".join(lines) + "\n" + lines[-1][:40])  # a line cut mid-write
    again = basins(wang, WANG, checkpoint=path, resume=True, workers=2, **args)
    assert (again.reused, again.computed) == (250, 275)  # 10 rows of 25, then 11 rows
    same_result(wang_basins, again)
    # all blocks from the file: nothing computed
    third = basins(wang, WANG, checkpoint=path, resume=True, **args)
    assert (third.reused, third.computed) == (525, 0)
    same_result(wang_basins, third)
    # another run's checkpoint is refused, naming what differs
    with pytest.raises(InputError, match=r"holds a different basins \(params.Fm differ\)"):
        basins(wang, {**WANG, "Fm": 0.11}, checkpoint=path, resume=True, **args)
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        remote = basins(wang, WANG, scheduler=cluster.scheduler_address, **args)
    same_result(wang_basins, remote)


def test_result_file_and_summary(wang_basins, tmp_path):
    r = wang_basins
    back = gearctl.load(r.save(tmp_path / "basins.json"))
    assert isinstance(back, BasinResult)
    np.testing.assert_array_equal(back.labels, r.labels)
    np.testing.assert_array_equal(back.periods_run, r.periods_run)
    assert [a.label for a in back.attractors] == [a.label for a in r.attractors]
    for a, b in zip(r.attractors, back.attractors):
        np.testing.assert_array_equal(a.state0, b.state0)
        np.testing.assert_array_equal(a.multipliers, b.multipliers)
    s = json.loads(json.dumps(r.summary()))
    assert [g["name"] for g in s["grid"]] == ["x", "v"]
    assert np.array(s["labels"]).shape == (21, 25)
    mu = np.array(s["attractors"][0]["multipliers"])
    np.testing.assert_array_equal(mu[:, 0] + 1j * mu[:, 1], r.attractors[0].multipliers)


# -- per-cell stopping, divergence, cells that settled on nothing -------------------------------------
def test_settled_cells_stop_early(linear_basins, duffing_basins):
    for r in (linear_basins, duffing_basins):
        transient, chunk = r.options["transient"], r.options["chunk"]
        assert (r.periods_run % chunk == 0).all() and r.periods_run.max() < transient / 4
    # the saddle cell is decided after the first chunk (its samples repeat exactly)
    assert duffing_basins.periods_run[5, 7] == 8 and duffing_basins.periods_run.min() == 8
    # cells far from the steady state take longer than those near it
    r = linear_basins
    assert r.periods_run[3, 4] < r.periods_run[0, 0]


def test_divergent_and_not_settled(linear, duffing):
    # negative damping: every cell diverges, one "divergent" entry
    r = basins(linear, {"zeta": -0.1}, grid=(("x", [-1.0, 0.5, 1.0]), ("v", [0.0, 1.0])))
    (a,) = r.attractors
    assert (a.label, a.kind, a.period, a.multipliers, a.cells, a.fraction) == (
        "divergent",
        "divergent",
        None,
        None,
        6,
        1.0,
    )
    assert np.isnan(a.state0).all() and (r.labels == 0).all() and r.success
    # |x| grows like e^{0.1 t} from about 1 to 1e12: a few chunks past ln(1e12)/0.1/T = 57 periods
    T = 2 * np.pi / LIN["W"]
    assert (r.periods_run >= np.log(1e12) / 0.1 / T - 8).all()
    assert (r.periods_run < r.options["transient"]).all()
    # slower growth, e^{0.003 t}: far below the blow-up level after the transient, a positive
    # exponent (0.003) in the window, but the state grows with it: divergent, not chaotic
    r = basins(linear, {"zeta": -0.003}, grid=(("x", [-1.0, 1.0]), ("v", [0.0, 1.0])))
    assert [(a.label, a.cells) for a in r.attractors] == [("divergent", 4)]
    assert (r.periods_run == 200 + 64).all()
    # one chunk of transient and no Lyapunov window: the cells far from the foci settle on nothing
    r = basins(duffing, grid=(("x", [-1.0, 0.0, 1.5]), ("v", [0.0, 1.9])), transient=8, periods=0)
    # the focus at -1 (started on it), the saddle: stable first; +1 was not met
    assert [(a.label, a.stable) for a in r.attractors] == [("P1-a", True), ("P1-b", False)]
    np.testing.assert_allclose(
        [a.state0 for a in r.attractors], [[-1, 0], [0, 0]], rtol=0, atol=1e-12
    )
    np.testing.assert_array_equal(r.labels, [[0, 1, -1], [-1, -1, -1]])
    assert (
        not r.success and r.message == "4 of 6 cells settled on nothing within transient + periods"
    )
    assert r.unsettled_fraction == pytest.approx(4 / 6)
    assert sum(a.fraction for a in r.attractors) + r.unsettled_fraction == pytest.approx(1)


# -- bad input -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "grid, message",
    [
        (None, r"grid: expected two \(state name, values\) pairs"),
        ((("x", [0, 1]),), "grid: expected two .* got 1"),
        ((("x", [0, 1]), ("w", [0, 1])), "grid: 'w' is not a state of model oscillator"),
        ((("x", [0, 1]), ("x", [2, 3])), "grid: the two states must differ, got 'x' twice"),
        ((("x", [0]), ("v", [0, 1])), r"grid: x needs a sequence of two or more .* \(1,\)"),
        ((("x", np.eye(2)), ("v", [0, 1])), r"grid: x needs a sequence .* shape \(2, 2\)"),
        ((("x", [0, 1]), ("v", [0, np.inf])), "grid: v has a value that is not finite: inf"),
        ((("x", [0, 1]), ("v", [0, np.nan])), "grid: v has a value that is not finite: nan"),
        ((("x", ["a", "b"]), ("v", [0, 1])), r"grid: x needs numbers, got \['a', 'b'\]"),
        (3, r"grid: expected two \(state name, values\) pairs"),
    ],
)
def test_bad_grid(linear, grid, message):
    with pytest.raises(InputError, match=message):
        basins(linear, grid=grid)


def test_bad_options(linear):
    grid = (("x", np.linspace(0, 1, 4)), ("v", np.linspace(0, 1, 3)))
    with limits.override(basin_cells=10), pytest.raises(InputError, match="basin_cells"):
        basins(linear, grid=grid)
    with pytest.raises(InputError, match="resume=True needs checkpoint="):
        basins(linear, grid=grid, resume=True)
    with pytest.raises(InputError, match="match_tol"):
        basins(linear, grid=grid, match_tol=0)
    with pytest.raises(InputError, match="transient"):
        basins(linear, grid=grid, transient=0)
    with pytest.raises(InputError, match="workers"):
        basins(linear, grid=grid, workers=0)
    with pytest.raises(InputError, match="nope"):
        basins(linear, {"nope": 1.0}, grid=grid)
