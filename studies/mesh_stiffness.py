"""Mesh stiffness from the gear geometry of the literature models: ISO 6336-1 method B against the potential-energy
method (PEM), the PEM waveform against zajicek2017's parabolic stiffness, Samani et al. 2021's spiral bevel pair
through its Tredgold equivalent, and what the stiffness model changes in the dynamics.

Pairs:
- Wang et al. 2017, Table 1: 35/58 teeth, m = 3 mm, 20 deg, h_a = 1, c = 0.25, b = 20 mm (steel, E = 206 GPa);
- Samani et al. 2021, Table 1: spiral bevel 47/55, m = 3.15 mm, 21 deg, mean spiral angle 5 deg, pitch angles
  40.31/49.29 deg, b = 20 mm, E = 209 GPa, nu = 0.3, torque 250 N m, backlash 0.015 mm;
- ROSS's docstring pair: 62/62, m = 2 mm, b = 20 mm, E = 211 GPa.
"""

import sys
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import markdown_table, options, write  # noqa: E402

from gearctl import plots, waveforms  # noqa: E402
from gearctl.gears import mesh_stiffness  # noqa: E402
from gearctl.gears.geometry import BevelPair, GearPair  # noqa: E402
from gearctl.model.files import model_from_dict, models_dir  # noqa: E402
from gearctl.simulation import simulate  # noqa: E402


def amplitude_phase(coef):
    z = coef[:, 0] - 1j * coef[:, 1]
    return np.abs(z), np.degrees(np.angle(z))


def parabolic_fit(res):
    """Least-squares k_p = alpha + beta u^2, u = 2 sigma/eps - 1, of the PEM pair curve: a = -beta/alpha."""
    u = 2 * res.pair_tau / res.contact_ratio - 1
    A = np.column_stack([np.ones_like(u), u**2])
    (alpha, beta), *_ = np.linalg.lstsq(A, res.pair_k, rcond=None)
    return -beta / alpha, float(np.abs(A @ [alpha, beta] - res.pair_k).max() / res.pair_k.max())


def f(x, n=4):
    return f"{x:.{n}g}"


