"""Feedback design: cost of the verification steps against baselines in the same process.

1. Closed-loop monodromy of the nonlinear sampled loop: ``loop_monodromy`` (chain rule through the AD
   hold maps) vs central finite differences of the nonlinear loop (2 n runs of one orbit period), for
   dlqr (1 hold) and Pyragas (32 holds, augmented state of dimension 66).
2. The controlled run (60 periods of dlqr from 2 % off the section 3.2 orbit): ``run_loop`` (compiled
   step-aligned RK4 hold maps) vs a SciPy DOP853 loop (rtol 1e-10) with the same held input, with the
   distance between the two runs' last states.

Prints ratios (baseline time / ours). Run: ``python benchmarks/feedback.py``.
"""

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

from gearctl.feedback import (
    SampledLaw,
    design_dlqr,
    design_pyragas,
    hold_maps,
    lifted_terms,
    linearise,
    loop_monodromy,
    pyragas_terms,
    run_loop,
)
from gearctl.model.files import load_model
from gearctl.orbits import find_orbit

SEC32 = dict(eps=2.51, Fm=0.063, Fah=0.02, zeta=0.34, Omega=1.2)


def best(f, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.parse_args()
    model = load_model("wang2017")
    p = model.parameter_values(SEC32)
    orbit = find_orbit(model, SEC32)
    lin1 = linearise(model, orbit)
    lin32 = linearise(model, orbit, holds=32)
    laws = {
        "dlqr, 1 hold": SampledLaw(lifted_terms(design_dlqr(lin1)), lin1),
        "pyragas, 32 holds": SampledLaw(pyragas_terms(design_pyragas(lin32)[0], 32), lin32),
    }
    print("1. closed-loop monodromy of the nonlinear loop")
    for name, law in laws.items():
        t_ad, J = best(lambda: loop_monodromy(law))
        D = J.shape[0]

        def fd():
            # perturb every entry of the augmented state: the delay line holds the past deviations
            d = 1e-6
            cols = []
            for i in range(D):
                e = np.zeros(D)
                e[i] = d
                outs = []
                for s in (1, -1):
                    X = _run_augmented(model, p, law, orbit, s * e)
                    outs.append(X)
                cols.append((outs[0] - outs[1]) / (2 * d))
            return np.column_stack(cols)

        t_fd, Jfd = best(fd, repeat=1)
        print(
            f"   {name}: chain rule {t_ad * 1e3:.2f} ms, finite differences {t_fd * 1e3:.1f} ms, "
            f"ratio {t_fd / t_ad:.0f}x, max |difference| {np.abs(J - Jfd).max():.1e} (dimension {D})"
        )

    print("2. controlled run, 60 periods of dlqr")
    law = laws["dlqr, 1 hold"]
    x0 = orbit.state0 + np.array([0.02, -0.02])
    t_ours, (X, A) = best(lambda: run_loop(model, p, law, x0, 60))
    f, T = model.functions.rhs, orbit.period

    def scipy_loop():
        x = x0.copy()
        for k in range(60):
            a = law.command(0, [(x - orbit.state0)[:, None]]).ravel()
            x = solve_ivp(
                lambda t, z: np.array(f(t, z, p, a)).ravel(),
                (0, T),
                x,
                method="DOP853",
                rtol=1e-10,
                atol=1e-12,
            ).y[:, -1]
        return x

    t_sp, xs = best(scipy_loop, repeat=1)
    print(
        f"   run_loop {t_ours * 1e3:.1f} ms, SciPy DOP853 loop {t_sp * 1e3:.0f} ms, ratio {t_sp / t_ours:.0f}x, "
        f"last states differ by {np.abs(X[:, 0, -1] - xs).max():.1e}"
    )


def _run_augmented(model, p, law, orbit, dz):
    """One orbit period of the nonlinear loop from the target with the augmented state shifted by ``dz``."""
    lin = law.lin
    n, lag = lin.Phi.shape[0], law.lag
    history = [
        dz[i * n : (i + 1) * n][:, None] for i in range(lag + 1)
    ]  # e_0, e_{-1}, ..., e_{-lag}
    seg = hold_maps(model, 256, lin.holds)
    M, L = lin.G.shape[0], 256 // lin.holds
    x = orbit.state0[:, None] + history[0]
    out = [history[0]]
    for j in range(M):
        e = x - lin.x_ref[:, j : j + 1]
        history = [e] + history[:lag] if j else history
        a = law.command(j, history).ravel()
        x = seg.end(x, (j % lin.holds) * L, p, a)[0].reshape(-1, 1)
        out.insert(0, x - lin.x_ref[:, (j + 1) % M : (j + 1) % M + 1])
    return np.vstack(out[: lag + 1]).ravel()


if __name__ == "__main__":
    main()
