"""Wang et al. 2017 Figs. 4, 6, 8, 9a: damping, stiffness and frequency bifurcation diagrams of
wang2017, clean and with the paper's stochastic perturbations, the model's own bifurcation points
(continuation) beside the paper's transition values and the sweeps' class changes, the largest
Lyapunov exponent with its finite-time uncertainty, and the paper's Omega = 0.2 example.

Every value starts from the zero state (the paper's way). Run:
``python studies/wang2017_sweeps.py [--quick] [--out DIR]``.
"""

import numpy as np
from common import markdown_table, options, period_logs, write

from gearctl import plots
from gearctl.bifurcation import cascade
from gearctl.model.files import load_model
from gearctl.simulation import simulate
from gearctl.sweeps import finite_time_lyapunov, sweep

FEIGENBAUM = 4.669201609102990
SEC32 = {"Fm": 0.063, "Fah": 0.02, "zeta": 0.34, "Omega": 1.2}

NOISY_TOL = 0.03  # a noisy period-n response: the n point clouds are within 3 % of the DTE scale

# (section, parameter, range, other parameters, perturbations {name: (sigma, bound)}, paper transitions,
#  Poincare-map values of the paper's next figure)
STUDIES = [
    (
        "3.1 damping (Fig. 4)",
        "zeta",
        (0.001, 0.3),
        {},
        {"Omega": (5e-6, 2e-5), "eps": (0.01, 0.04), "Fm": (0.001, 0.004), "zeta": (0.001, 0.004)},
        [("chaos", "P2", 0.128), ("P2", "P1", 0.218)],
        (0.001, 0.02, 0.06, 0.1, 0.2, 0.25),
    ),
    (
        "3.2 stiffness (Fig. 6)",
        "eps",
        (1.5, 2.6),
        {"Fm": 0.063, "Fah": 0.02, "zeta": 0.34, "Omega": 1.2},
        {"Omega": (5e-6, 2e-5), "eps": (0.01, 0.04), "zeta": (0.01, 0.04), "Fm": (0.001, 0.004)},
        [("P1", "P2", 1.885), ("P2", "chaos", 2.065)],
        (1.7, 2.0, 2.28, 2.51),
    ),
    (
        "3.3 frequency (Fig. 8)",
        "Omega",
        (0.5, 2.5),
        {},
        "model",
        [
            ("P1", "P2", 0.9),
            ("P2", "P1", 1.04),
            ("P1", "P2", 1.10),
            ("P2", "chaos", 1.40),
            ("chaos", "P2", 1.92),
            ("P2", "P1", 2.0),
        ],
        (0.92, 1.06, 1.2, 1.42, 1.94, 2.1),
    ),
]


def coarse(q):
    """P1, P2, chaos (exponent > 0.002), or "other" (periods 3..32, longer, quasi-periodic)."""
    if q.kind == "chaotic":
        return "chaos"
    return {1: "P1", 2: "P2"}.get(q.multiple, "other")


def regimes(res, shortest=3):
    """Runs of one coarse class along the sweep, ``(first value, last value, class)``; runs of fewer than
    ``shortest`` values (flicker at a tolerance's edge, noise) are merged into ``mixed``."""
    runs = []
    for q in res.points:
        c = coarse(q)
        if runs and runs[-1][2] == c:
            runs[-1][1] = q.value
            runs[-1][3] += 1
        else:
            runs.append([q.value, q.value, c, 1])
    out = []
    for a, b, c, n in runs:
        c = c if n >= shortest else "mixed"
        if out and out[-1][2] == c:
            out[-1][1] = b
        else:
            out.append([a, b, c])
    return [tuple(r) for r in out]


def transitions(runs):
    """Between consecutive settled regimes (skipping ``mixed``): (end of one, start of next, from, to)."""
    settled = [r for r in runs if r[2] != "mixed"]
    return [(a[1], b[0], a[2], b[2]) for a, b in zip(settled, settled[1:]) if a[2] != b[2]]


def matching(found, start, end):
    """Every class change of the sweep from ``start`` to ``end`` (the paper's two classes), as text."""
    hits = [f"{a:.4g}-{b:.4g}" for a, b, la, lb in found if la == start and lb == end]
    return ", ".join(hits) if hits else "none"


