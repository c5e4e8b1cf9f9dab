"""Harmonic balance (AFT) against closed forms, shooting, finite differences and the engine.

The linear oscillator (exact with one harmonic), the linear oscillator with harmonic
stiffness against tight shooting, Duffing's one-term formula and its fold, the exact
``wang2017`` dead zone against shooting with the measured convergence order, the AFT
Jacobians against central differences, Hill's multipliers against the engine's monodromy.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from gearctl.errors import InputError
from gearctl.model.files import model_from_dict
from gearctl.orbits import HarmonicBalance, Shooting, find_orbit

LINEAR = {"eps": 0.0, "b": 0.0, "zeta": 0.2, "Fm": 0.3, "Fah": 0.4, "Omega": 1.3}


def duffing(zeta=0.05, gamma=0.3, F=0.1, W=1.2):
    """x'' + 2 zeta x' + x + gamma x^3 = F cos(W t), written for the test."""
    return model_from_dict(
        {
            "name": "duffing",
            "period": "2*pi/W",
            "output": "x",
            "states": [{"name": "x"}, {"name": "v"}],
            "parameters": [
                {"name": "W", "default": W, "min": 0.0, "strict_min": True},
                {"name": "zeta", "default": zeta},
                {"name": "gamma", "default": gamma},
                {"name": "F", "default": F},
            ],
            "equations": {"x": "v", "v": "F*cos(W*t) - 2*zeta*v - x - gamma*x**3"},
        }
    )


def one_term(A, W, zeta=0.05, gamma=0.3, F=0.1):
    """The classic one-term harmonic balance of Duffing's equation (Nayfeh & Mook 1979, eq. 4.1.21):
    A^2 [(1 - W^2 + 3/4 gamma A^2)^2 + (2 zeta W)^2] - F^2 = 0."""
    return A**2 * ((1 - W**2 + 0.75 * gamma * A**2) ** 2 + (2 * zeta * W) ** 2) - F**2


def test_linear_oscillator_is_exact_with_one_harmonic(wang):
    # x'' + 2 zeta x' + x = Fm + Fah W^2 cos W t: x = Fm + Re(X e^{iWt}), X = Fah W^2/(1 - W^2 + 2i zeta W)
    o = find_orbit(wang, LINEAR, method=HarmonicBalance(harmonics=1))
    W, z = LINEAR["Omega"], LINEAR["zeta"]
    X = LINEAR["Fah"] * W**2 / (1 - W**2 + 2j * z * W)
    np.testing.assert_allclose(o.state0, [LINEAR["Fm"] + X.real, (1j * W * X).real], atol=1e-13)
    d, p = o.discretisation, wang.parameter_values(LINEAR)
    a0, a, b = d.coefficients(o.unknowns)
    assert d.amplitudes(o.unknowns, p) == pytest.approx([LINEAR["Fm"], abs(X)], abs=1e-13)
    # constant coefficients: Hill is exact, M = expm(A nT)
    from scipy.linalg import expm

    M = expm(np.array([[0, 1], [-1, -2 * z]]) * 2 * np.pi / W)
    np.testing.assert_allclose(d.hill(o.unknowns, p, np.zeros(1)).monodromy, M, atol=1e-12)
    np.testing.assert_allclose(o.monodromy, M, atol=1e-8)  # the engine's RK4, 256 steps
    assert d.time_residual(o.unknowns, p, np.zeros(1)) < 1e-13


@pytest.mark.parametrize("H", [4, 10])
def test_harmonic_stiffness_against_shooting(wang, H):
    # linear, stiffness 1 + eps cos W t (Mathieu-type): smooth, so the series converges
    # geometrically; at H = 4 the error is ~1e-6, at H = 10 at shooting's own accuracy
    params = {**LINEAR, "eps": 0.4}
    ref = find_orbit(wang, params, method=Shooting(steps_per_period=2048))
    o = find_orbit(wang, params, method=HarmonicBalance(harmonics=H))
    tol = {4: 3e-5, 10: 1e-10}[H]
    np.testing.assert_allclose(o.state0, ref.state0, atol=tol)
    np.testing.assert_allclose(o.floquet.multipliers, ref.floquet.multipliers, atol=max(tol, 1e-8))
    # smooth coefficients: Hill converges like the orbit
    d, p, u = o.discretisation, wang.parameter_values(params), np.zeros(1)
    np.testing.assert_allclose(
        d.hill_multipliers(o.unknowns, p, u), ref.floquet.multipliers, atol=max(tol, 1e-9)
    )


