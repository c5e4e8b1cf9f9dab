r"""Periodic orbits of the forced gear models, by shooting, collocation or harmonic balance, with exact monodromy matrices.

Find :math:`x(t)` with :math:`\dot x = f(t, x, p, u)` and :math:`x(nT) = x(0)` (:math:`T` the
excitation period, :math:`n` the ``multiple``), its monodromy
:math:`M = \partial x(nT)/\partial x(0)` and Floquet multipliers. One entry function,
:func:`find_orbit`, with the method as an object. What lives where:

``find.py``
    :func:`find_orbit`: the method, the guesses, the Newton solve with refits, the result.
``orbit.py``
    :class:`PeriodicOrbit`, the result (file kind ``orbit``).
``protocol.py``
    :class:`Discretisation`, the protocol continuation and Floquet code use, and :class:`Trajectory`.
``shooting.py``
    :class:`Shooting` and :class:`ShootingProblem`: single or multiple shooting on the engine's RK4.
``collocation.py``
    :class:`Collocation` and :class:`CollocationProblem`: orthogonal collocation, mesh adaptation.
``collocation_equations.py``
    The collocation coefficients and the CasADi Functions of the collocation equations.
``harmonic.py``
    :class:`HarmonicBalance` and :class:`HarmonicBalanceProblem`: multi-harmonic balance by AFT.
``harmonic_hill.py``
    Hill's method: the Floquet exponents of a harmonic-balance orbit.
``switchings.py``
    The contact/separation instants the collocation mesh is split at.
``guesses.py``
    The initial guesses (simulated attractor, a state, a previous orbit).
``newton.py``
    The one damped Newton method of gearctl and the continuation's bordered system.
``floquet.py``
    :class:`Floquet`: multipliers, exponents, stability class, Liouville check.
"""

from gearctl.orbits.collocation import Collocation, CollocationProblem
from gearctl.orbits.collocation_equations import collocation_coefficients
from gearctl.orbits.find import METHODS, REFITS, find_orbit
from gearctl.orbits.floquet import Floquet
from gearctl.orbits.harmonic import HarmonicBalance, HarmonicBalanceProblem
from gearctl.orbits.harmonic_hill import HillResult
from gearctl.orbits.orbit import PeriodicOrbit
from gearctl.orbits.protocol import Discretisation, Trajectory
from gearctl.orbits.shooting import Shooting, ShootingProblem

__all__ = [
    "METHODS",
    "REFITS",
    "Collocation",
    "CollocationProblem",
    "Discretisation",
    "Floquet",
    "HarmonicBalance",
    "HarmonicBalanceProblem",
    "HillResult",
    "PeriodicOrbit",
    "Shooting",
    "ShootingProblem",
    "Trajectory",
    "collocation_coefficients",
    "find_orbit",
]