def stable_side(branch, sp):
    """``"below"`` or ``"above"``: on which side of the special point ``sp`` the branch is stable
    (its neighbouring branch points), or ``"neither"``."""
    pts = branch.points
    near = [pts[j] for j in (sp.index - 1, sp.index, sp.index + 1) if 0 <= j < len(pts)]
    below = [q for q in near if q.value < sp.value]
    above = [q for q in near if q.value > sp.value]
    if below and all(q.stable for q in below) and not any(q.stable for q in above):
        return "below"
    if above and all(q.stable for q in above) and not any(q.stable for q in below):
        return "above"
    return "neither"


def model_points(casc):
    """The special points of every branch of a cascade: (multiple, type, value, stable side, precision)."""
    return [
        (b.multiple, sp.type, sp.value, stable_side(b, sp), sp.precision)
        for b in casc.branches
        for sp in b.special_points
    ]


def accumulation(pds):
    """Feigenbaum extrapolation of a cascade's last three PD values to its accumulation point."""
    if len(pds) < 3:
        return None
    return pds[-1] + (pds[-1] - pds[-2]) / (FEIGENBAUM - 1)


def model_counterpart(points, start, end, value):
    """The model's bifurcation behind the paper's transition ``start -> end`` (parameter increasing).

    P1 <-> P2: the PD point of the period-1 branch whose stable side fits the direction (P1
    stable below for P1 -> P2), nearest to the paper's value. Into chaos: the cascade of
    period doublings that starts from a period-2 orbit losing stability with the parameter
    (its PD values and their Feigenbaum extrapolation). Out of chaos into P2: a period-2 orbit
    gaining stability with the parameter (a PD point of the 2T branch stable above, or a fold
    of it where a stable period-2 orbit is born).
    """
    if {start, end} == {"P1", "P2"}:
        side = "below" if start == "P1" else "above"
        c = [q for q in points if q[0] == 1 and q[1] == "PD" and q[3] == side]
        if not c:
            return None, "no PD point of the period-1 branch with this direction"
        q = min(c, key=lambda q: abs(q[2] - value))
        return q[2], f"PD of the 1T orbit at {q[2]:.6f} (1T stable {q[3]})"
    if end == "chaos":
        chain, m = [], 2
        while True:
            c = [q for q in points if q[0] == m and q[1] == "PD" and q[3] == "below"]
            c = [q for q in c if not chain or q[2] > chain[-1]]
            if not c:
                break
            chain.append(min(q[2] for q in c))
            m *= 2
        if not chain:
            return None, "no period-doubling cascade with the parameter increasing"
        acc = accumulation(chain)
        text = "PD cascade " + ", ".join(f"{v:.5f}" for v in chain)
        if acc is None:
            stops = f" (stops at {2 ** (len(chain) + 1)}T: no accumulation, no chaos)"
            return None, text + stops
        return acc, text + f" -> accumulation {acc:.4f} (Feigenbaum)"
    if start == "chaos" and end == "P2":
        c = [q for q in points if q[0] == 2 and q[3] == "above"]
        if not c:
            return None, "no period-2 orbit gaining stability with the parameter"
        q = min(c, key=lambda q: abs(q[2] - value))
        how = "PD" if q[1] == "PD" else "fold (LP)"
        return q[2], f"{how} of the 2T orbit at {q[2]:.6f} (2T stable above)"
    return None, "-"


