"""The human-readable text the commands print, one function per result."""


def named(names, values, digits=10):
    """``name=value, ...``."""
    return ", ".join(f"{n}={v:.{digits}g}" for n, v in zip(names, values))


def models(models):
    lines = []
    for m in models:
        lines.append(f"{m.name}: {m.meta.get('description', '')}")
        lines.append(f"    states: {', '.join(m.state_names)}")
        lines.append(
            "    parameters: " + ", ".join(f"{q.name}={q.default:g}" for q in m.parameters)
        )
        if "geometry" in m.meta:  # a pair given by geometry: the stiffness and scales computed
            g = m.meta["geometry"]
            sc = g["scales"]
            lines.append(
                f"    from [geometry]: {g['stiffness']['method']} k_mean = "
                f"{g['stiffness']['k_mean']:.6g} N/m, omega_n = {sc['omega_n']:.6g} rad/s, "
                f"I_eq = {sc['I_eq']:.4g} kg m^2, theta_b = {sc['theta_b']:.4g} rad, "
                f"omega_mesh = {sc['omega_mesh']:.6g} rad/s"
            )
    return "\n".join(lines)


def simulation(model, sim):
    o = sim.options
    return (
        f"{model.name}: T = {sim.period:.6g}, {o['transient']} + {o['periods']} periods "
        f"({sim.method}, {sim.elapsed_s:.3f} s)\n"
        f"  RMS of the DTE: {sim.rms:.6g}\n"
        f"  DTE range: [{sim.y_range[0]:.6g}, {sim.y_range[1]:.6g}]\n"
        f"  last Poincare sample: " + named(model.state_names, sim.poincare[:, -1], 8)
    )


def sweep(model, res):
    lines = [
        f"{model.name}: {res.param} sweep, {len(res.values)} values, {res.options['start']} "
        f"start, {res.computed} computed + {res.reused} reused in {res.elapsed_s:.2f} s",
        f"{'value':>10} {'dir':>4} {'x0':>3} {'period':>7} {'kind':>15} {'RMS':>10} "
        f"{'lyapunov':>10}",
    ]
    for q in res.points:
        lines.append(
            f"{q.value:10.5g} {q.direction:>4} {q.start:3d} {str(q.multiple or '-'):>7} "
            f"{q.kind:>15} {q.rms:10.5g} {q.lyapunov:10.3g}"
        )
    return "\n".join(lines)


def stiffness(pair, res):
    iso = res.iso
    lines = [
        f"gear pair {pair.z1:g}/{pair.z2:g}, m = {pair.module:g} mm, b = {pair.face_width:g} mm, "
        f"alpha = {pair.pressure_angle:g} deg, beta = {pair.helix_angle:g} deg, "
        f"x = {pair.x1:g}/{pair.x2:g}",
        f"  contact ratio eps_alpha = {res.contact_ratio:.4f}, overlap eps_beta = "
        f"{res.overlap_ratio:.4f}, base pitch {pair.base_pitch:.4f} mm",
        f"  ISO 6336-1 B: q' = {iso.q_prime:.6f} mm um/N, c'_th = {iso.c_prime_th:.4f}, "
        f"C_M = {iso.C_M:g}, C_R = {iso.C_R:.4f}, C_B = {iso.C_B:.4f}, "
        f"E/E_st = {iso.E_ratio:.4f}, load {iso.load_factor:.4f}",
        f"  {res.method}: c'_th = {res.c_prime_th:.4f}, c' = {res.c_prime:.4f}, "
        f"c_gamma_alpha = {res.c_gamma_alpha:.4f} N/(mm um)",
        f"  k_mean = {res.k_mean:.6g} N/m, range [{res.k.min():.6g}, {res.k.max():.6g}] N/m",
        "  k_fourier (a_j, b_j over the mean): "
        + ", ".join(f"({a:.4f}, {b:.4f})" for a, b in res.k_fourier[:5])
        + (" ..." if len(res.k_fourier) > 5 else ""),
    ]
    return "\n".join(lines + [f"  note: {n}" for n in iso.notes])


def derived(d, equations, model_file=None):
    removed = " (rigid-body mode removed)" if d.relative else ""
    return (
        f"{d.name}: bodies {', '.join(d.bodies)}; coordinates {', '.join(d.coordinates)}"
        f"{removed}\n" + equations + (f"\nmodel file written to {model_file}" if model_file else "")
    )


