"""The human-readable text the commands print, one function per result."""


def named(names, values, digits=10):
    """``name=value, ...``."""
    return ", ".join(f"{n}={v:.{digits}g}" for n, v in zip(names, values))


def character_grid(rows, row_values, column_name, column_values):
    """Lines drawing a grid of one character per cell, its last row on top, with the axes.

    Parameters
    ----------
    rows : sequence of str
        One string per row (the first is the bottom row), one character per column.
    row_values : sequence of float
        The value of each row, printed at its left.
    column_name : str
        The variable along the rows.
    column_values : sequence of float
        Its values (the first and last are printed under the grid).

    Returns
    -------
    list of str
        The lines.
    """
    lines = [f"  {v:10.5g} |{row}" for v, row in zip(row_values[::-1], rows[::-1])]
    lines.append(f"  {'':10} +{'-' * len(column_values)}")
    lines.append(f"  {'':10}  {column_name} {column_values[0]:g} .. {column_values[-1]:g}")
    return lines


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
        f"{res.overlap_ratio:.4f}, total eps_gamma = {res.total_contact_ratio:.4f} "
        f"({res.pairs_in_contact[0]} or {res.pairs_in_contact[1]} pairs in contact), base pitch "
        f"{pair.base_pitch:.4f} mm",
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


METHOD_NAMES = {"harmonic": "harmonic balance"}
"""How the text names a method whose name is short for something (``PeriodicOrbit.method``)."""


def orbit(model, orbit):
    from gearctl.orbits.floquet import format_multipliers

    fl = orbit.floquet
    return (
        f"{model.name}: periodic orbit of period {orbit.multiple}T = {orbit.period:.6g} by "
        f"{METHOD_NAMES.get(orbit.method, orbit.method)} ({orbit.iterations} Newton iterations, {orbit.elapsed_s:.3f} s)\n"
        f"  x(0) = "
        + named(model.state_names, orbit.state0)
        + "\n  multipliers: "
        + format_multipliers(fl.multipliers)
        + f"  ->  {fl.stability}\n"
        f"  DTE range: [{orbit.y_range[0]:.6g}, {orbit.y_range[1]:.6g}]\n"
        f"  residual {orbit.residual:.2e}, |det M - exp(int tr J)| = {fl.liouville_error:.2e}"
    )


def harmonic_check(check):
    """The lines a harmonic-balance orbit adds: Hill against the monodromy, the residual, the
    harmonics' decay (empty for the other methods)."""
    if not check:
        return ""
    from gearctl.orbits.floquet import format_multipliers

    amps = [a for a in check["amplitudes"] if a == a]  # k = 0..H
    top = max(amps[1:], default=0.0)
    tail = amps[-1] / top if top > 0 else float("nan")
    hill = format_multipliers([complex(*m) for m in check["hill_multipliers"]])
    mono = format_multipliers([complex(*m) for m in check["monodromy_multipliers"]])
    return (
        f"\n  Hill's multipliers: {hill}"
        f"\n  engine monodromy of the reconstructed orbit: {mono}  (disagreement "
        f"{check['hill_monodromy_disagreement']:.1e})"
        f"\n  H = {check['harmonics']}: time-domain residual {check['time_residual']:.2e}, "
        f"|Y_H| / max_k>0 |Y_k| = {tail:.1e}"
    )


def largest_multipliers(mu, digits=6, limit=6, floor=0.1, origin=""):
    """The multipliers, or when there are more than ``limit`` the largest in modulus.

    Shown: those with modulus at least ``floor`` (at least one, at most ``limit``, a complex
    pair kept whole), largest first, then how many more there are and their largest modulus.
    """
    from gearctl.orbits.floquet import format_multipliers

    mu = [complex(m) for m in mu]
    if len(mu) <= limit:
        return format_multipliers(mu, digits)
    order = sorted(mu, key=lambda m: (-abs(m), -m.imag))
    shown = [m for m in order[:limit] if abs(m) >= floor] or order[:1]
    rest = order[len(shown) :]
    for m in list(shown):  # complex pairs kept whole
        if m.imag and not any(abs(w - m.conjugate()) < 1e-12 for w in shown):
            i = min(range(len(rest)), key=lambda i: abs(rest[i] - m.conjugate()), default=None)
            if i is not None and abs(rest[i] - m.conjugate()) < 1e-9 * (1 + abs(m)):
                shown.append(rest.pop(i))
    text = format_multipliers(shown, digits)
    if rest:
        text += (
            f" (the {len(shown)} largest in modulus of {len(mu)}{origin}; the other "
            f"{len(rest)} have |mu| <= {abs(rest[0]):.2g}; all in --json)"
        )
    return text


