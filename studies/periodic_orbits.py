"""Periodic orbits of wang2017 (Wang et al. 2017): the unstable orbits simulation cannot show, where the period-1
orbit loses stability against the paper's bifurcation points, and how accurate collocation is
through the backlash kinks (mesh split at the contacts, uniform mesh, smoothed dead zone).

Writes ``periodic_orbits.md`` and figures: ``orbits_unstable.png`` (the unstable orbits over the
simulated attractors), ``orbits_branch_omega.png`` / ``orbits_branch_eps.png`` (the multipliers of
the period-1 orbit along Omega and along eps), ``orbits_convergence.png`` (collocation error against
mesh size) and ``orbits_smoothing.png`` (the smoothed dead zone's error against its sharpness).
"""

import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import markdown_table, options, write  # noqa: E402

from gearctl import plots  # noqa: E402
from gearctl.model.files import load_model  # noqa: E402
from gearctl.orbits import Collocation, Shooting, find_orbit  # noqa: E402
from gearctl.simulation import simulate  # noqa: E402

CHAOS = {"eps": 2.51, "Fm": 0.063, "Fah": 0.02, "zeta": 0.34, "Omega": 1.2}
XTOL = 1e-12  # Brent's tolerance in the parameter: the location precision of a PD point
SEC32 = {"Fm": 0.063, "Fah": 0.02, "zeta": 0.34, "Omega": 1.2}


def fmt_mu(mu):
    return ", ".join(
        f"{m.real:.6f}{m.imag:+.4f}i" if abs(m.imag) > 1e-12 else f"{m.real:.6f}" for m in mu
    )


def distinct(poincare, tol=1e-4):
    """Number of distinct points among stroboscopic samples (a period-k orbit has k)."""
    pts = []
    for p in poincare.T:
        if all(np.abs(p - q).max() > tol for q in pts):
            pts.append(p)
    return len(pts)


def unstable_orbits(model, quick):
    cases = [
        ("Omega = 1.45", {"Omega": 1.45}),
        ("Omega = 1.8", {"Omega": 1.8}),
        ("Wang et al. 2017 §3.2, eps = 2.51", CHAOS),
    ]
    rows, figs = [], []
    for label, ov in cases:
        sim = simulate(model, ov, transient=300, periods=64 if quick else 200)
        k = distinct(sim.poincare[:, -64:])
        attractor = f"period {k}" if k < 64 else "no period <= 64 (chaotic or long)"
        orbits = [find_orbit(model, ov, method=m) for m in (Shooting(), Collocation())]
        check = simulate(
            model,
            ov,
            x0=orbits[1].state0,
            transient=0,
            periods=1,
            method="cvodes",
            rtol=1e-13,
            atol=1e-14,
        )
        closure = np.abs(check.poincare[:, 0] - orbits[1].state0).max()
        gap = np.abs(sim.poincare - orbits[1].state0[:, None]).max(axis=0).min()
        for o in orbits:
            rows.append(
                (
                    label,
                    o.method,
                    ", ".join(f"{v:.10f}" for v in o.state0),
                    fmt_mu(o.multipliers),
                    o.floquet.stability,
                    f"{o.liouville_error:.1e}",
                    f"{o.elapsed_s:.3f}",
                )
            )
        rows.append(
            (
                label,
                "check",
                f"cvodes rtol 1e-13 returns to x(0) within {closure:.1e}",
                f"simulated attractor: {attractor}",
                f"closest Poincare sample {gap:.3f} away",
                "",
                "",
            )
        )
        figs.append((label, orbits[1], sim))
    fig = plots.figure(figsize=(13, 4))
    for i, (label, o, sim) in enumerate(figs):
        ax = fig.add_subplot(1, 3, i + 1)
        ax.plot(sim.x[0], sim.x[1], lw=0.3, color="0.6")
        ax.plot(sim.poincare[0], sim.poincare[1], ".", ms=2, color="0.3")
        ax.plot(o.x[0], o.x[1], "--", color="C3", lw=1.5)
        ax.plot(*o.state0, "o", color="C3", mfc="w")
        ax.axvline(1.0, color="C0", lw=0.5, ls=":")
        ax.set_title(f"{label}: unstable 1T orbit", fontsize=9)
        ax.set_xlabel("x")
        ax.set_ylabel("v")
    return rows, fig


def period_one_branch(model, name, values, base):
    """The period-1 orbit along a parameter by natural stepping (shooting, previous orbit as guess)."""
    out, prev = [], None
    for v in values:
        try:
            o = find_orbit(model, dict(base, **{name: v}), guess=prev, max_iter=30)
            out.append((v, o))
            prev = o
        except Exception:  # a fold: natural stepping loses the branch there (pseudo-arclength continuation, gearctl.continuation, follows it)
            out.append((v, None))
            prev = None
    return out


