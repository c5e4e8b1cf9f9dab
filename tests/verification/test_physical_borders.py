"""Only the physical fluctuation borders by default (issue 15, item 8): inside the valid range of
the parameter (declared range, positive stiffness) and converged under truncation; ``all=True``
for every eigenvalue. Checked against Meissner's exact characteristic equation (piecewise
constant stiffness: the monodromy is a product of two matrix exponentials)."""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq
from test_engine import meissner_kappa

from gearctl import linear
from gearctl.linear.fourier import linear_state, positive_stiffness_range

OMEGA, ZETA, D = 1.9, 0.02, 0.6  # double contact over (eps - 1) T = 0.6 T, k_hi/k_lo = 1.8


def _k(kappa):
    """The two stiffness levels of the rectangular wave (unit mean) at ``kappa``."""
    return 1 + kappa * (1 / (1 + 0.8 * D) - 1), 1 + kappa * (1.8 / (1 + 0.8 * D) - 1)


def _expm2(A):
    """exp(A) of a 2 x 2 matrix in closed form: e^s [cosh q I + sinh(q)/q (A - s I)]."""
    s = np.trace(A) / 2
    B = A - s * np.eye(2)
    q = np.sqrt(complex(-np.linalg.det(B)))
    shq = np.sinh(q) / q if abs(q) > 1e-12 else 1.0
    return (np.exp(s) * (np.cosh(q) * np.eye(2) + shq * B)).real


def _char(kappa, sign):
    T = 2 * np.pi / OMEGA
    k_lo, k_hi = _k(kappa)
    A = lambda k: np.array([[0.0, 1.0], [-k, -2 * ZETA]])  # noqa: E731
    M = _expm2(A(k_lo) * (1 - D) * T) @ _expm2(A(k_hi) * D * T)
    return np.linalg.det(np.eye(2) - sign * M)


def test_the_closed_form_exponential():
    A = np.array([[0.0, 1.0], [-2.3, -0.1]])
    np.testing.assert_allclose(_expm2(A), expm(A), rtol=1e-12, atol=1e-14)


def test_the_valid_range_is_where_the_stiffness_is_positive():
    m = meissner_kappa()
    p = m.parameter_values({"Omega": OMEGA, "zeta": ZETA})
    lo, hi = positive_stiffness_range(m, p, linear_state(m, p), m.parameter_names.index("kappa"))
    # k_lo = 1 - kappa 0.8 D / (1 + 0.8 D) > 0 and k_hi = 1 + kappa 0.8 (1 - D) / (1 + 0.8 D) > 0
    assert hi == pytest.approx((1 + 0.8 * D) / (0.8 * D), rel=1e-12)
    assert lo == pytest.approx(-(1 + 0.8 * D) / (0.8 * (1 - D)), rel=1e-12)


def test_default_borders_are_the_exact_ones_in_the_valid_range():
    m = meissner_kappa()
    hi = (1 + 0.8 * D) / (0.8 * D)  # 3.08: beyond it k_lo < 0
    grid = np.linspace(1e-6, hi - 1e-9, 2000)  # kappa >= 0: its declared min
    exact = sorted(
        brentq(_char, a, b, args=(s,), xtol=1e-14)
        for s in (1, -1)
        for a, b in zip(grid[:-1], grid[1:])
        if _char(a, s) * _char(b, s) < 0
    )
    assert len(exact) >= 1
    got = linear.fluctuation_borders(m, "kappa", {"Omega": OMEGA, "zeta": ZETA}, harmonics=40)
    assert [v for v, _ in got] == pytest.approx(exact, rel=1e-3)
    assert all(type(v) is float for v, _ in got)
    every = linear.fluctuation_borders(
        m, "kappa", {"Omega": OMEGA, "zeta": ZETA}, harmonics=40, all=True
    )
    values = np.array([v for v, _ in every])
    assert len(every) > 3 * len(got) and values.min() < -100 and values.max() > 100
    assert all(type(v) is float for v, _ in every)


def test_zajicek2017_gives_its_one_border_at_omega_1():
    from gearctl.model.files import load_model

    m = load_model("zajicek2017")
    got = linear.fluctuation_borders(m, "kappa", {"Omega": 1.0})
    every = linear.fluctuation_borders(m, "kappa", {"Omega": 1.0}, all=True)
    assert len(every) > 50  # the truncation artefacts of the issue (kappa -6339 .. 6950)
    # the physical one: converged (against 80 harmonics) and inside 0 <= kappa < 2.63
    ref = linear.fluctuation_borders(m, "kappa", {"Omega": 1.0}, harmonics=80, all=True)
    near = min(ref, key=lambda b: abs(b[0] - 0.8153))
    assert len(got) == 1 and got[0][1] == near[1] == "T"
    assert got[0][0] == pytest.approx(near[0], rel=1e-6)
    assert type(got[0][0]) is float