def control(model, res):
    from gearctl.orbits.floquet import format_multipliers

    capture = f"; capture radius {res.capture_radius:.3g}" if res.capture_radius is not None else ""
    n, m = len(res.closed_loop_multipliers), len(res.open_loop_multipliers)
    origin = f": the delay line's {n - m} samples are states of the loop" if n > m else ""
    closed = largest_multipliers(res.closed_loop_multipliers, 6, origin=origin)
    return (
        f"{model.name}: {res.method} on the period-{res.target.multiple} orbit x*(0) = "
        + ", ".join(f"{v:.8g}" for v in res.target.state0)
        + f"\n  open-loop multipliers:   {format_multipliers(res.open_loop_multipliers, 6)}"
        f"\n  closed-loop multipliers: {closed}"
        f"\n  {res.message}; final distance {res.final_distance:.2e}; control signal "
        f"{res.signal_label}: RMS {res.control_rms:.4g}, peak {res.control_max:.4g}{capture} "
        f"({res.elapsed_s:.2f} s)"
    )


FEIGENBAUM_DELTA = 4.669201609102990
"""Feigenbaum's constant delta (Feigenbaum 1978), the limit of the cascade's ratios."""


def _ratio_text(values):
    """The ratios of successive PD values, or why there are none."""
    from gearctl.bifurcation.switching import feigenbaum_ratios

    return ", ".join(f"{r:.4g}" for r in feigenbaum_ratios(values)) or "none (3 PD values needed)"


def cascade_lines(casc):
    """The cascade's PD values and its estimates of Feigenbaum's delta, against the constant."""
    pd = list(casc.pd_values)
    lines = [
        "PD values of the cascade (first PD of each level): "
        + (", ".join(f"{v:.8g}" for v in pd) or "-"),
        "  estimates of Feigenbaum's delta, (l_k - l_k-1)/(l_k+1 - l_k): "
        + _ratio_text(pd)
        + f" (the limit of an infinite cascade: {FEIGENBAUM_DELTA:.8g}, Feigenbaum 1978)",
    ]
    # each level's branch may return to its parent at a second PD point: that sequence too
    other = []
    for b, first in zip(casc.branches, pd):
        pds = [s.value for s in b.special_points if s.type == "PD" and s.located]
        rest = [v for v in pds if abs(v - first) > 1e-9 * (1 + abs(first))]
        if len(rest) != 1:
            break
        other.append(rest[0])
    steps = [b - a for a, b in zip(other, other[1:])]
    if len(other) >= 2 and (all(d > 0 for d in steps) or all(d < 0 for d in steps)):  # monotone
        lines.append(
            "  from the other PD of each level ("
            + ", ".join(f"{v:.8g}" for v in other)
            + "): "
            + _ratio_text(other)
        )
    return lines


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
        lines += cascade_lines(st.cascade)
    if st.curves is not None:
        for c in st.curves.curves:
            lines.append(
                f"{c.type} curve in ({st.param}, {st.curves.param2}): "
                + ", ".join(f"({v:.6g}, {v2:.4g})" for v, v2 in c.points)
            )
    return "\n".join(lines)


def _special_point_lines(b):
    lines = []
    for s in b.special_points:
        how = "located" if s.located else "bracketed"
        lines.append(
            f"  {s.type} at {b.param} = {s.value:.10g}  (DTE max {s.y_max:.6g}, "
            f"{how} to {s.precision:.1e})"
        )
    return lines


def special_point_gap(a, b):
    """The largest distance from a special point of branch ``a`` to the nearest of ``b`` of its
    type (None when a type of ``a`` has none in ``b``, or ``a`` has none)."""
    gaps = []
    for s in a.special_points:
        same = [abs(s.value - t.value) for t in b.special_points if t.type == s.type]
        if not same:
            return None
        gaps.append(min(same))
    return max(gaps) if gaps else None


def harmonic(model, hb):
    import numpy as np

    b = hb.branch
    adaptive = f", adaptive to {hb.adaptive:.1e}" if hb.adaptive is not None else ""
    used = hb.harmonics_used
    H = (
        f"H = {int(used.min())}..{int(used.max())}"
        if used.size and used.min() != used.max()
        else f"H = {hb.harmonics}"
    )
    lines = [
        f"{model.name}: harmonic balance ({H}{adaptive}), period-{b.multiple}T branch in "
        f"{b.param}, {len(b.points)} points, {b.newton_steps} Newton steps, {hb.elapsed_s:.2f} s; "
        f"end: {b.end_reason}"
    ]
    lines += _special_point_lines(b)
    if len(b.points):
        A = np.asarray(hb.amplitudes, float)
        last = np.array([row[np.isfinite(row)][-1] for row in A])
        tail = float(np.max(last / np.nanmax(A[:, 1:], axis=1)))
        lines.append(
            f"  time-domain residual at most {float(np.max(hb.residual)):.1e} over the branch; "
            f"highest harmonic |Y_H| / max_k>0 |Y_k| at most {tail:.1e}"
        )
        i = int(np.argmax(hb.disagreement))
        lines.append(
            "  Hill against the engine's monodromy multipliers: largest disagreement "
            f"{float(hb.disagreement[i]):.1e} (at {b.param} = {b.points[i].value:.6g})"
        )
    if hb.shooting is not None:
        s = hb.shooting
        gap = special_point_gap(b, s)
        where = f"; special points within {gap:.1e} of shooting's" if gap is not None else ""
        lines.append(
            f"  shooting on the same interval: {len(s.points)} points, {s.elapsed_s:.2f} s, "
            f"{len(s.special_points)} special points{where}"
        )
    return "\n".join(lines)