def test_duffing_one_harmonic_is_the_classic_formula():
    # with H = 1 and N = 8 x 3 >= 4H + 1 points the cubic term is projected exactly: the one-term
    # formula holds to round-off
    m = duffing()
    for W in (0.8, 1.0, 1.3):
        o = find_orbit(m, {"W": W}, method=HarmonicBalance(harmonics=1))
        a0, a, b = o.discretisation.coefficients(o.unknowns)
        A = float(np.hypot(a[0, 0], b[0, 0]))
        assert abs(a0[0]) < 1e-14
        assert abs(one_term(A, W)) < 1e-14
        # more harmonics: close to shooting (the one-term error is ~ gamma A^3 / 32)
        o7 = find_orbit(m, {"W": W}, method=HarmonicBalance(harmonics=7))
        ref = find_orbit(m, {"W": W}, method=Shooting(steps_per_period=1024))
        np.testing.assert_allclose(o7.state0, ref.state0, atol=1e-10)


def test_duffing_fold_by_continuation_with_one_harmonic():
    from gearctl.bifurcation import ContinuationOptions, continuation

    gamma, zeta, F = 0.3, 0.02, 0.1
    m = duffing(zeta=zeta, gamma=gamma, F=F, W=1.0)
    br = continuation(
        m,
        "W",
        (1.0, 1.8),
        method=HarmonicBalance(harmonics=1, monodromy="engine"),
        options=ContinuationOptions(),
    )
    # (the folds are zeros of the tangent's W component, whatever the monodromy; with one
    # harmonic Hill's copies lambda + ik omega are not resolved near a fold of this strongly
    # nonlinear response, so its multipliers jump there and the step control stalls)
    folds = sorted(s.value for s in br.special_points if s.type == "LP")
    assert len(folds) == 2

    # the folds of the one-term formula: with s = A^2 it is the cubic
    # 9/16 g^2 s^3 + 3/2 g sigma s^2 + (sigma^2 + 4 zeta^2 W^2) s - F^2 = 0, sigma = 1 - W^2,
    # whose double roots (zero discriminant) are the folds
    def discriminant(W):
        sig = 1 - W**2
        a, b, c, d = 9 / 16 * gamma**2, 1.5 * gamma * sig, sig**2 + 4 * zeta**2 * W**2, -(F**2)
        return 18 * a * b * c * d - 4 * b**3 * d + b**2 * c**2 - 4 * a * c**3 - 27 * a**2 * d**2

    grid = np.linspace(1.0, 1.8, 801)
    D = discriminant(grid)
    expected = [
        brentq(discriminant, grid[i], grid[i + 1]) for i in np.nonzero(np.diff(np.sign(D)))[0]
    ]
    assert len(expected) == 2
    np.testing.assert_allclose(folds, expected, atol=1e-6)


def _central(f, x, h):
    x = np.asarray(x, float)
    cols = []
    for i in range(x.size):
        e = np.zeros(x.size)
        e[i] = h * max(1.0, abs(x[i]))
        cols.append((f(x + e) - f(x - e)) / (2 * e[i]))
    return np.column_stack(cols)


def test_aft_jacobians_against_central_differences(wang):
    # on the exact dead zone, at an orbit with contact and separation (a point where no grid
    # point sits within the difference step of a kink: the residual is smooth there)
    params = {"Omega": 1.2}
    o = find_orbit(wang, params, method=HarmonicBalance(harmonics=6, oversampling=4))
    d, w = o.discretisation, o.unknowns + 1e-3 * np.sin(np.arange(o.unknowns.size))
    p, u = wang.parameter_values(params), np.array([0.01])
    Jw, Jp, Ju = d.jacobian(w, p, u)
    np.testing.assert_allclose(Jw, _central(lambda v: d.residual(v, p, u), w, 1e-7), atol=2e-7)
    np.testing.assert_allclose(Jp, _central(lambda q: d.residual(w, q, u), p, 1e-7), atol=2e-7)
    np.testing.assert_allclose(Ju, _central(lambda v: d.residual(w, p, v), u, 1e-7), atol=2e-7)
    r, dw = d.newton_step(w, p, u)
    np.testing.assert_allclose(Jw @ dw, -r, atol=1e-12)
    assert np.abs(Jp).max() > 0.1  # Omega moves the grid and omega: not a vacuous check


@pytest.fixture(scope="module")
def wang_reference(wang):
    return {
        W: find_orbit(wang, {"Omega": W}, method=Shooting(steps_per_period=4096))
        for W in (1.2, 2.0)
    }


def test_wang2017_against_shooting_converges_at_the_measured_order(wang, wang_reference):
    # the dead zone's kink: x is C^2 with a jumping third derivative, so its coefficients decay
    # like k^-4 and the v coefficients like k^-3; measured (H = 5..40, oversampling 16, Omega
    # 1.2 and 2.0; the max over the orbit against shooting with 4096 steps per period): the
    # error of x falls like H^-2.8 and H^-2.6 (H^-3 asymptotically), that of v, the larger,
    # like H^-2.0 and H^-1.9
    Hs = np.array([5, 10, 20, 40])
    for W, ref in wang_reference.items():
        p, errs = wang.parameter_values({"Omega": W}), []
        for H in Hs:
            o = find_orbit(
                wang,
                {"Omega": W},
                method=HarmonicBalance(harmonics=int(H), oversampling=16),
                guess=ref,
            )
            X = o.discretisation.evaluate(o.unknowns, p, ref.t)
            errs.append(np.abs(X - ref.x).max(axis=1))
        errs = np.array(errs)
        slope_x, slope_v = (np.polyfit(np.log(Hs), np.log(errs[:, i]), 1)[0] for i in (0, 1))
        assert -3.4 < slope_x < -2.4, slope_x
        assert -2.3 < slope_v < -1.7, slope_v
        assert errs[-1].max() < 2e-5