def lyapunov_study(model, quick, out):
    """The largest exponent at section 3.2, eps = 2.51, against the number of kept periods."""
    params = dict(SEC32, eps=2.51)
    periods = 1000 if quick else 20000
    chunk = 10
    rng = np.random.default_rng(2017)
    x0 = np.vstack([[0.0, 0.0], rng.uniform([-1.0, -0.5], [2.0, 0.5], (3, 2))])
    logs, T = period_logs(model, params, x0, 300, periods, 144, chunk=chunk)
    est = [finite_time_lyapunov(logs[:, i, 0], np.full(logs.shape[0], T), 20) for i in range(4)]
    liouville = max(abs(logs[:, i].sum() / (T * logs.shape[0]) + 2 * 0.34) for i in range(4))
    first = finite_time_lyapunov(logs[:10, 0, 0], np.full(10, T), 10)  # the first 100 periods
    checkpoints = [p for p in (100, 1000, 5000, 20000) if p <= periods]
    rows = []
    for i, e in enumerate(est):
        at = [e.running[p // chunk - 1] for p in checkpoints]
        rows.append(
            (
                "zero state" if i == 0 else f"({x0[i, 0]:.3f}, {x0[i, 1]:.3f})",
                *(f"{v:.4f}" for v in at),
                f"{e.value:.4f} +- {e.stderr:.4f}",
                f"{e.spread:.4f}",
            )
        )
    finals = np.array([e.value for e in est])
    pooled = float(finals.mean())
    pooled_se = float(np.sqrt(sum(e.stderr**2 for e in est)) / len(est))
    fig = plots.figure(figsize=(7, 4))
    ax = fig.subplots()
    n_periods = np.arange(1, logs.shape[0] + 1) * chunk
    for i, e in enumerate(est):
        ax.semilogx(n_periods, e.running, lw=1, color=f"C{i}", label=rows[i][0])
    ax.axhspan(pooled - 2 * pooled_se, pooled + 2 * pooled_se, color="0.85", zorder=0)
    ax.axhline(pooled, color="k", lw=0.6)
    ax.plot([100], [est[0].running[100 // chunk - 1]], "ko", mfc="w")
    ax.set_ylim(pooled - 0.03, pooled + 0.03)
    ax.set_xlabel("kept periods (after 300 transient)")
    ax.set_ylabel("largest Lyapunov exponent")
    ax.set_title(
        f"section 3.2, eps = 2.51: running estimate; band: {pooled:.4f} +- 2 SE; "
        "circle: 100 periods",
        fontsize=9,
    )
    ax.legend(fontsize=7, title="initial state", title_fontsize=7)
    plots.save(fig, out / "wang2017_lyapunov_convergence.png")
    head = [
        "initial state",
        *(f"{p} periods" for p in checkpoints),
        "all: value +- SE",
        "spread, last half",
    ]
    return {
        "table": markdown_table(head, rows),
        "periods": periods,
        "pooled": pooled,
        "pooled_se": pooled_se,
        "first": est[0].running[100 // chunk - 1],
        "first_se": first.stderr,
        "last_se": est[0].stderr,
        "liouville": liouville,
    }


def omega_02(model, quick, out):
    """Section 3.3's example at Omega = 0.2 (the paper's Fig. 9a): time history, phase, Poincare map."""
    steps = 512
    kept = 100 if quick else 300
    sim = simulate(model, {"Omega": 0.2}, transient=300, periods=kept, steps_per_period=steps)
    kw = dict(start="fresh", transient=300, periods=kept, steps_per_period=steps)
    clean = sweep(model, "Omega", [0.2], **kw).points[0]
    noisy = sweep(
        model, "Omega", [0.2], stochastic="model", seed=2017, period_tol=NOISY_TOL, **kw
    ).points[0]
    fig = plots.figure(figsize=(13, 3.6))
    a, b, c = fig.subplots(1, 3)
    n = sim.t.size * 3 // kept
    a.plot(sim.t[-n:], sim.x[0, -n:], lw=0.8)
    a.axhline(1.0, color="0.6", lw=0.5, ls=":")
    a.set_xlabel("t")
    a.set_ylabel("x (DTE over b)")
    a.set_title("time history, last 3 periods (clean)", fontsize=9)
    b.plot(sim.x[0], sim.x[1], lw=0.5)
    b.set_xlabel("x")
    b.set_ylabel("v")
    b.set_title("phase portrait (clean)", fontsize=9)
    c.plot(noisy.poincare[0], noisy.poincare[1], ".", ms=3, color="C1", label="with noise")
    c.plot(clean.poincare[0], clean.poincare[1], "o", ms=6, mfc="none", color="k", label="clean")
    c.set_xlabel("x(kT)")
    c.set_ylabel("v(kT)")
    c.set_title(f"Poincare map, {kept} periods (paper: Fig. 9a)", fontsize=9)
    c.legend(fontsize=7)
    c.ticklabel_format(useOffset=False)
    plots.save(fig, out / "wang2017_omega02.png")
    fig.tight_layout()
    return {
        "kept": kept,
        "steps": steps,
        "clean": clean,
        "noisy": noisy,
        "x_range": (float(sim.x[0].min()), float(sim.x[0].max())),
    }


def main():
    args = options(__doc__.splitlines()[0])
    quick = args.quick
    model = load_model("wang2017")
    count = 23 if quick else 221
    kw = dict(start="fresh", transient=100 if quick else 300, periods=40 if quick else 100)
    sections = []
    for title, param, (lo, hi), over, noise, paper, poincare_at in STUDIES:
        values = np.unique(np.round(np.r_[np.linspace(lo, hi, count), poincare_at], 10))
        values = values[(values >= lo) & (values <= hi)]
        clean = sweep(model, param, values, over, **kw)
        noisy = sweep(
            model, param, values, over, stochastic=noise, seed=2017, period_tol=NOISY_TOL, **kw
        )
        casc = cascade(
            model, param, (hi, lo) if param != "eps" else (lo, hi), over, levels=2 if quick else 3
        )
        points = model_points(casc)
        tag = param.lower()
        for res, kind in ((clean, "clean"), (noisy, "noisy")):
            plots.save(
                plots.bifurcation_plot(res), args.out / f"wang2017_{tag}_{kind}_bifurcation.png"
            )
            plots.save(
                plots.sweep_curve_plot(res, "lyapunov"),
                args.out / f"wang2017_{tag}_{kind}_lyapunov.png",
            )
        plots.save(
            plots.sweep_poincare_plot(noisy, poincare_at),
            args.out / f"wang2017_{tag}_noisy_poincare.png",
        )
        r_clean, r_noisy = regimes(clean), regimes(noisy)
        t_clean, t_noisy = transitions(r_clean), transitions(r_noisy)
        step = float(np.diff(values).max())
        rows = []
        for (a, b, v), (counterpart, why) in zip(paper, WHY[param]):
            mv, mtext = model_counterpart(points, a, b, v)
            if not counterpart:
                mv, mtext = None, f"no counterpart (nearest of the kind: {mtext})"
            diff = f"{mv - v:+.3g}" if mv is not None else "-"
            rows.append(
                (
                    f"{a} -> {b}",
                    v,
                    mtext,
                    diff,
                    matching(t_clean, a, b),
                    matching(t_noisy, a, b),
                    why,
                )
            )
        table = markdown_table(
            [
                "transition (parameter increasing)",
                "paper",
                "model: located bifurcation (continuation)",
                "model - paper",
                "sweep, clean: class changes a-b",
                "sweep, noisy",
                "where they differ and why",
            ],
            rows,
        )
        prows = [
            (q[0], q[1], f"{q[2]:.8f}", q[3] if q[1] != "LP" else "fold", f"{q[4]:.1e}")
            for q in sorted(points, key=lambda q: (q[0], q[2]))
        ]
        ptable_model = markdown_table(
            ["branch period (T)", "type", param, "stable side", "location precision"], prows
        )
        regime_table = markdown_table(
            [
                "run",
                f"regimes along {param} (P1, P2, chaos, other = period 3..32, longer or quasi-periodic; "
                "mixed = runs shorter than 3 values)",
            ],
            [
                (
                    name,
                    "; ".join(
                        f"{a:.4g}-{b:.4g}: {c}" if a != b else f"{a:.4g}: {c}" for a, b, c in runs
                    ),
                )
                for name, runs in (("clean", r_clean), ("noisy", r_noisy))
            ],
        )
        prow = []
        for v in poincare_at:
            qc = min(clean.points, key=lambda q: abs(q.value - v))
            qn = min(noisy.points, key=lambda q: abs(q.value - v))
            logs, T = period_logs(
                model,
                dict(over, **{param: qc.value}),
                [[0.0, 0.0]],
                kw["transient"],
                kw["periods"],
                144,
            )
            e = finite_time_lyapunov(logs[:, 0, 0], np.full(logs.shape[0], T), 10)
            prow.append(
                (
                    f"{qc.value:.4g}",
                    qc.label,
                    f"{e.value:.4f} +- {e.stderr:.4f}",
                    qn.label,
                    f"{qn.lyapunov:.4f}",
                    f"{np.ptp(qn.dte):.3g}",
                )
            )
        ptable = markdown_table(
            [
                param,
                "clean",
                f"clean exponent +- SE ({kw['periods']} periods)",
                "noisy",
                f"noisy exponent ({kw['periods']} periods)",
                "noisy DTE spread",
            ],
            prow,
        )
        noise_text = (
            "the model file's [stochastic] table (section 3.3)"
            if noise == "model"
            else ", ".join(f"{k}: sigma {s:g}, bound {b:g}" for k, (s, b) in noise.items())
        )
        sections.append(f"""## Section {title}: {param} from {lo:g} to {hi:g}

Other parameters: {", ".join(f"{k} = {v:g}" for k, v in clean.params.items() if k != param)}.
Perturbations (noisy run, random seed 2017): {noise_text}. {len(values)} values (grid step {step:.3g}),
{clean.elapsed_s:.1f} s clean, {noisy.elapsed_s:.1f} s noisy.

{table}

The model's special points (`gearctl.bifurcation.cascade`: the period-1 branch continued over the range,
then the branch switched at the first PD point of each new branch; shooting, 256 RK4 steps per period;
{casc.message}). "Stable side": where the branch is stable next to the point (PD: the multiplier -1 pair;
LP: a fold, where two orbits meet).

{ptable_model}

{regime_table}

Poincare maps at the paper's values (next figure of the paper):

{ptable}

![clean](wang2017_{tag}_clean_bifurcation.png) ![noisy](wang2017_{tag}_noisy_bifurcation.png)
![noisy exponent](wang2017_{tag}_noisy_lyapunov.png) ![Poincare](wang2017_{tag}_noisy_poincare.png)
""")

    ly = lyapunov_study(model, quick, args.out)
    om = omega_02(model, quick, args.out)
    qc, qn = om["clean"], om["noisy"]
    omega_table = markdown_table(
        ["Omega", "paper (Fig. 9a)", "ours, clean", "ours, noisy", "where they differ and why"],
        [
            (
                "0.2",
                "period-1 motion; Poincare map a point (a small point set with the noise)",
                f"{qc.label}, exponent {qc.lyapunov:.4f} ({om['kept']} periods); "
                f"x between {om['x_range'][0]:.3f} and {om['x_range'][1]:.3f}: in contact throughout",
                f"{qn.label}, DTE spread {np.ptp(qn.dte):.3g} over {om['kept']} periods",
                "agrees: far below the primary resonance the response follows the forcing, "
                "one point per period; the noise spreads it into a small cloud, as the paper's "
                "text says of its Fig. 9b-g",
            )
        ],
    )

    write(
        args.out,
        "wang2017_sweeps",
        f"""# Wang et al. 2017: bifurcation diagrams with stochastic perturbations

{"Quick run (CI): coarse grids, short transients." if quick else "Full run."} Each value from the zero state,
{kw["transient"]} transient + {kw["periods"]} kept periods, 144 event-split RK4 steps per period (the default)
(`gearctl sweep wang2017 --param NAME --start fresh [--seed S]`). Noise: in each excitation period every perturbed
parameter is its value plus a Gaussian draw truncated at the bound (redrawn outside), held over that period.
Classification: a period up to 32 at tolerance 1e-6 (clean) or {NOISY_TOL:g} (noisy: "period-n with a noisy
disturbance", as the paper says); otherwise chaos when the largest Lyapunov exponent exceeds 0.002 (the
tangent dynamics of the noisy run include the perturbations). Regimes are runs of at least 3 grid values of one
class (shorter runs, flicker at a tolerance's edge, are "mixed").

**Three kinds of numbers, kept apart.** Each section's first table puts side by side, for every transition the
paper names (parameter increasing): the paper's value; the model's own bifurcation behind it, located by
continuation of the periodic orbits (`gearctl.bifurcation`; a PD point is where a Floquet multiplier crosses -1,
located to the precision listed); and the class changes of the brute-force sweeps with exactly the paper's two
classes (the grid values on either side; "none" when the sweep never changes between those two classes). A
sweep's class change is not a bifurcation point: next to a PD point the multiplier is close to -1 and the
transient has not died out, coexisting attractors make a zero start land on one or the other, and the
class labels depend on tolerances.

**Choices and why the numbers differ.**
- The published text of Wang et al. (2017) does not give its equations in a usable form; `wang2017` is the
  project's reconstruction (see the model file's notes), so transitions can move and even change type.
  Section 3.1 gives no parameter values: we use the section 3.3 values (Fm = Fah = 0.05, eps = 0.08,
  Omega = 1.8) with zeta swept 0.001-0.3, and section 3.1's perturbations (zeta: sigma 0.001, bound 0.004).
- Section 3.3's perturbation of the frequency (sigma 5e-6) is far too small to matter; those of eps and zeta
  (sigma 0.01, bound 0.04) are large: zeta = 0.04 +- 0.04 halves or doubles the damping in some periods. Without
  noise our reconstruction has, where the paper reports chaos (Omega 1.40-1.92), period doubling and long-period
  windows (periods 4, 8, 12 and longer) with a negative exponent - not chaos; with the noise much of that window
  has a positive exponent (see the regimes), closer to the paper, which computed with the noise.
- What agrees: the order of the regimes - chaos, then P2, then P1 as the damping grows; P1, then P2, then
  chaos as the stiffness fluctuation grows; P1 at both ends of the frequency range with P2 and chaos between.
  What does not: the values (see the tables), and Omega = 0.9-1.1 where the paper has P2 and we have P1 (clean)
  or a noise-dominated response ("other": clouds wider than the tolerance near the primary resonance).
- The paper's values come from its figures at an unknown resolution; the sweeps' from the grid above; the
  model's from continuation, to the location precision listed (the bracket's width in the parameter; its error
  from the 256 RK4 steps per period is measured in `continuation.md`, 2e-10 to 7e-9 at the PD and LP points of section 3.3).
- Every exponent is quoted with the number of kept periods it comes from; clean exponents also with the
  standard error over 10 blocks of those periods (see the section on the exponent's convergence below).

{"".join(sections)}
## The largest Lyapunov exponent and its finite-time uncertainty (section 3.2, eps = 2.51)

The chaotic attractor of the paper's Fig. 7d. Four initial states (the zero state and three random ones), 300
transient periods, then {ly["periods"]} kept periods; the QR method's logarithms are recorded every 10 periods
(`gearctl.sweeps.finite_time_lyapunov`: running estimate, batch-means standard error over 20 blocks, spread of
the running estimate over the last half). Sum of the two exponents against Liouville's -2 zeta = -0.68: within
{ly["liouville"]:.1e}.

{ly["table"]}

Over 100 kept periods (the sweeps' setting) the zero start gives {ly["first"]:.4f} +- {ly["first_se"]:.4f}
(standard error over 10 blocks of 10 periods); over {ly["periods"]} periods the four starts give
{ly["pooled"]:.4f} +- {ly["pooled_se"]:.4f} (their mean, with the standard error of the mean). The 100-period
value is high by {ly["first"] - ly["pooled"]:.4f}, {(ly["first"] - ly["pooled"]) / ly["first_se"]:.1f} of its own
standard errors: a finite-time exponent of a chaotic attractor fluctuates, and its error falls only like
1/sqrt(periods) ({ly["first_se"]:.3f} at 100 periods, {ly["last_se"]:.4f} at {ly["periods"]} for the zero start). Exponents in the tables above are such
100-period values; a value within about 0.02 of the 0.002 chaos threshold is not decided by 100 periods. (For a
periodic response with a complex multiplier pair the block values oscillate with the pair's rotation, so there
the standard error overstates the uncertainty of a value that converges like 1/periods.) The paper quotes no
exponent.

![convergence](wang2017_lyapunov_convergence.png)

## Section 3.3 at Omega = 0.2 (the paper's Fig. 9a)

Section 3.3's parameters (zeta = 0.04, eps = 0.08, Fm = Fah = 0.05) at Omega = 0.2, below the swept range:
300 transient + {om["kept"]} kept periods from the zero state, {om["steps"]} RK4 steps per period (a period is
9 times longer than at Omega = 1.8); the noisy run with the model's [stochastic] table (random seed 2017).
The paper shows the Poincare map only; we add the time history and the phase portrait.

{omega_table}

![Omega = 0.2](wang2017_omega02.png)
""",
    )


# Why the numbers of each paper transition differ, per section (the rows of STUDIES' paper lists):
# (whether the model has a counterpart, the reason).
WHY = {
    "zeta": [
        (
            True,
            "the clean model has no chaos above zeta ~ 0.002 (long-period windows; at 0.001 the exponent "
            "is within its uncertainty of the threshold); with zeta increasing its period-2 orbit appears at "
            "this PD point of the 2T branch (the 4T orbit ends there), where the clean sweep goes from "
            "'other' to P2 (0.04993-0.05129); the noisy sweep's chaos ends at 0.046 and P2 follows at 0.065. "
            "The paper's 0.128 is 2.5 times the model's value: the reconstruction",
        ),
        (
            True,
            "the same kind of point (PD of the 1T orbit, stable above) at 0.44 times the paper's zeta. The "
            "clean sweep reads P1 only from 0.107: just above the PD point the multiplier is near -1 "
            "(|mu| = 0.98 at zeta = 0.1), so 300 transient periods leave an alternation that the period "
            "detection reads as P2 or 'other'",
        ),
    ],
    "eps": [
        (
            True,
            "a period doubling (multiplier -1), not the paper's 'Hopf bifurcation'; the clean sweep's P1 -> "
            "P2 brackets the located point; the noisy sweep reads P2 earlier (the noise excites the nearly "
            "critical -1 mode, whose alternation looks like period 2 at the 0.03 tolerance)",
        ),
        (
            True,
            "the model's chaos starts at the accumulation of the period-doubling cascade of a second stable "
            "period-2 orbit (the period-2 branch folds twice, the LP points below, so two stable period-2 "
            "orbits coexist from 1.747 to 1.793); the clean sweep goes from 'other' (periods 4, 8) to chaos "
            "at 1.855-1.86, at the accumulation point, and its only direct P2 -> chaos change is at the "
            "other period-2 orbit's fold, 2.2951, where that orbit ends. In between (1.93-2.295) the zero "
            "start lands on that orbit: the chaotic attractor has vanished (presumably a crisis; no "
            "bifurcation of the orbits followed is there)",
        ),
    ],
    "Omega": [
        (
            False,
            "the model's period-1 orbit is stable from the primary resonance's folds (0.577-0.750) up to its "
            "PD point at 1.3246: the paper's 0.9-1.04 P2 window has no counterpart in the reconstruction",
        ),
        (False, "as the previous row: no period-2 window near 1.0 in the model"),
        (
            True,
            "the model's only P1 -> P2 point, 20 % above the paper's 1.10; the clean sweep brackets it",
        ),
        (
            True,
            "no chaos in the clean model: the cascade stops at period 8 (each switched branch returns to "
            "its parent, a bubble), the clean sweep shows periods 4, 8 and longer ('other'); only the noisy "
            "sweep is chaotic (from 1.51), the noise turning the long-period windows chaotic",
        ),
        (
            True,
            "with Omega increasing the model's period-4 orbit ends on the period-2 orbit at this PD point, "
            "where the clean sweep's 'other' window ends (1.818-1.827); chaos -> P2 exists only in the noisy "
            "sweep (1.845-1.873)",
        ),
        (
            True,
            "4 % below the paper's 2.0; the clean sweep brackets the located point, the noisy sweep sees P2 "
            "up to 2.08 (the noise keeps the nearly critical -1 mode excited)",
        ),
    ],
}


if __name__ == "__main__":
    main()