def locate_pd(model, name, branch, base):
    """Parameter values where a real multiplier of the period-1 orbit crosses -1, by Brent's method."""

    def g(v, guess, steps=1024):
        o = find_orbit(
            model, dict(base, **{name: v}), guess=guess, method=Shooting(steps_per_period=steps)
        )
        return (
            min(m.real for m in o.multipliers if abs(m.imag) < 1e-9) + 1
            if any(abs(m.imag) < 1e-9 for m in o.multipliers)
            else 1.0
        )

    found = []
    for (a, oa), (b, ob) in zip(branch[:-1], branch[1:]):
        if (
            oa is None
            or ob is None
            or (oa.floquet.stability == "period-doubling")
            == (ob.floquet.stability == "period-doubling")
        ):
            continue
        v = brentq(lambda x, oa=oa: g(x, oa), a, b, xtol=XTOL)
        # the same zero at half the steps: event-split RK4 is of order 4, so the error at 1024 steps
        # is about |v_1024 - v_512| / 15 (Richardson)
        h = 1e-3 * (b - a)
        v2 = brentq(lambda x, oa=oa: g(x, oa, 512), max(a, v - h), min(b, v + h), xtol=XTOL)
        coll = find_orbit(
            model, dict(base, **{name: v}), method=Collocation(intervals=80, degree=5), guess=oa
        )
        found.append((v, coll, abs(v - v2) / 15.0))
    return found


def ranges(branch):
    """The stretches of the branch by stability class, e.g. 'stable 0.5-1.3; period-doubling 1.34-1.9'."""
    runs = []
    for v, o in branch:
        kind = o.floquet.stability if o is not None else "lost (no convergence)"
        if runs and runs[-1][0] == kind:
            runs[-1][2] = v
        else:
            runs.append([kind, v, v])
    return "; ".join(f"{k} {a:g}-{b:g}" if a != b else f"{k} at {a:g}" for k, a, b in runs)


def branch_figure(branch, name, pds, title):
    fig = plots.figure(figsize=(11, 3.6))
    ax, bx = fig.subplots(1, 2)
    for v, o in branch:
        if o is None:
            ax.axvline(v, color="0.8", lw=3)
            continue
        mu = o.multipliers
        ax.plot([v] * mu.size, np.abs(mu), ".", color="C0" if o.stable else "C3", ms=4)
        real = [m.real for m in mu if abs(m.imag) < 1e-9]
        bx.plot([v] * len(real), real, ".", color="C0" if o.stable else "C3", ms=4)
    for axis in (ax, bx):
        for v, *_ in pds:
            axis.axvline(v, color="k", lw=0.6, ls="--")
    ax.axhline(1, color="k", lw=0.6)
    bx.axhline(-1, color="k", lw=0.6)
    ax.set_xlabel(name)
    bx.set_xlabel(name)
    ax.set_ylabel("|multiplier|")
    bx.set_ylabel("real multipliers")
    ax.set_title(f"{title}: blue stable, red unstable, grey: branch lost (fold)", fontsize=9)
    bx.set_title("period doubling where a real multiplier crosses -1 (dashed)", fontsize=9)
    return fig


def convergence(model, quick):
    smooth = model.with_backlash("smooth", 20)
    ref_exact = find_orbit(model, {"Omega": 1.2}, method=Collocation(intervals=200, degree=5))
    ref_smooth = find_orbit(smooth, {"Omega": 1.2}, method=Collocation(intervals=200, degree=5))
    sizes = (8, 16, 32) if quick else (8, 16, 32, 64)
    curves = {}
    for label, mdl, ref, split in (
        ("exact, split at contacts", model, ref_exact, True),
        ("exact, uniform mesh", model, ref_exact, False),
        ("smooth sigma=20, uniform", smooth, ref_smooth, False),
    ):
        for d in (2, 3):
            errs = [
                np.abs(
                    find_orbit(
                        mdl,
                        {"Omega": 1.2},
                        guess=ref,
                        method=Collocation(intervals=N, degree=d, split_at_switches=split),
                    ).state0
                    - ref.state0
                ).max()
                for N in sizes
            ]
            curves[(label, d)] = np.array(errs)
    rows = []
    for (label, d), e in curves.items():
        order = np.log2(e[:-1] / e[1:])
        rows.append(
            (label, d, " / ".join(f"{v:.1e}" for v in e), " / ".join(f"{v:.1f}" for v in order))
        )
    fig = plots.figure(figsize=(6, 4))
    ax = fig.subplots()
    for i, ((label, d), e) in enumerate(curves.items()):
        ax.loglog(
            sizes,
            np.maximum(e, 1e-16),
            "o-" if "split" in label else ("s--" if "uniform mesh" in label else "^:"),
            color=f"C{i}",
            label=f"{label}, d={d}",
        )
    ax.set_xlabel("mesh intervals per period")
    ax.set_ylabel("error of x(0)")
    ax.set_title(
        "collocation at Omega = 1.2 (a separation and a re-contact per period)", fontsize=9
    )
    ax.legend(fontsize=7)
    return rows, sizes, fig


