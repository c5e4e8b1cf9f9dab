"""Benchmark: periodic orbit plus monodromy of wang2017 at several Omega, gearctl against SciPy.

gearctl: ``find_orbit`` by shooting (compiled step-aligned RK4 map with AD sensitivities,
256 steps per period) and by collocation (degree 4, 60 intervals, mesh split at the
contacts). Baselines a SciPy user writes today, with a hand-written NumPy field:

- ``fsolve`` on x - P(x) with the Jacobian I - M, P and M from ``solve_ivp`` (DOP853, rtol 1e-10)
  on the state + variational system;
- ``solve_bvp`` (tol 1e-8) on the periodic boundary-value problem, then M from the same
  variational integration along its solution.

Every method starts from the same state (the mean of a simulated attractor's Poincare
samples, which is near the orbit, stable or not). Errors of x(0) and of the multipliers are
against a tight reference (collocation, degree 5, 160 intervals). Times are per call after a
warm-up (compilation and graph building excluded; they are printed separately).
Run: ``python benchmarks/orbit.py [--quick]``.
"""

import argparse
import time

import numpy as np
from scipy.integrate import solve_bvp, solve_ivp
from scipy.optimize import fsolve

from gearctl.model.files import load_model
from gearctl.orbits import Collocation, Shooting, find_orbit
from gearctl.simulation import simulate


def field(zeta, eps, Fm, Fah, b, Omega):
    def f(t, z):
        x, v = z[0], z[1]
        k = 1 + eps * np.cos(Omega * t)
        force = np.where(x > b, x - b, np.where(x < -b, x + b, 0.0))
        return np.array([v, Fm + Fah * Omega**2 * np.cos(Omega * t) - 2 * zeta * v - k * force])

    def variational(t, z):
        x = z[0]
        k = 1 + eps * np.cos(Omega * t)
        A = np.array([[0.0, 1.0], [-k * (abs(x) > b), -2 * zeta]])
        return np.r_[f(t, z[:2]), (A @ z[2:].reshape(2, 2)).ravel()]

    return f, variational


def period_and_monodromy(variational, x0, T):
    sol = solve_ivp(
        variational, (0, T), np.r_[x0, 1.0, 0, 0, 1], method="DOP853", rtol=1e-10, atol=1e-12
    )
    return sol.y[:2, -1], sol.y[2:, -1].reshape(2, 2)


def scipy_fsolve(p, x0):
    T = 2 * np.pi / p["Omega"]
    _, var = field(**p)
    x = fsolve(
        lambda x: x - period_and_monodromy(var, x, T)[0],
        x0,
        fprime=lambda x: np.eye(2) - period_and_monodromy(var, x, T)[1],
        xtol=1e-12,
    )
    return x, np.linalg.eigvals(period_and_monodromy(var, x, T)[1])


def scipy_bvp(p, x0):
    T = 2 * np.pi / p["Omega"]
    f, var = field(**p)
    t = np.linspace(0, T, 200)
    guess = solve_ivp(f, (0, T), x0, t_eval=t, rtol=1e-8).y
    sol = solve_bvp(f, lambda a, b: a - b, t, guess, tol=1e-8, max_nodes=100000)
    x = sol.sol(0.0)
    return x, np.linalg.eigvals(period_and_monodromy(var, x, T)[1])


def timed(fn, repeat):
    fn()
    t0 = time.perf_counter()
    for _ in range(repeat):
        out = fn()
    return (time.perf_counter() - t0) / repeat, out


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--quick", action="store_true", help="Omega = 1.45 only, fewer repeats")
    args = ap.parse_args()
    quick = args.quick
    model = load_model("wang2017")
    omegas = [1.45] if quick else [1.2, 1.45, 1.8, 2.5]
    repeat = 2 if quick else 5
    print(f"{'Omega':>6} {'method':>22} {'time s':>9} {'ratio':>7} {'err x(0)':>9} {'err mu':>9}")
    for Om in omegas:
        p = dict(model.defaults, Omega=Om)
        x0 = simulate(model, {"Omega": Om}, transient=200, periods=40).poincare.mean(axis=1)
        ref = find_orbit(
            model, {"Omega": Om}, method=Collocation(intervals=160, degree=5), guess=x0
        )
        mu_ref = np.sort_complex(ref.multipliers)

        def gearctl_run(m):
            o = find_orbit(model, {"Omega": Om}, method=m, guess=x0)
            return o.state0, o.multipliers

        t_build = time.perf_counter()
        gearctl_run(Collocation())
        t_build = time.perf_counter() - t_build
        runs = [
            ("gearctl shooting", lambda: gearctl_run(Shooting())),
            ("gearctl collocation", lambda: gearctl_run(Collocation())),
            ("scipy fsolve+solve_ivp", lambda: scipy_fsolve(p, x0)),
            ("scipy solve_bvp", lambda: scipy_bvp(p, x0)),
        ]
        results = [
            (name, *timed(fn, 1 if name.startswith("scipy") and not quick else repeat))
            for name, fn in runs
        ]
        baseline = min(t for name, t, _ in results if name.startswith("scipy"))
        for name, t, (x, mu) in results:
            err_mu = np.abs(np.sort_complex(mu) - mu_ref).max()
            print(
                f"{Om:6.2f} {name:>22} {t:9.4f} {baseline / t:7.1f} {np.abs(x - ref.state0).max():9.1e} {err_mu:9.1e}"
            )
        print(
            f"{'':6} first collocation call (graph building included): {t_build:.3f} s;"
            f" ratio = fastest SciPy baseline / method"
        )


if __name__ == "__main__":
    main()
