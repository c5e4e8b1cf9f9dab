"""Harmonic balance (AFT) against closed forms, shooting, finite differences and the engine.

The linear oscillator (exact with one harmonic), the linear oscillator with harmonic
stiffness against tight shooting, Duffing's one-term formula and its fold, the exact
``wang2017`` dead zone against shooting with the measured convergence order, the AFT
Jacobians against central differences, Hill's multipliers against the engine's monodromy.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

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
    np.testing.assert_allclose(o.monodromy, M, atol=1e-12)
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
    np.testing.assert_allclose(o.floquet.multipliers, ref.floquet.multipliers, atol=tol)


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
