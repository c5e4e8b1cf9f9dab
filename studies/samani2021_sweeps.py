"""Samani et al. (2021) Figs. 4-7: forward/backward RMS of case 1 and 2 with Table 2, and the
bifurcation diagrams for n_f = 0, 0.5, 0.75, 1 with Poincare maps at omega/omega_n = 0.23, 0.52, 0.62.

The samani2021 coefficients are documented stand-ins (the paper gives none), so the comparison is
qualitative: where the jumps, period doublings and chaos appear, not their exact values.
Run: ``python studies/samani2021_sweeps.py [--quick] [--out DIR]``.
"""

import numpy as np
from common import markdown_table, options, write

from gearctl import plots
from gearctl.model.files import load_model
from gearctl.sweeps import sweep

PAPER_TABLE2 = {0.2: (0.1428, 58.8), 0.25: (0.3778, 67.5), 0.34: (0.1411, 23.2), 0.5: (0.055, 5.6)}
POINCARE_AT = (0.23, 0.52, 0.62)
PAPER_NF = {
    0.0: "periodic over 0.1-1.1",
    0.5: "periodic over 0.1-1.1",
    0.75: "period doubling 0.52-0.61, chaos 0.62-0.64",
    1.0: "period doubling and chaos frequently, below about 1",
}


def grid(count):
    """``count`` values over 0.1..1.1 plus the paper's named frequencies, sorted (a carry sweep is ordered)."""
    return np.unique(
        np.round(np.r_[np.linspace(0.1, 1.1, count), list(PAPER_TABLE2), POINCARE_AT], 10)
    )


def coarse(q):
    """chaos (exponent > 0.002), P1, or P>1 (periods 2..32, longer, quasi-periodic)."""
    return "chaos" if q.kind == "chaotic" else ("P1" if q.multiple == 1 else "P>1")


def ranges(flags, values):
    """The runs of consecutive ``values`` where ``flags`` holds, as text."""
    out, run = [], []
    for f, v in list(zip(flags, values)) + [(False, None)]:
        if f:
            run.append(v)
        elif run:
            out.append(f"{run[0]:.3g}-{run[-1]:.3g}" if len(run) > 1 else f"{run[0]:.3g}")
            run = []
    return ", ".join(out) or "none"


def windows(res, label, direction="up"):
    """The value ranges of a branch where ``coarse`` gives ``label``, as text."""
    pts = res.branch(direction)
    return ranges([coarse(q) == label for q in pts], [q.value for q in pts])


def jumps(res, direction, count=4):
    """The ``count`` largest RMS jumps between neighbouring values of a branch: (between, size)."""
    pts = res.branch(direction)
    d = [(abs(b.rms - a.rms), a.value, b.value, b.rms - a.rms) for a, b in zip(pts, pts[1:])]
    return sorted(d, reverse=True)[:count]