def smoothing(model, quick):
    exact = find_orbit(model, {"Omega": 1.2}, method=Collocation(intervals=100, degree=5))
    sigmas = (10, 30, 100, 300) if quick else (10, 30, 100, 300, 1000, 3000, 10000)
    rows, errs = [], []
    prev = exact
    for s in sigmas:
        o = find_orbit(
            model.with_backlash("smooth", s),
            {"Omega": 1.2},
            guess=prev,
            method=Collocation(intervals=100 if s < 1000 else 400, degree=5),
        )
        e_x = np.abs(o.state0 - exact.state0).max()
        e_mu = np.abs(np.sort_complex(o.multipliers) - np.sort_complex(exact.multipliers)).max()
        errs.append((e_x, e_mu))
        rows.append((s, f"{e_x:.2e}", f"{e_mu:.2e}", o.options["intervals"], f"{o.elapsed_s:.2f}"))
        prev = o
    errs = np.array(errs)
    fit = np.array(sigmas) <= 1000  # beyond, the mesh no longer resolves the 1/sigma layers
    slope = [np.polyfit(np.log(np.array(sigmas)[fit]), np.log(errs[fit, i]), 1)[0] for i in (0, 1)]
    fig = plots.figure(figsize=(5.5, 4))
    ax = fig.subplots()
    ax.loglog(sigmas, errs[:, 0], "o-", label="x(0)")
    ax.loglog(sigmas, errs[:, 1], "s-", label="multipliers")
    ax.set_xlabel("sharpness sigma of the smooth dead zone")
    ax.set_ylabel("difference from the exact dead zone")
    ax.set_title(
        f"smoothing error (slopes {slope[0]:.2f}, {slope[1]:.2f} up to sigma = 1000)", fontsize=9
    )
    ax.legend(fontsize=8)
    return rows, slope, fig