def main():
    args = options(__doc__)
    out = args.out
    text = [
        "# Mesh stiffness from gear geometry (ISO 6336-1 method B and the potential-energy method)",
        "",
    ]

    # -- Wang et al. 2017's spur pair ---------------------------------------------------------------------------
    pair = GearPair(35, 58, 3.0, 20.0)
    iso, pem = mesh_stiffness(pair, "iso6336"), mesh_stiffness(pair, "pem")
    a_fit, fit_err = parabolic_fit(pem)
    rows = [
        (
            "contact ratio eps_alpha",
            "1.7330 (by hand, ISO 21771 eq. for eps_alpha)",
            f(iso.contact_ratio, 6),
            f(pem.contact_ratio, 6),
        ),
        ("c'_th (N/(mm um))", "-", f(iso.c_prime_th), f(pem.c_prime_th)),
        ("c' (N/(mm um))", "-", f(iso.c_prime), f(pem.c_prime)),
        ("c_gamma_alpha (N/(mm um))", "-", f(iso.c_gamma_alpha), f(pem.c_gamma_alpha)),
        ("k_mean (N/m)", "-", f(iso.k_mean), f(pem.k_mean)),
        (
            "k_min / k_max (N/m)",
            "-",
            f"{f(iso.k.min())} / {f(iso.k.max())}",
            f"{f(pem.k.min())} / {f(pem.k.max())}",
        ),
        ("peak-to-peak / mean", "-", f(np.ptp(iso.k) / iso.k_mean), f(np.ptp(pem.k) / pem.k_mean)),
    ]
    text += [
        "## Wang et al. 2017 Table 1 pair: 35/58 teeth, m = 3 mm, 20 deg, b = 20 mm, steel",
        "",
        "The paper gives only the geometry (its model uses a first-harmonic stiffness with a swept "
        "fluctuation eps), so there is no published stiffness to compare with; the contact ratio is checked "
        "against the hand value, and the two independent stiffness models against each other.",
        "",
        markdown_table(["quantity", "reference", "ISO 6336-1 B", "PEM"], rows),
        "",
        "The PEM terms at the middle of the path (sigma = eps/2, mm/N per pair): "
        + ", ".join(f"{k} {v[len(v) // 2]:.3g}" for k, v in pem.components.items())
        + ". The fillet foundation "
        "(bore = half the root diameter, h = 2) is the largest term, then shear and Hertz; bending is small "
        "for these stubby module-3 teeth.",
        "",
        f"ISO's mean and PEM's agree to {abs(pem.k_mean / iso.k_mean - 1) * 100:.2f} % here; that is partly "
        "luck: the PEM mean moves with the bore (below) and ISO's c' carries the empirical C_M = 0.8. ISO's "
        "waveform is a rectangle (c' single, 1.75 c' double: exactly the mean c'(0.75 eps + 0.25)); PEM's "
        "single-pair curve is rounded and asymmetric (pinion and gear teeth differ).",
        "",
    ]
    bores = [0.5, 0.35, 0.2] if not args.quick else [0.5, 0.2]
    brow = []
    for q in bores:
        r = mesh_stiffness(
            pair, "pem", bore_diameter=(q * 2 * pair.root_radius(1), q * 2 * pair.root_radius(2))
        )
        brow.append((f"{1 / q:.3g}", f(r.c_prime), f(r.c_gamma_alpha), f(np.ptp(r.k) / r.k_mean)))
    text += [
        "PEM sensitivity to the bore (h = r_f/r_int of Sainsot's fillet-foundation term):",
        "",
        markdown_table(["h", "c' (N/(mm um))", "c_gamma_alpha", "peak-to-peak / mean"], brow),
        "",
    ]

    # -- PEM waveform against zajicek2017's parabolic stiffness -------------------------------------------
    S = 8
    amp_pem, ph_pem = amplitude_phase(pem.k_fourier[:S])
    amp_iso, ph_iso = amplitude_phase(iso.k_fourier[:S])
    par = {
        a: amplitude_phase(np.column_stack(waveforms.parabolic_fourier(pem.contact_ratio, a, S)))
        for a in (0.387, a_fit)
    }
    rows = []
    for j in range(S):
        rows.append(
            (
                j + 1,
                f(amp_pem[j], 3),
                f"{ph_pem[j]:.0f}",
                f(par[0.387][0][j], 3),
                f"{par[0.387][1][j]:.0f}",
                f(par[a_fit][0][j], 3),
                f"{par[a_fit][1][j]:.0f}",
                f(amp_iso[j], 3),
                f"{ph_iso[j]:.0f}",
            )
        )
    text += [
        "## PEM Fourier series against the parabolic stiffness of zajicek2017 (Zajicek & Dupal 2017)",
        "",
        "Amplitude |a_j - i b_j| (over the mean) and phase (deg) of harmonic j, same contact ratio 1.733 and "
        "phase origin (a pair enters contact at t = 0). Parabolic: Gu-Velex-Sainsot-Bruyere a = 0.387 "
        f"(zajicek2017's default) and a = {a_fit:.3f}, the least-squares parabola through the PEM single-pair "
        f"curve (largest misfit {fit_err * 100:.1f} % of its peak).",
        "",
        markdown_table(
            [
                "j",
                "PEM amp",
                "phase",
                "par. 0.387",
                "phase",
                f"par. {a_fit:.3f}",
                "phase",
                "ISO rect.",
                "phase",
            ],
            rows,
        ),
        "",
        "Where they differ and why: the phases agree within a degree because all four waveforms jump at the "
        "same instants (a pair enters at t = 0 and leaves at t = eps - 1) and the jumps dominate the series; "
        "the amplitudes differ by the shape of the single-pair curve between the jumps. Gu et al.'s a = 0.387 "
        "(their value, not fitted to this pair) is a deeper parabola than the PEM curve of this pair "
        f"(a = {a_fit:.3f}), so it gives lower harmonics 2, 3, 5, 6 (by about 10 to 15 %); the parabola "
        "fitted to the PEM curve reproduces the PEM harmonics within a few per cent (the PEM curve is "
        "slightly asymmetric, which a parabola cannot follow). ISO's rectangle has no shape between the "
        "jumps and overestimates harmonics 2, 3, 5, 6 and underestimates the first.",
        "",
    ]
    fig = plots.figure(figsize=(7, 3.4))
    ax = fig.add_subplot(111)
    tau = pem.tau
    ax.plot(tau, pem.k / pem.k_mean, label="PEM (exact sum of pairs)")
    ax.plot(tau, iso.k / iso.k_mean, label="ISO 6336-1 B rectangle")
    ax.plot(
        tau,
        waveforms.parabolic_mesh(2 * np.pi * tau, pem.contact_ratio, 0.387),
        "--",
        label="parabolic a = 0.387 (zajicek2017)",
    )
    ax.plot(
        tau,
        waveforms.parabolic_mesh(2 * np.pi * tau, pem.contact_ratio, a_fit),
        ":",
        label=f"parabolic a = {a_fit:.3f} (PEM fit)",
    )
    ax.set_xlabel("mesh periods")
    ax.set_ylabel("k / k_mean")
    ax.set_title("35/58, m = 3 mm: mesh stiffness over its mean", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, frameon=False)
    plots.save(fig, out / "mesh_stiffness_waveforms.png")
    plots.save(plots.mesh_stiffness_plot(pem), out / "mesh_stiffness_pem_35_58.png")

    # -- Samani et al. 2021's spiral bevel pair through Tredgold ---------------------------------------------------
    bevel = BevelPair(
        47,
        55,
        3.15,
        20.0,
        pressure_angle=21.0,
        spiral_angle=5.0,
        pitch_angle1=40.31,
        pitch_angle2=49.29,
    )
    eq = bevel.equivalent
    biso = mesh_stiffness(eq, "iso6336", E=209000.0, torque=250.0)
    bpem = mesh_stiffness(eq, "pem", E=209000.0)
    rows = [
        ("virtual teeth z_v = z/cos delta", f"{eq.z1:.3f} / {eq.z2:.3f}"),
        ("mean module m_m (mm), normal m_mn", f"{bevel.mean_module:.4f}, {eq.module:.4f}"),
        ("eps_alpha, eps_beta", f"{eq.contact_ratio:.4f}, {eq.overlap_ratio:.4f}"),
        (
            "ISO c' (load-corrected), c_gamma_alpha (N/(mm um))",
            f"{biso.c_prime:.3f} (f_F = {biso.iso.load_factor:.3f}), {biso.c_gamma_alpha:.3f}",
        ),
        ("ISO k_mean (N/m)", f(biso.k_mean)),
        ("PEM c', c_gamma_alpha (N/(mm um))", f"{bpem.c_prime:.3f}, {bpem.c_gamma_alpha:.3f}"),
        ("PEM k_mean (N/m)", f(bpem.k_mean)),
        (
            "peak-to-peak / mean: ISO, PEM",
            f"{np.ptp(biso.k) / biso.k_mean:.3f}, {np.ptp(bpem.k) / bpem.k_mean:.3f}",
        ),
        (
            "torsional K_eq = k_mean r_bm1^2 (N m/rad), PEM",
            f(bpem.k_mean * (bevel.mean_base_radius(1) * 1e-3) ** 2),
        ),
    ]
    text += [
        "## Samani et al. 2021 Table 1 spiral bevel pair through its Tredgold equivalent (an approximation)",
        "",
        "47/55 teeth, outer module 3.15 mm, 21 deg, mean spiral angle 5 deg (taken as the helix angle of the "
        "equivalent pair: thin-slice stagger eps_beta), pitch angles 40.31/49.29 deg, b = 20 mm, E = 209 GPa. "
        "The paper takes its GSOS from Peng et al. (its Fig. 3, a plot; no numbers), so there is no value to "
        "compare; Tredgold ignores the taper, the varying module and the localised contact of real spiral "
        "bevel teeth, so these numbers are an estimate of the mean stiffness, not of its waveform.",
        "",
        markdown_table(["quantity", "value"], rows),
        "",
        f"Nominal torque 250 N m at the mean pinion radius gives F_t/b = "
        f"{250e3 / (bevel.mean_module * 47 / 2) / 20:.0f} N/mm, above 100: no ISO load correction.",
        "",
    ]
    plots.save(plots.mesh_stiffness_plot(bpem), out / "mesh_stiffness_bevel_tredgold.png")

    # -- ROSS's docstring pair ---------------------------------------------------------------------------
    ross = GearPair(62, 62, 2.0, 20.0, pressure_angle=np.degrees(0.349066))
    riso, rpem = (
        mesh_stiffness(ross, "iso6336", E=211000.0),
        mesh_stiffness(ross, "pem", E=211000.0, nu=0.3, bore_diameter=35.0),
    )
    ross_k = 419603831.338
    rows = [
        (
            "contact ratio",
            f"{ross_k * 18 / (0.02 * 211e9):.6f} (from ROSS's printed stiffness)",
            f(ross.contact_ratio, 7),
        ),
        (
            "mean mesh stiffness (N/m)",
            f"{f(ross_k)} (ROSS: eps b E/18)",
            f"ISO {f(riso.k_mean)}, PEM {f(rpem.k_mean)}",
        ),
    ]
    text += [
        "## Cross-check with ROSS (petrobras/ross, Mesh docstring: 62/62, m = 2 mm, b = 20 mm, E = 211 GPa, "
        "bore 35 mm)",
        "",
        markdown_table(["quantity", "ROSS", "gearctl"], rows),
        "",
        "ROSS's printed `mesh.stiffness` is its simple equivalent formula eps b E1 E2/(9(E1 + E2)), not its "
        "PEM curve (which needs ROSS itself to evaluate; it is not installed here), so only the contact ratio "
        "is an exact check (it agrees to 1e-10); the means agree within "
        f"{abs(riso.k_mean / ross_k - 1) * 100:.0f} % (ISO) and {abs(rpem.k_mean / ross_k - 1) * 100:.0f} % (PEM).",
        "",
    ]

    # -- what the stiffness model changes in the dynamics ----------------------------------------------
    data = tomllib.loads((models_dir() / "wang2017-gears.toml").read_text())
    base = model_from_dict(data, where="wang2017-gears")
    d = base.defaults
    first = dict(data, geometry=dict(data["geometry"], harmonics=1), name="first-harmonic")
    parab = {k: v for k, v in data.items() if k != "geometry"}
    parab.update(
        name="parabolic",
        definitions={
            "k_mesh": f"parabolic_mesh(Omega*t, {pem.contact_ratio!r}, 0.387, 20)",
            **data["definitions"],
        },
        parameters=[
            dict(q, default=d[q["name"]], source="from wang2017-gears") for q in data["parameters"]
        ],
    )
    models = {
        "PEM, 20 harmonics": base,
        "PEM, first harmonic": model_from_dict(first),
        "parabolic a = 0.387": model_from_dict(parab),
    }
    omegas = np.linspace(0.3, 1.5, 4 if args.quick else 25)
    N, M = (60, 10) if args.quick else (400, 100)
    names = list(models)
    rms = {
        name: [simulate(m, {"Omega": w}, transient=N, periods=M).rms for w in omegas]
        for name, m in models.items()
    }
    rows = [(f"{w:.2f}", *(f"{rms[n][i]:.4f}" for n in models)) for i, w in enumerate(omegas)]
    text += [
        "## The stiffness model in the dynamics (wang2017-gears, from rest, Fm and zeta from the geometry)",
        "",
        f"RMS of the DTE (over the backlash) after {N} transient periods, over {M} kept periods, "
        f"Fm = {d['Fm']:.4f}, zeta = {d['zeta']:.3f}.",
        "",
        markdown_table(["Omega", *models], rows),
        "",
        *[
            f"Largest RMS difference of '{n}' from the 20-harmonic PEM model: "
            f"{np.max(np.abs(np.subtract(rms[n], rms[names[0]]))):.4f} at Omega = "
            f"{omegas[int(np.argmax(np.abs(np.subtract(rms[n], rms[names[0]]))))]:.2f}."
            for n in names[1:]
        ],
        "",
        *[
            f"'{n}' departs from the 20-harmonic PEM model by more than 0.02 at Omega = "
            + (
                ", ".join(
                    f"{w:.2f}"
                    for w, d in zip(omegas, np.abs(np.subtract(rms[n], rms[names[0]])))
                    if d > 0.02
                )
                or "none of the frequencies"
            )
            + "."
            for n in names[1:]
        ],
        "",
        "(Quick run: 4 frequencies and short transients; the next sentences describe the full run.) "
        * bool(args.quick)
        + "Elsewhere the three agree within 0.02: the response is dominated by the mean load and the unit dead "
        "zone. Where they differ, one model's response has jumped to another branch (for instance, "
        "contact loss begins at another frequency). Dropping harmonics 2 to 20 (amplitudes up to 0.14 of the mean) moves "
        "these jumps at more frequencies than replacing the PEM shape by the parabola, whose harmonics are "
        "within about 15 % of the PEM's. These are single runs from rest, not a continuation: a jump can "
        "also mean coexisting attractors.",
        "",
    ]
    fig = plots.figure(figsize=(6, 3.4))
    ax = fig.add_subplot(111)
    for name in models:
        ax.plot(omegas, rms[name], ".-", label=name)
    ax.set_xlabel("Omega = omega_mesh / omega_n")
    ax.set_ylabel("RMS of the DTE / b")
    ax.set_title("wang2017-gears: the stiffness model in the response", fontsize=9)
    ax.legend(fontsize=7)
    plots.save(fig, out / "mesh_stiffness_dynamics.png")
    text += [
        "Figures: `mesh_stiffness_waveforms.png`, `mesh_stiffness_pem_35_58.png`, "
        "`mesh_stiffness_bevel_tredgold.png`, `mesh_stiffness_dynamics.png`."
    ]
    write(out, "mesh_stiffness", "\n".join(text))


if __name__ == "__main__":
    main()