def main():
    args = options(__doc__.splitlines()[0])
    quick = args.quick
    values = grid(26 if quick else 201)
    kw = dict(transient=60 if quick else 200, periods=32 if quick else 100, steps_per_period=256)
    cases = {}
    for case in ("samani2021-case1", "samani2021-case2"):
        cases[case] = sweep(load_model(case), "Omega", values, direction="both", **kw)
    one, two = cases["samani2021-case1"], cases["samani2021-case2"]
    fig = plots.sweep_curve_plot(one)
    ax = fig.axes[0]
    for d, colour in (("up", "C1"), ("down", "C2")):
        pts = two.branch(d)
        ax.plot(
            [q.value for q in pts],
            [q.rms for q in pts],
            ".-",
            ms=3,
            lw=0.8,
            color=colour,
            label=f"case 2, {'forward' if d == 'up' else 'backward'}",
        )
    ax.legend(fontsize=8)
    ax.set_title(
        "Samani et al. 2021, Fig. 4: RMS of the DTE, case 1 (blue/red) and case 2 (orange/green)"
    )
    plots.save(fig, args.out / "samani2021_fig4_rms.png")

    rows = []
    for w, (d_paper, pct_paper) in PAPER_TABLE2.items():
        cells = []
        for d in ("up", "down"):
            r1 = next(q.rms for q in one.branch(d) if abs(q.value - w) < 1e-9)
            r2 = next(q.rms for q in two.branch(d) if abs(q.value - w) < 1e-9)
            cells.append((r1, r2))
        (u1, u2), (b1, b2) = cells
        rows.append(
            (
                w,
                d_paper,
                pct_paper,
                f"{100 * d_paper / pct_paper:.3f}",
                f"{u1:.4f}",
                f"{u2:.4f}",
                f"{u2 - u1:.4f}",
                f"{100 * (u2 - u1) / u1:.1f}",
                f"{b2 - b1:.4f}",
                f"{100 * (b2 - b1) / b1:.1f}",
            )
        )
    table2 = markdown_table(
        [
            "omega/omega_n",
            "paper RMS2-RMS1",
            "paper %",
            "paper RMS1 (implied)",
            "ours RMS1 (fwd)",
            "ours RMS2 (fwd)",
            "ours RMS2-RMS1 (fwd)",
            "ours % (fwd)",
            "ours RMS2-RMS1 (bwd)",
            "ours % (bwd)",
        ],
        rows,
    )
    jrows = []
    for case, res in cases.items():
        for d in ("up", "down"):
            jrows.append(
                (
                    case,
                    "forward" if d == "up" else "backward",
                    "; ".join(f"{a:.3g}-{b:.3g}: {s:+.3f}" for _, a, b, s in jumps(res, d)),
                )
            )
    hyst = ranges(
        [abs(q.rms - r.rms) > 1e-3 for q, r in zip(one.branch("up"), reversed(one.branch("down")))],
        [q.value for q in one.branch("up")],
    )
    jump_table = markdown_table(
        ["model", "branch", "four largest RMS jumps (between values: size)"], jrows
    )

    # Figs. 5-7: n_f = 0, 0.5, 0.75, 1 (case 1, forward sweep carrying the state)
    base = load_model("samani2021-case1")
    nf_rows, diagrams = [], {}
    fig = plots.figure(figsize=(10, 7))
    for k, nf in enumerate((0.0, 0.5, 0.75, 1.0)):
        res = sweep(base, "Omega", values, {"nf": nf}, direction="up", **kw)
        diagrams[nf] = res
        ax = fig.add_subplot(2, 2, k + 1)
        xs = np.concatenate([np.full(q.dte.size, q.value) for q in res.points])
        ax.plot(xs, np.concatenate([q.dte for q in res.points]), ".", ms=1.2, mew=0, color="k")
        ax.set_title(f"n_f = {nf:g}", fontsize=9)
        ax.set_xlabel("omega/omega_n")
        ax.set_ylabel("DTE at t = kT")
        n_chaos = sum(q.kind == "chaotic" for q in res.points)
        nf_rows.append(
            (
                f"{nf:g}",
                PAPER_NF[nf],
                windows(res, "P>1"),
                windows(res, "chaos"),
                n_chaos,
                f"{max(q.lyapunov for q in res.points):.3f}",
            )
        )
    fig.suptitle("Samani et al. 2021, Fig. 5: bifurcation diagrams of case 1 (forward sweep)")
    fig.tight_layout()
    plots.save(fig, args.out / "samani2021_fig5_bifurcation.png")
    for nf, name in ((1.0, "fig6"), (0.75, "fig7")):
        plots.save(
            plots.sweep_poincare_plot(diagrams[nf], POINCARE_AT),
            args.out / f"samani2021_{name}_poincare_nf{nf:g}.png",
        )
        plots.save(
            plots.sweep_curve_plot(diagrams[nf], "lyapunov"),
            args.out / f"samani2021_{name}_lyapunov_nf{nf:g}.png",
        )
    prows = []
    for nf in (0.75, 1.0):
        for w in POINCARE_AT:
            q = next(q for q in diagrams[nf].points if abs(q.value - w) < 1e-9)
            prows.append((f"{nf:g}", w, q.label, f"{q.lyapunov:.4f}", f"{np.ptp(q.dte):.4g}"))
    periodic = [r[0] for r in nf_rows if r[2] == "none" and r[3] == "none"]
    nf_verdict = (
        f"n_f = {', '.join(periodic)}: periodic over the whole range, as in the paper"
        + (" for n_f = 0 and 0.5" if len(periodic) >= 2 else "")
        + "; "
        if periodic
        else "no n_f is periodic over the whole range (the paper: n_f = 0 and 0.5); "
    ) + (
        "n_f = 0.5: ours has period doubling and chaos windows (the table) "
        "where the paper's Fig. 5b is periodic (a smaller ripple threshold for chaos in our stand-in)."
        if "0.5" not in periodic
        else "as in the paper."
    )
    nf_table = markdown_table(
        [
            "n_f",
            "paper (Figs. 5-7)",
            "ours: period > 1 at",
            "ours: chaos at",
            "chaotic values",
            f"largest exponent ({kw['periods']} periods)",
        ],
        nf_rows,
    )
    poincare_table = markdown_table(
        [
            "n_f",
            "omega/omega_n",
            "ours",
            f"largest exponent ({kw['periods']} periods)",
            "DTE spread of the samples",
        ],
        prows,
    )

    write(
        args.out,
        "samani2021_sweeps",
        f"""# Samani et al. 2021: RMS branches and bifurcation diagrams

{"Quick run (CI): coarse grid, short transients." if quick else "Full run."} {len(values)} values of
omega/omega_n over 0.1-1.1 (plus the paper's named values), {kw["transient"]} transient + {kw["periods"]} kept
periods, {kw["steps_per_period"]} event-split RK4 steps per period; forward (up) and backward (down) sweeps carry
the final state into the next value (`gearctl sweep samani2021-case1 --param Omega --direction both`).
Time: case 1 {one.elapsed_s:.1f} s, case 2 {two.elapsed_s:.1f} s for both branches.

**Caveat.** The paper gives no stiffness or STE coefficients (its Fig. 3 is a plot), so `samani2021-case1/-case2`
carry documented stand-ins, case 2 with a 15 % larger STE as the paper states. Our numbers can therefore only be
compared qualitatively: the mechanisms (super-harmonic and primary resonances with jumps, a larger response for
case 2, period doubling and chaos growing with n_f) and not the values.

**Mean load.** Tg = {base.defaults["Tg"]:g} is what the paper's Table 1 implies: Tg = T_1/(theta_b K_eq) =
F/(k b) with the nominal torque 250 N m at the mean base radius (F = 3966 N), the mean mesh stiffness of the
Tredgold-equivalent spur pair (ISO 6336: 4.75e8 N/m, potential-energy method: 4.50e8 N/m;
`mesh_stiffness.md`) and b = 0.015 mm, Table 1's backlash, taken as theta_b, the half-width of the paper's
eq. 7 dead zone: 0.56 (ISO) to 0.59 (PEM); 1.1-1.2 if the 0.015 mm were the whole play 2 theta_b, which the
paper does not say. The static deflection is then 8.4-8.8 um against the 15 um half gap: the teeth stay in
contact on average, as they must under a nominal load.

## Fig. 4 and Table 2: RMS difference of the two support positions (n_f = 0)

{table2}

Where the forward and backward branches differ by more than 1e-3 in RMS (hysteresis, case 1): {hyst}.

{jump_table}

Paper: jumps at omega/omega_n = 0.2, 0.25, 0.34 and 0.5, of about 0.14 at 0.25 and 0.5 and 0.38 at 0.34, and the
long-support case up to 67.5 % higher. **Why ours differ:** the RMS level and the jump positions depend on the
stiffness and STE harmonics, which are stand-ins here; our case 2 differs from case 1 only by the 15 % larger STE,
while the paper's case 2 also has a different stiffness (GSOS, its Fig. 3), so our percentages measure the STE
effect alone. Our RMS also contains the mean deflection (about 1 + Tg = {1 + base.defaults["Tg"]:g} with Table 1's Tg), so an
absolute difference is a small percentage; the paper's implied RMS levels (difference / percentage: 0.24 to
0.98) are below even the unit half gap, which a mean load that keeps the teeth in contact cannot give: they point
to the mean being removed from the RMS, which the paper does not say. The sign (case 2
larger) agrees at all four frequencies; the jumps come from the resonances of our stand-in stiffness and STE
(the table below) rather than at the paper's four frequencies. (The paper's text puts its largest difference at
0.33, its Table 2 at 0.25.)

![RMS](samani2021_fig4_rms.png)

## Figs. 5-7: bifurcation diagrams for n_f = 0, 0.5, 0.75, 1 (case 1, forward)

{nf_table}

Chaos here means a largest Lyapunov exponent above 0.002; period > 1 counts every detected period 2..32,
longer periods and quasi-periodic responses (exponent within +-0.002).

{poincare_table}

**Where ours agree and differ, and why:** {nf_verdict} The remaining differences come from the same stand-in
coefficients; what should carry over is the trend (more ripple n_f, more period doubling and chaos) - compare
the rows of the first table.

![bifurcation](samani2021_fig5_bifurcation.png)
![Poincare n_f = 1](samani2021_fig6_poincare_nf1.png)
![Poincare n_f = 0.75](samani2021_fig7_poincare_nf0.75.png)
""",
    )


if __name__ == "__main__":
    main()