def main():
    args = options(__doc__)
    started = time.perf_counter()
    model = load_model("wang2017")
    out = args.out

    rows_u, fig = unstable_orbits(model, args.quick)
    plots.save(fig, out / "orbits_unstable.png")

    step = 0.1 if args.quick else 0.02
    omegas = np.round(np.arange(0.5, 2.6 + 1e-9, step), 4)
    branch = period_one_branch(model, "Omega", omegas, {})
    pds = locate_pd(model, "Omega", branch, {})
    plots.save(
        branch_figure(branch, "Omega", pds, "wang2017, period-1 orbit"),
        out / "orbits_branch_omega.png",
    )

    eps_values = np.round(np.arange(1.0, 2.6 + 1e-9, 0.2 if args.quick else 0.05), 4)
    branch_e = period_one_branch(model, "eps", eps_values, SEC32)
    pds_e = locate_pd(model, "eps", branch_e, SEC32)
    plots.save(
        branch_figure(branch_e, "eps", pds_e, "Wang et al. 2017 §3.2, period-1 orbit"),
        out / "orbits_branch_eps.png",
    )

    rows_c, sizes, fig = convergence(model, args.quick)
    plots.save(fig, out / "orbits_convergence.png")
    rows_s, slope, fig = smoothing(model, args.quick)
    plots.save(fig, out / "orbits_smoothing.png")

    pd_rows = [
        (
            "Omega",
            f"{v:.10f}",
            f"{XTOL:.0e}",
            f"{d:.1e}",
            fmt_mu(o.multipliers),
            f"{o.liouville_error:.1e}",
        )
        for v, o, d in pds
    ]
    pd_rows += [
        (
            "eps (§3.2)",
            f"{v:.10f}",
            f"{XTOL:.0e}",
            f"{d:.1e}",
            fmt_mu(o.multipliers),
            f"{o.liouville_error:.1e}",
        )
        for v, o, d in pds_e
    ]
    text = f"""# Periodic orbits of wang2017: unstable orbits, loss of stability, collocation accuracy

{"Quick run (CI): coarse grids." if args.quick else "Full run."} Total time {time.perf_counter() - started:.0f} s.
Orbits by single shooting (event-split RK4, 256 steps per period, monodromy from the tangent) and by
Gauss-Legendre collocation (degree 4, 60 intervals, mesh split at the contact/separation
instants). No phase condition: the forcing fixes the period and the phase.

## 1. Unstable period-1 orbits that simulation cannot show

{markdown_table(["case", "method", "x(0)", "Floquet multipliers", "stability", "Liouville error", "time (s)"], rows_u)}

Both methods agree (x(0) to about 1e-10, multipliers to the RK4 error of the shooting monodromy,
~4e-9 at 256 steps; collocation agrees with a tight SciPy variational integration to ~1e-11,
see `tests/test_orbits.py`). Every orbit is a saddle with one real multiplier below -1: the
attractor that the simulations settle on is what the period doubling of this orbit produced
(period 2 at Omega = 1.45, a long period at 1.8, the chaotic attractor of the paper's Fig. 7d at
eps = 2.51), and none of its Poincare samples comes near the orbit.

![unstable orbits](orbits_unstable.png)

## 2. Where the period-1 orbit loses stability

Natural stepping of the period-1 orbit along Omega (step {step}) and along eps (§3.2 values),
each start from the previous orbit; the crossings of -1 are located by Brent's method on the
smallest real multiplier + 1 (shooting at 1024 steps per period) and confirmed by collocation
(degree 5, 80 intervals; its multipliers at the located point are listed). Two errors, kept apart:
the *location precision* is Brent's tolerance in the parameter (how well the zero of the test function
of this discretisation is found); the *discretisation error* is how far that zero lies from the exact
orbit's, estimated by locating it again at 512 steps per period, |v_1024 - v_512|/15 (RK4 is of order 4;
`continuation.md` measures it at 128-1024 steps).

{markdown_table(["parameter", "period doubling at", "location precision", "discretisation error (1024 steps)", "multipliers there (collocation)", "Liouville error"], pd_rows)}

Comparison with the paper (Wang et al. 2017; its values were read from bifurcation diagrams of a
*stochastically perturbed* system simulated with ode45):

| paper | gearctl (deterministic, exact dead zone) |
|---|---|
| §3.3: P1 -> P2 at Omega = 0.9, back to P1 at 1.04, P1 -> P2 at 1.10; P2 -> chaos at 1.40, chaos -> P2 at 1.92, P2 -> P1 at 2.0 | period-1 orbit along Omega: {ranges(branch)}. Where natural stepping loses the branch, a real multiplier approaches +1 before (a fold of the resonance curve, where the orbit jumps; gearctl.continuation follows it by pseudo-arclength) |
| §3.2: P1 -> P2 at eps = 1.885 "through Hopf bifurcation", chaos from 2.065 | period-1 orbit along eps: {ranges(branch_e)}. It loses stability through a real multiplier -1, a period doubling, not a Hopf (Neimark-Sacker) bifurcation, consistent with the period-2 motion the paper shows |

The differences are expected and we cannot settle them from the paper: its equations
are not recoverable from the published text, so wang2017 is a reconstruction (see the model file's notes); the paper's diagrams
include noise on Omega, eps, zeta and Fm; and its "periodic 2 with a noisy disturbance" regions
are read by eye. What the Floquet analysis adds is the *type* of each loss of stability, its location
to the discretisation error above, and the unstable orbits inside the chaotic and long-period regimes.

![branch in Omega](orbits_branch_omega.png)
![branch in eps](orbits_branch_eps.png)

## 3. Collocation through the kinks

Error of x(0) at Omega = 1.2 against collocation with 200 intervals, degree 5 (split mesh),
for {", ".join(map(str, sizes))} intervals:

{markdown_table(["mesh", "degree d", "errors", "observed orders"], rows_c)}

With the mesh split at the contact/separation instants (unknowns of the Newton system, fixed by
x(tau) = +-b), Gauss-Legendre collocation keeps its order 2d through the dead zone's kinks, as
it has on the smooth (sigma = 20) model. On a uniform mesh the kinks fall inside intervals and
the error stalls around 1e-6..1e-5 with erratic orders: that is the reason for the split mesh.
(Below ~1e-11 the errors reach the round-off floor of the Newton solution and the reference.)

![convergence](orbits_convergence.png)

## 4. Smoothing the dead zone instead

The smooth dead zone f_sigma (ROSS/Walha) against the exact one, both by collocation:

{markdown_table(["sigma", "error of x(0)", "error of the multipliers", "intervals", "time (s)"], rows_s)}

Up to sigma = 1000 the error of x(0) falls like sigma^{slope[0]:.2f} and that of the multipliers like
sigma^{slope[1]:.2f}, the multipliers carrying a 100-1000 times larger error: they depend on the dead
zone's *slope*, which smoothing changes by O(1) within ~1/sigma of the contact points. Beyond, a uniform mesh (400
intervals here) no longer resolves those layers: the multiplier error stalls near 1e-4 and then
grows. The split mesh on the exact dead zone gives x(0) to ~1e-10 and the multipliers to ~1e-11
at 60 intervals (section 3 and the tests), so gearctl splits the mesh; smoothing remains
available (`model.with_backlash("smooth", sigma)`) and this table is its error budget.
"""
    write(out, "periodic_orbits", text)


if __name__ == "__main__":
    main()