def stability(model, chart):
    kinds = {k: sum(b.kind == k for b in chart.borders) for k in ("T", "2T")}
    how = "one eigenvalue problem per column" if chart.affine and chart.method == "pgf" else "grid"
    return (
        f"{model.name}: stability over {chart.param} ({len(chart.values)} values) x "
        f"{chart.param2} ({len(chart.values2)} values), method {chart.method} ({how}, "
        f"{chart.elapsed_s:.3f} s)\n"
        f"  unstable points: {int(chart.unstable.sum())} of {chart.unstable.size}\n"
        f"  borders: {kinds['T']} of kind T (multiplier +1), {kinds['2T']} of kind 2T "
        "(multiplier -1)"
    )


def steady(model, ss, harmonics):
    amp = [abs(complex(*c)) for c in harmonics[:6]]
    return (
        f"{model.name}: periodic steady state by the periodic Green's function, "
        f"{ss.harmonics} harmonics, T = {ss.period:.6g}\n  x(0) = "
        + named(model.state_names, ss.state0)
        + f"\n  DTE range: [{ss.y_range[0]:.6g}, {ss.y_range[1]:.6g}]\n  |Y_j|, j = 0..5: "
        + ", ".join(f"{a:.4g}" for a in amp)
        + f"\n  truncation tail: {ss.tail:.2e}"
    )


def orbit(model, orbit):
    from gearctl.orbits.floquet import format_multipliers

    fl = orbit.floquet
    return (
        f"{model.name}: periodic orbit of period {orbit.multiple}T = {orbit.period:.6g} by "
        f"{orbit.method} ({orbit.iterations} Newton iterations, {orbit.elapsed_s:.3f} s)\n"
        f"  x(0) = "
        + named(model.state_names, orbit.state0)
        + "\n  multipliers: "
        + format_multipliers(fl.multipliers)
        + f"  ->  {fl.stability}\n"
        f"  DTE range: [{orbit.y_range[0]:.6g}, {orbit.y_range[1]:.6g}]\n"
        f"  residual {orbit.residual:.2e}, |det M - exp(int tr J)| = {fl.liouville_error:.2e}"
    )


def control(model, res):
    from gearctl.orbits.floquet import format_multipliers

    capture = f"; capture radius {res.capture_radius:.3g}" if res.capture_radius is not None else ""
    return (
        f"{model.name}: {res.method} on the period-{res.target.multiple} orbit x*(0) = "
        + ", ".join(f"{v:.8g}" for v in res.target.state0)
        + f"\n  open-loop multipliers:   {format_multipliers(res.open_loop_multipliers, 6)}"
        f"\n  closed-loop multipliers: {format_multipliers(res.closed_loop_multipliers, 6)}"
        f"\n  {res.message}; final distance {res.final_distance:.2e}; control RMS "
        f"{res.control_rms:.4g}, peak {res.control_max:.4g}{capture} ({res.elapsed_s:.2f} s)"
    )


def continuation(model, st):
    lines = []
    for b in st.branches:
        lines.append(
            f"{model.name}: period-{b.multiple}T branch in {b.param}, {len(b.points)} points, "
            f"{b.newton_steps} Newton steps, {b.elapsed_s:.2f} s; end: {b.end_reason}"
        )
        for s in b.special_points:
            how = "located" if s.located else "bracketed"
            lines.append(
                f"  {s.type} at {b.param} = {s.value:.10g}  (DTE max {s.y_max:.6g}, "
                f"{how} to {s.precision:.1e})"
            )
    if st.cascade is not None:
        lines.append(
            "PD values of the cascade: "
            + ", ".join(f"{v:.8g}" for v in st.cascade.pd_values)
            + "; Feigenbaum ratios: "
            + (", ".join(f"{r:.4g}" for r in st.cascade.ratios) or "-")
        )
    if st.curves is not None:
        for c in st.curves.curves:
            lines.append(
                f"{c.type} curve in ({st.param}, {st.curves.param2}): "
                + ", ".join(f"({v:.6g}, {v2:.4g})" for v, v2 in c.points)
            )
    return "\n".join(lines)