def test_hill_against_engine_monodromy(wang, wang_reference):
    # the engine's monodromy of the reconstructed orbit converges like the orbit; Hill's more
    # slowly on the dead zone (the jumps of the Jacobian on the grid), but it converges too
    W, ref = 1.2, wang_reference[1.2]
    p, u = wang.parameter_values({"Omega": W}), np.zeros(1)
    hill, engine = [], []
    for H in (10, 40, 80):
        o = find_orbit(
            wang, {"Omega": W}, method=HarmonicBalance(harmonics=H, oversampling=16), guess=ref
        )
        d = o.discretisation
        hill.append(np.abs(d.hill_multipliers(o.unknowns, p, u) - ref.floquet.multipliers).max())
        engine.append(
            np.abs(d.monodromy_multipliers(o.unknowns, p, u) - ref.floquet.multipliers).max()
        )
        assert d.multiplier_disagreement(o.unknowns, p, u) == pytest.approx(
            np.abs(
                d.hill_multipliers(o.unknowns, p, u) - d.monodromy_multipliers(o.unknowns, p, u)
            ).max(),
            abs=1e-12,
        )
    assert hill[0] > hill[1] > hill[2] and hill[2] < 3e-3
    assert engine[0] > engine[2] and engine[2] < 1e-6


def test_adaptive_raises_the_harmonics_until_the_time_residual_is_met(wang):
    o = find_orbit(wang, {"Omega": 1.2}, method=HarmonicBalance(harmonics=5, adaptive=5e-3))
    d, p = o.discretisation, wang.parameter_values({"Omega": 1.2})
    assert d.H > 5 and o.options["harmonics"] == d.H
    assert d.time_residual(o.unknowns, p, np.zeros(1)) <= 5e-3
    assert d.amplitudes(o.unknowns, p).shape == (d.H + 1,)


def test_bad_settings_are_refused():
    for bad in (
        {"harmonics": 0},
        {"oversampling": 1},
        {"adaptive": -1.0},
        {"hill": "x"},
        {"monodromy": "x"},
    ):
        with pytest.raises(InputError):
            HarmonicBalance(**bad)


def test_wang2017_branch_special_points_match_shooting(wang):
    # the period-1 branch, Omega 2.5 -> 0.5: shooting's PD, PD, LP, LP are (1.92195, 1.32461,
    # 0.57677, 0.75000); at H = 20 HB's are within 5e-5 of them (measured: 1e-6, 1e-6, 5e-5,
    # 1e-6), at H = 40 within 1e-6
    from gearctl.bifurcation import continuation

    ref = continuation(wang, "Omega", (2.5, 0.5), method=Shooting(steps_per_period=1024))
    br = continuation(wang, "Omega", (2.5, 0.5), method=HarmonicBalance(harmonics=20))
    assert br.success and br.method == "harmonic" and br.method_options["harmonics"] == 20
    got = sorted((s.type, s.value) for s in br.special_points)
    want = sorted((s.type, s.value) for s in ref.special_points)
    assert [t for t, _ in got] == [t for t, _ in want] == ["LP", "LP", "PD", "PD"]
    np.testing.assert_allclose([v for _, v in got], [v for _, v in want], atol=1e-4)


def test_period_two_discretisation_contains_the_period_one_orbit(wang):
    # the grid over 2T is the period-1 grid twice: the period-1 HB orbit, written with the even
    # harmonics of Omega/2, solves the period-2 equations to round-off, and its multipliers there
    # are the squares of the period-1 ones
    from gearctl.orbits.harmonic import HarmonicBalanceProblem

    method = HarmonicBalance(harmonics=10)
    p, u = wang.parameter_values({"Omega": 2.0}), np.zeros(1)
    o = find_orbit(wang, {"Omega": 2.0}, method=method)
    two = HarmonicBalanceProblem(wang, 2, method, 20)
    C1 = o.discretisation._plain(o.unknowns)
    C2 = np.zeros((41, 2))
    C2[0] = C1[0]
    C2[3::4], C2[4::4] = C1[1::2], C1[2::2]  # harmonic k of Omega = harmonic 2k of Omega/2
    w2 = two.unknowns(C2)
    assert np.abs(two.residual(w2, p, u)).max() < 1e-13
    np.testing.assert_allclose(two.state0(w2), o.state0, atol=1e-14)
    np.testing.assert_allclose(
        np.sort_complex(two.monodromy_multipliers(w2, p, u)),
        np.sort_complex(o.floquet.multipliers**2),
        atol=1e-9,
    )
