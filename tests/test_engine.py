"""The engine against closed forms: a stiffness that jumps in time (Meissner's equation)."""

import casadi as ca
import numpy as np
import pytest
from scipy.linalg import expm

from gearctl import Model, Parameter, State, waveforms
from gearctl.engine import engine
from gearctl.orbits import Shooting, find_orbit


def meissner(contact_ratio=1.6, ratio=1.8):
    """x'' + 2 zeta x' + k(t) x = F cos(Omega t), k the rectangular mesh wave (double contact over eps - 1)."""
    return Model("meissner", [State("x"), State("v")],
                 [Parameter("zeta", 0.05), Parameter("F", 0.2), Parameter("Omega", 1.3, min=0, strict_min=True)],
                 rhs=lambda s: [s.v, s.F * ca.cos(s.Omega * s.t) - 2 * s.zeta * s.v
                                - waveforms.rectangular_mesh(s.Omega * s.t, contact_ratio, ratio) * s.x],
                 period=lambda s: 2 * ca.pi / s.Omega, output=lambda s: s.x)


def exact_monodromy(zeta, Omega, contact_ratio=1.6, ratio=1.8):
    """Product of the constant-coefficient exponentials: k_hi on the first (eps - 1) T, k_lo on the rest."""
    d = contact_ratio - 1
    k_lo = 1 / (1 + (ratio - 1) * d)
    k_hi = ratio * k_lo
    T = 2 * np.pi / Omega

    def A(k):
        return np.array([[0.0, 1.0], [-k, -2 * zeta]])

    return expm(A(k_lo) * (1 - d) * T) @ expm(A(k_hi) * d * T)


def test_jumps_in_time_are_recorded():
    s = meissner().symbolic
    assert s.jump_expr.size2() == 2 and s.switch_expr.numel() == 0


@pytest.mark.parametrize("Omega", [1.3, 2.9])
def test_meissner_monodromy_to_1e8(Omega):
    """The jump instants (0 and (eps - 1) T) fall between grid points: the engine steps to them, so the
    monodromy keeps RK4's order (a fixed grid stepping across them would be first order)."""
    m = meissner()
    p = m.parameter_values({"Omega": Omega})
    M = engine(m).run(np.zeros((1, 2)), p, steps_per_period=256, count=256, tangent="x").tangent[0]
    np.testing.assert_allclose(M, exact_monodromy(0.05, Omega), rtol=0, atol=1e-8)
    errs = [np.abs(engine(m).run(np.zeros((1, 2)), p, steps_per_period=n, count=n, tangent="x").tangent[0]
                   - exact_monodromy(0.05, Omega)).max() for n in (32, 64)]
    assert np.log2(errs[0] / errs[1]) > 3.5  # fourth order through the jumps


def test_shooting_multipliers_on_the_rectangular_stiffness():
    m = meissner()
    orbit = find_orbit(m, {"Omega": 1.3}, method=Shooting())
    exact = np.sort_complex(np.linalg.eigvals(exact_monodromy(0.05, 1.3)))
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), exact, rtol=0, atol=1e-8)
    # the periodic response of the linear system: (I - M) x0 = x_T(0), with x_T(0) from the engine
    p = m.parameter_values({"Omega": 1.3})
    xT0 = engine(m).run(np.zeros((1, 2)), p, steps_per_period=256, count=256).x[0]
    np.testing.assert_allclose(orbit.state0, np.linalg.solve(np.eye(2) - exact_monodromy(0.05, 1.3), xT0),
                               rtol=0, atol=1e-8)
