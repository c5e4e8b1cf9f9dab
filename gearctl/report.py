"""``gearctl report``: the main analyses of a model in one HTML page with figures and key numbers.

The report is a list of sections (:data:`SECTIONS`); each is a function
``section(model, params, out) -> Section`` that computes through the same library calls as
the command line (:func:`gearctl.simulate`, :func:`gearctl.find_orbit`, :func:`gearctl.sweep`
with :func:`gearctl.sweeps.phase_portraits.portraits`, :func:`gearctl.bifurcation.diagram.study`,
:func:`gearctl.feedback.stabilise` ...), writes its figures into ``out`` and returns its HTML.

Which parameter the sweep and the continuation vary, over which range, and at which point
the single-point sections run, the model says (:func:`report_setup`): a model file may
declare them in a ``[report]`` table::

    [report]
    param = "Omega"          # the parameter swept and continued
    values = [2.5, 0.5]      # from, to of the sweep (and of the continuation by default)
    continuation = [2.5, 1.1]  # optional: the continuation's own range (starts at the first)
    point = {Omega = 1.8}    # optional: parameter values of the single-point sections

The continuation is followed for at most :data:`CONTINUATION_POINTS` points; a branch that
runs off to that limit (up the unbounded resonance of a linear model, say) is shown only while
its DTE stays within :data:`RESPONSE_BOUND` times the starting orbit's.
"""

import html
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

from gearctl.results import Result


@dataclass(frozen=True)
class Section:
    """One section of the report.

    Attributes
    ----------
    title : str
        Its heading.
    body : str
        Its HTML.
    numbers : dict
        Its key numbers (written into ``report.json``).
    """

    title: str
    body: str
    numbers: dict


@dataclass(frozen=True)
class ReportNumbers(Result):
    """The key numbers of a report, as written into ``report.json``.

    Attributes
    ----------
    model : str
        The model's name.
    params : dict
        Every parameter value of the report's operating point.
    sections : dict
        Section title -> its key numbers.
    """

    kind: ClassVar[str] = "report"

    model: str
    params: dict
    sections: dict


@dataclass(frozen=True)
class ReportSetup:
    """What the report varies and where it looks, from the model's ``[report]`` table.

    Attributes
    ----------
    param : str or None
        The parameter swept and continued (None: the model has no parameter to vary).
    values : tuple of float
        ``(start, stop)`` of ``param``.
    point : dict
        Parameter values of the single-point sections (simulation, orbit, control).
    declared : bool
        Whether the model file declared ``param`` and ``values`` (else the fallback).
    continuation : tuple of float
        ``(start, stop)`` of the continuation: the declared ``continuation``, else ``values``.
    """

    param: str | None
    values: tuple = ()
    point: dict = field(default_factory=dict)
    declared: bool = False
    continuation: tuple = ()


def _fallback_param(model):
    """The first parameter the excitation period depends on with a nonzero default, else the
    first parameter with a nonzero default."""
    import casadi as ca

    s = model.symbolic
    nonzero = [q.name for q in model.parameters if q.default != 0]
    freq = [
        n
        for i, n in enumerate(model.parameter_names)
        if n in nonzero and ca.depends_on(s.period_expr, s.param[i])
    ]
    return (freq or nonzero or [None])[0]


def report_setup(model, params=None) -> ReportSetup:
    """The parameter, range and point of the report, from the model's ``[report]`` table.

    Without a declaration the parameter is the first one the excitation period depends on
    (the mesh frequency; else the first with a nonzero default) and its range runs from 1.4
    down to 0.28 times its value. The continuation runs over the table's ``continuation``
    range when it declares one, else over the same range as the sweep.

    Parameters
    ----------
    model : Model
        The model.
    params : dict, optional
        Parameter values overriding the model's defaults (the fallback range scales with them).

    Returns
    -------
    ReportSetup
        The choice.
    """
    table = model.meta.get("report") or {}
    point = dict(table.get("point", {}))
    cont = tuple(table.get("continuation", ()))
    if "param" in table and "values" in table:
        values = tuple(table["values"])
        return ReportSetup(table["param"], values, point, True, cont or values)
    param = table.get("param") or _fallback_param(model)
    if param is None:
        return ReportSetup(None, (), point)
    v = model.parameter_dict(model.parameter_values(params))[param]
    values = tuple(table.get("values") or (1.4 * v, 0.28 * v))
    return ReportSetup(param, values, point, continuation=cont or values)


def has_dead_zone(model) -> bool:
    """Whether the model's equations have a dead zone (backlash) at all.

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    bool
        True when an equation calls ``backlash`` or ``deadzone`` (building blocks expanded).
    """
    from gearctl.model.export import printable

    calls = printable(model, keep_blocks=False)[3].calls
    return any(kind.startswith("deadzone") for kind, _ in calls.values())


def _is_linear(model):
    """Whether the model is linear in its state (:func:`gearctl.linear.linear_state` accepts it)."""
    from gearctl import linear
    from gearctl.errors import InputError

    try:
        linear.linear_state(model, model.parameter_values())
    except InputError:
        return False
    return True


def _table(rows, head):
    cells = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><tr>{cells}</tr>{body}</table>"


def _numbers(numbers, fmt=".6g"):
    rows = [(k, f"{v:{fmt}}" if isinstance(v, float) else v) for k, v in numbers.items()]
    return _table(rows, ["quantity", "value"])


def _figure(name, caption):
    return f'<figure><img src="{name}" alt="{html.escape(caption)}"><figcaption>{html.escape(caption)}</figcaption></figure>'


def _at_point(model, params):
    """The parameter values of the single-point sections: the model's report point, then ``params``."""
    return {**report_setup(model).point, **(params or {})}


def model_section(model, params, out) -> Section:
    """The model: citation, equation, parameters with their sources, excitation waveforms.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section.
    """
    p = model.parameter_values(params)
    rows = [
        (q.name, f"{v:g}", q.unit, q.description, q.source) for q, v in zip(model.parameters, p)
    ]
    body = (
        f"<p>{html.escape(model.meta.get('description', ''))}</p>"
        f"<p><b>Equation.</b> <code>{html.escape(model.meta.get('equation', ''))}</code></p>"
        f"<p><b>Source.</b> {html.escape(model.meta.get('citation', ''))}</p>"
        + (
            f"<p><b>Backlash.</b> {model.backlash} dead zone</p>"
            if has_dead_zone(model)
            else "<p><b>Backlash.</b> none: the equations are smooth in the state.</p>"
        )
        + _table(rows, ["parameter", "value", "unit", "meaning", "source"])
    )
    if model.functions.signals.n_out():
        _excitation_figure(model, p, out / "excitation.png")
        body += _figure(
            "excitation.png",
            "Excitation signals of the model (stiffness, error, load) over two periods",
        )
    notes = html.escape(model.meta.get("notes", ""))
    body += f"<details><summary>notes</summary><pre>{notes}</pre></details>"
    return Section(f"Model {model.name}", body, {"period": model.excitation_period(p)})


def _excitation_figure(model, p, path):
    from gearctl import plots

    f = model.functions
    T = model.excitation_period(p)
    t = np.linspace(0, 2 * T, 801)
    vals = f.signals.map(t.size)(t[None, :], np.zeros((len(model.states), t.size)), p)
    vals = vals if isinstance(vals, (list, tuple)) else [vals]
    fig = plots.figure((7, 3))
    ax = fig.add_subplot()
    for name, v in zip(f.signals.name_out(), vals):
        v = np.array(v).ravel()
        if np.ptp(v) > 0 and name not in ("theta",):
            ax.plot(t / T, v, label=name)
    ax.set_xlabel("t / T")
    ax.set_title("excitation over two periods")
    ax.legend(fontsize=8)
    plots.save(fig, path)


def simulation_section(model, params, out) -> Section:
    """A long simulation from the zero state: time series, phase portrait, Poincare samples.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section.
    """
    from gearctl import plots
    from gearctl.simulation import simulate
    from gearctl.sweeps.analysis import detect_period

    sim = simulate(model, _at_point(model, params), transient=300, periods=100)
    period = detect_period(sim.poincare)
    response = f"period {period}" if period else "no period up to 32 (long-period or chaotic)"
    plots.save(plots.time_series_plot(sim), out / "time_series.png")
    plots.save(plots.phase_portrait_plot(sim), out / "phase_portrait.png")
    numbers = {
        "RMS of the DTE": sim.rms,
        "DTE min": sim.y_range[0],
        "DTE max": sim.y_range[1],
        "spread of the last 32 Poincare samples": float(np.ptp(sim.poincare[0, -32:])),
        "simulation time (s)": sim.elapsed_s,
        "response period (T)": period,
    }
    o = sim.options
    body = (
        f"<p>{o['transient']} transient + {o['periods']} kept periods from the zero state, "
        f"{sim.method} with {o['steps_per_period']} steps per period. The response at this "
        f"point: <b>{response}</b> (the Poincare samples repeat every {period or '-'} periods; "
        "detection at relative tolerance 1e-6).</p>"
        + _numbers(numbers)
        + _figure("time_series.png", "DTE over the last 10 periods, samples at t = kT marked")
        + _figure(
            "phase_portrait.png", "Phase portrait of the kept periods with the Poincare section"
        )
    )
    return Section("Simulation", body, numbers)


def _display(row):
    r"""A LaTeX row for display: no alignment ``&``; ``\left(``/``\right)`` plain when no
    fraction needs them tall (mathtext draws them too small around a single symbol)."""
    from gearctl.typeset import plain_delimiters

    row = row.replace("&", "")
    return row if "\\frac" in row else plain_delimiters(row)


def equations_section(model, params, out) -> Section:
    """The equations of motion as gearctl derives and exports them, typeset as inline SVG.

    The rows of :func:`gearctl.model.export.latex` (names by its
    :func:`~gearctl.model.export.latex_name` rule) are typeset by :mod:`gearctl.typeset`:
    vector outlines sized to the text, long rows broken into lines.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section.
    """
    from gearctl.model.export import latex, text
    from gearctl.typeset import equation_html

    rows = latex(model).split(" \\\\\n")
    eqs = "".join(equation_html(_display(row)) for row in rows)
    zone = (
        "; the dead zone of half-width b is written f<sub>b</sub>" if has_dead_zone(model) else ""
    )
    body = (
        f"<p>Rendered from <code>gearctl export {html.escape(model.name)} --format latex</code>"
        f"{zone}.</p>"
        + eqs
        + f"<details><summary>plain text</summary><pre>{html.escape(text(model))}</pre></details>"
    )
    return Section("Equations of motion", body, {"equations": len(rows)})


def _orbit_row(o):
    from gearctl.orbits.floquet import format_multipliers

    return (
        o.method,
        ", ".join(f"{v:.10g}" for v in o.state0),
        format_multipliers(o.multipliers, 6),
        o.floquet.stability,
        f"{o.liouville_error:.1e}",
        f"{o.elapsed_s:.3f}",
    )


def orbit_section(model, params, out) -> Section:
    """The period-1 orbit by shooting and by collocation, its Floquet multipliers and stability.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section.
    """
    from gearctl import plots
    from gearctl.errors import NumericalError
    from gearctl.orbits import Collocation, Shooting, find_orbit
    from gearctl.orbits.attractor import attractor_simulation

    rows, numbers, orbits = [], {}, []
    for method in (Shooting(), Collocation()):
        try:
            find_orbit(model, _at_point(model, params), method=method)  # compiles: warm-up
            o = find_orbit(model, _at_point(model, params), method=method)  # timed warm
        except NumericalError as exc:
            rows.append((method.name, "not found", str(exc), "", "", ""))
            continue
        orbits.append(o)
        rows.append(_orbit_row(o))
        numbers[f"{o.method}: x(0)"] = o.state0.tolist()
        numbers[f"{o.method}: |multiplier| max"] = float(abs(o.multipliers[0]))
        numbers[f"{o.method}: Liouville error"] = o.liouville_error
    body = (
        "<p>The T-periodic orbit, stable or not, found directly (no phase condition: the forcing "
        "fixes it) by single shooting on the event-split RK4 map (256 steps per period) and by "
        "Gauss-Legendre collocation (degree 4, 60 intervals, mesh split at the contact/separation "
        "instants). Multipliers from the exact monodromy; the Liouville error is "
        "|det M - exp(&int; tr J dt)|. Times are of a second, warm run (the first compiles).</p>"
        + _table(
            rows,
            ["method", "x(0)", "Floquet multipliers", "stability", "Liouville error", "time (s)"],
        )
    )
    if orbits:
        sim = attractor_simulation(model, orbits[-1])
        plots.save(plots.orbit_phase_plot(orbits[-1], sim), out / "orbit_phase.png")
        plots.save(plots.multipliers_plot(orbits[-1]), out / "multipliers.png")
        body += _figure(
            "orbit_phase.png",
            "The period-1 orbit (dashed if unstable) over the simulated attractor",
        ) + _figure("multipliers.png", "Floquet multipliers against the unit circle")
    return Section("Periodic orbit and Floquet stability", body, numbers)


def sweep_section(model, params, out) -> Section:
    """The bifurcation diagram over the report's parameter, with the largest Lyapunov exponent.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section.
    """
    from gearctl import plots
    from gearctl.sweeps import sweep
    from gearctl.sweeps.phase_portraits import portraits

    setup = report_setup(model, params)
    if setup.param is None:
        return Section("Bifurcation diagram", "<p>The model has no parameter to sweep.</p>", {})
    name = setup.param
    values = np.linspace(min(setup.values), max(setup.values), 121)
    res = sweep(model, name, values, params, start="fresh", transient=200, periods=64)
    plots.save(plots.bifurcation_plot(res), out / "sweep_bifurcation.png")
    plots.save(plots.sweep_curve_plot(res, "lyapunov"), out / "sweep_lyapunov.png")
    sims = portraits(model, res, [float(np.median(values))])
    if sims:
        plots.save(plots.phase_portrait_plot(sims[0]), out / "sweep_portrait.png")
    kinds = {
        k: sum(q.kind == k for q in res.points)
        for k in ("periodic", "long-period", "quasi-periodic", "chaotic")
    }
    numbers = {
        "values": len(values),
        **{f"{k} values": v for k, v in kinds.items()},
        "largest exponent": max(q.lyapunov for q in res.points),
        "sweep time (s)": res.elapsed_s,
    }
    rows = [(f"{a:.4g} - {b:.4g}", f"{la} -> {lb}") for a, b, la, lb in res.transitions()]
    o = res.options
    body = (
        f"<p>{html.escape(name)} from {values[0]:.4g} to {values[-1]:.4g}, {len(values)} values, "
        f"each from the zero state: {o['transient']} transient + {o['periods']} kept periods, "
        f"{o['steps_per_period']} event-split RK4 steps per period (<code>gearctl sweep "
        f"{html.escape(model.name)} --param {html.escape(name)} --start fresh</code>). Period "
        "detection up to 32 at relative tolerance 1e-6; chaos when the largest Lyapunov exponent "
        "exceeds 0.002.</p>"
        + (
            "<p>The model is linear: a positive exponent here is no chaos but a response that "
            "grows without bound, a parametric instability zone of the stability chart below.</p>"
            if _is_linear(model)
            else ""
        )
        + _numbers(numbers)
        + _table(rows, [f"{name} bracket", "change of response"])
        + _figure("sweep_bifurcation.png", f"Stroboscopic DTE samples against {name}")
        + _figure(
            "sweep_lyapunov.png", f"Largest Lyapunov exponent against {name} (above zero: chaos)"
        )
        + (
            _figure("sweep_portrait.png", "The attractor at the middle of the range")
            if sims
            else ""
        )
    )
    return Section("Bifurcation diagram", body, numbers)


def _chart(model, p, x_ref, params, out):
    """The pgf stability chart of a one-DOF linear model, or None without natural axes."""
    from gearctl import linear, plots

    axes = linear.default_axes(model) if len(model.states) == 2 else None
    if not axes:
        return None
    freq, fluct = axes
    A = linear.fourier_form(model, p[None, :], x_ref, forcing=False)[1][0, 0]
    omega_n = float(np.sqrt(abs(np.linalg.det(A.real))))  # natural frequency of the mean system
    scale = p[model.parameter_names.index(freq)] * model.excitation_period(p) / (2 * np.pi)
    values = np.linspace(0.2, 2.6, 121) * omega_n * scale
    values2 = np.linspace(0, max(1.0, 3 * p[model.parameter_names.index(fluct)]), 101)
    chart = linear.stability_chart(model, freq, values, fluct, values2, params)
    plots.save(plots.stability_chart_plot(chart), out / "stability.png")
    return chart


def linear_section(model, params, out) -> Section | None:
    """Linear models only: the PGF steady state against RK4, and the stability chart.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section (None: not a linear model, skipped).
    """
    from gearctl import linear, plots
    from gearctl.errors import InputError
    from gearctl.simulation import simulate

    p = model.parameter_values(params)
    try:
        x_ref = linear.linear_state(model, p)
    except InputError:
        return None
    ss = linear.steady_state(model, params)
    sim = simulate(model, params, transient=300, periods=1)
    plots.save(plots.steady_state_plot(ss, sim), out / "steady_state.png")
    numbers = {
        "harmonics": ss.harmonics,
        "DTE min": ss.y_range[0],
        "DTE max": ss.y_range[1],
        "max |x(0) PGF - x(300 T) RK4|": float(np.abs(sim.poincare[:, -1] - ss.state0).max()),
        "truncation tail": ss.tail,
    }
    body = (
        "<p>Periodic steady state by the periodic Green's function (truncated Fourier series, "
        f"{ss.harmonics} harmonics) against 300 periods of RK4 from the zero state.</p>"
        + _table([(k, f"{v:.6g}") for k, v in numbers.items()], ["quantity", "value"])
        + _figure(
            "steady_state.png",
            "PGF steady state, RK4 after 300 periods (dashed), and the DTE harmonics",
        )
    )
    chart = _chart(model, p, x_ref, params, out)
    if chart is not None:
        numbers["unstable fraction of the chart"] = float(chart.unstable.mean())
        numbers["chart time (s)"] = chart.elapsed_s
        body += (
            f"<p>Stability chart over {chart.param} x {chart.param2} ({chart.method}, "
            f"{chart.elapsed_s:.2f} s): borders of kind T (multiplier +1) and 2T (multiplier -1) "
            "from the real eigenvalues of the system matrix.</p>"
            + _figure("stability.png", "Stability chart: unstable regions shaded")
        )
    return Section("Linear periodic analysis", body, numbers)


def geometry_section(model, params, out) -> Section | None:
    """Models given by a ``[geometry]`` table only: the pair, its mesh stiffness and the scales.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section (None: no geometry, skipped).
    """
    if "geometry" not in model.meta:
        return None
    from gearctl import plots
    from gearctl.model import waveforms

    g = model.meta["geometry"]
    st, sc = g["stiffness"], g["scales"]
    numbers = {
        "contact ratio": st["contact_ratio"],
        "overlap ratio": st["overlap_ratio"],
        "c' (N/(mm um))": st["c_prime"],
        "c_gamma_alpha (N/(mm um))": st["c_gamma_alpha"],
        "k_mean (N/m)": st["k_mean"],
        "k_min (N/m)": st["k_min"],
        "k_max (N/m)": st["k_max"],
        **{f"{k} (scale)": v for k, v in sc.items()},
    }
    coef = np.asarray(st["k_fourier"])
    theta = np.linspace(0, 4 * np.pi, 801)
    k = 1 + waveforms.fourier(theta, coef[:, 0], coef[:, 1])
    title = f"{st['method']} mesh stiffness over its mean ({len(coef)} harmonics)"
    plots.save(plots.waveform_plot(theta, k, title, "k / k_mean"), out / "geometry_stiffness.png")
    body = (
        "<p>The pair is given by geometry; gearctl computed its mesh stiffness "
        f"({html.escape(st['method'])}) and the nondimensional scales (time 1/omega_n, length "
        "the backlash).</p>"
        + _table([(k, f"{v:.6g}") for k, v in numbers.items()], ["quantity", "value"])
        + _figure(
            "geometry_stiffness.png",
            "The model's unit-mean mesh stiffness k_mesh over two mesh periods",
        )
    )
    return Section("Mesh stiffness from geometry", body, numbers)


def control_section(model, params, out) -> Section:
    """The period-1 orbit stabilised by a dlqr design on the linearised period map.

    An orbit that is stable already is said to be so; the section then shows what the
    controller does to it (a faster return), not a stabilisation.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section.
    """
    from gearctl import plots
    from gearctl.errors import GearctlError
    from gearctl.feedback import stabilise
    from gearctl.orbits.floquet import format_multipliers

    title = "Feedback control"
    if len(model.inputs) != 1:
        return Section(title, "<p>The model has no single input to actuate.</p>", {})
    try:
        res = stabilise(
            model, _at_point(model, params), "dlqr", periods=40, capture=False, robustness=False
        )
    except GearctlError as exc:
        return Section(title, f"<p>No controller designed: {html.escape(str(exc))}</p>", {})
    plots.save(plots.control_before_after_plot(res), out / "control_before_after.png")
    plots.save(plots.control_signal_plot(res), out / "control_signal.png")
    numbers = {
        "open-loop multipliers": format_multipliers(res.open_loop_multipliers, 5, 2),
        "closed-loop multipliers (nonlinear loop)": format_multipliers(
            res.closed_loop_multipliers, 5, 2
        ),
        "open-loop stable": bool(res.target.floquet.stable),
        "stabilised": res.stabilized,
        "final distance": res.final_distance,
        "u RMS": res.control_rms,
        "u peak": res.control_max,
        "time (s)": res.elapsed_s,
    }
    if res.target.floquet.stable:
        lead = (
            "<p>The period-1 orbit is already stable (largest open-loop multiplier "
            f"{abs(res.open_loop_multipliers).max():.4g}), so no controller is needed to keep "
            "it. A controller can only make the return to it faster (largest closed-loop "
            f"multiplier {abs(res.closed_loop_multipliers).max():.4g}); shown here with a "
            "correction force "
        )
    else:
        lead = (
            f"<p>The period-1 orbit ({res.target.floquet.stability}) stabilised by a correction "
            "force "
        )
    body = (
        lead
        + "held over each period, u_k = -K (x(kT) - x*(0)), K from <code>control.dlqr</code> (Q = I, "
        "R = 1) on the period map linearised with its input, (Phi, Gamma); the run starts 2 % off "
        f"the orbit (<code>gearctl control {html.escape(model.name)} --method dlqr</code>; other "
        "designs: place, ogy, periodic-lqr, pyragas, and the laws of Wang et al. 2017).</p>"
        + _numbers(
            {
                k: v
                for k, v in numbers.items()
                if k != "stabilised" or not res.target.floquet.stable
            },
            ".4g",
        )
        + _figure(
            "control_before_after.png",
            "Before: the uncontrolled attractor. After: the controlled run's "
            "stroboscopic samples converging to the target orbit",
        )
        + _figure("control_signal.png", "The held control force")
    )
    return Section(title, body, numbers)


def _complexes(values) -> str:
    """Complex numbers (multipliers) as ``re+imi, ...`` for the tables."""
    return ", ".join(f"{m.real:.5f}{m.imag:+.5f}i" for m in values)


_STUDY = {}
"""The last report study by :func:`_report_study`'s key: the continuation and basins sections
of one report share its period-1 branch."""


def _report_study(model, params, setup):
    """The report's period-1 branch (shooting at 128 steps, at most :data:`CONTINUATION_POINTS`
    points, over ``setup.continuation``), computed once for the sections that read it.

    Raises
    ------
    NumericalError
        When there is no branch (not remembered).
    """
    from gearctl.bifurcation.diagram import study
    from gearctl.bifurcation.options import ContinuationOptions
    from gearctl.orbits import Shooting
    from gearctl.sweeps.schedule import model_digest

    key = (
        model_digest(model),
        repr(sorted((params or {}).items())),
        setup.param,
        tuple(setup.continuation),
        CONTINUATION_POINTS,
    )
    if key not in _STUDY:
        st = study(
            model,
            setup.param,
            tuple(setup.continuation),
            params,
            method=Shooting(steps_per_period=128),
            options=ContinuationOptions(max_points=CONTINUATION_POINTS),
        )
        _STUDY.clear()
        _STUDY[key] = st
    return _STUDY[key]


def continuation_section(model, params, out) -> Section:
    """The period-1 branch in the report's parameter by continuation, with its folds and period doublings.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section or None
        The section.
    """
    from gearctl import plots
    from gearctl.errors import NumericalError

    setup = report_setup(model, params)
    if setup.param is None:
        return Section("Continuation", "<p>The model has no parameter to continue in.</p>", {})
    name, (start, stop) = setup.param, setup.continuation
    try:
        st = _report_study(model, params, setup)
    except NumericalError as exc:
        return Section("Continuation", f"<p>No branch: {html.escape(str(exc))}</p>", {})
    br, cut = _bounded(st.branch)
    branches = [br] + list(st.branches[1:])
    plots.save(plots.branch_plot(branches), out / "continuation_branch.png")
    plots.save(plots.branch_multipliers_plot(br), out / "continuation_multipliers.png")
    rows = [
        (
            s.type,
            f"{s.value:.8f}",
            f"{s.y_max:.5g}",
            f"{s.precision:.1e}",
            _complexes(s.multipliers),
        )
        for s in br.special_points
    ]
    numbers = {f"{s.type} {i + 1} ({name})": s.value for i, s in enumerate(br.special_points)}
    numbers.update({"points": len(st.branch.points), "continuation time (s)": st.branch.elapsed_s})
    declared = (
        "the model's declared range"
        if "continuation" in (model.meta.get("report") or {})
        else "the report's range"
    )
    ran_off = (
        f" The branch climbs without bound near {html.escape(name)} = {cut:.5g} (DTE above "
        f"{RESPONSE_BOUND:g} times the starting orbit's): it is shown up to there."
        if cut is not None
        else ""
    )
    body = (
        "<p>Pseudo-arclength continuation of the period-1 orbit (shooting, 128 event-split RK4 "
        f"steps per period{', exact backlash' if has_dead_zone(model) else ''}) from "
        f"{html.escape(name)} = {start:g} to {stop:g} ({declared}): "
        f"{len(st.branch.points)} points in {st.branch.elapsed_s:.2f} s, end: "
        f"{html.escape(st.branch.end_reason)}.{ran_off} "
        f"Folds (LP, multiplier +1) and period doublings (PD, -1) located to 1e-10 in {name}.</p>"
        + _table(rows, ["type", name, "DTE max", "precision", "multipliers"])
        + _figure(
            "continuation_branch.png",
            "The branch: solid where stable, dashed where unstable; "
            "thick: DTE at t = kT, thin: DTE maximum",
        )
        + _figure("continuation_multipliers.png", "Floquet multipliers along the branch")
    )
    return Section("Continuation", body, numbers)


CONTINUATION_POINTS = 400
"""Most points of the report's continuation (a bound on its time)."""

REPORT_HARMONICS = 16
"""Harmonics of the report's harmonic-balance frequency response (modest: the report stays quick;
``gearctl harmonic --harmonics H`` goes further)."""


def harmonic_section(model, params, out) -> Section:
    """The period-1 frequency response by harmonic balance over the report's continuation range.

    Multi-harmonic balance with AFT (Cameron & Griffin 1989; Kahraman & Singh 1990), continued
    over the same range as :func:`continuation_section` with :data:`REPORT_HARMONICS`
    harmonics, drawn over the shooting branch, with its special points against shooting's,
    the time-domain residual, the harmonic amplitudes and Hill's multipliers against the
    engine's monodromy.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section
        The section.
    """
    from gearctl import plots
    from gearctl.bifurcation.harmonic import harmonic_response
    from gearctl.bifurcation.options import ContinuationOptions
    from gearctl.errors import NumericalError

    title = "Harmonic balance"
    setup = report_setup(model, params)
    if setup.param is None:
        return Section(title, "<p>The model has no parameter to continue in.</p>", {})
    name, (start, stop) = setup.param, setup.continuation
    opts = ContinuationOptions(max_points=CONTINUATION_POINTS)
    try:
        hb = harmonic_response(
            model,
            name,
            (start, stop),
            params,
            harmonics=REPORT_HARMONICS,
            options=opts,
            compare=True,
        )
    except NumericalError as exc:
        return Section(title, f"<p>No branch: {html.escape(str(exc))}</p>", {})
    plots.save(plots.harmonic_response_plot(hb), out / "harmonic_response.png")
    plots.save(plots.harmonic_amplitudes_plot(hb), out / "harmonic_amplitudes.png")
    br, sh = hb.branch, hb.shooting
    rows = []
    for s in br.special_points:
        same = [t.value for t in sh.special_points if t.type == s.type]
        near = min(same, key=lambda v: abs(v - s.value)) if same else None
        rows.append(
            (
                s.type,
                f"{s.value:.8f}",
                f"{near:.8f}" if near is not None else "-",
                f"{abs(s.value - near):.1e}" if near is not None else "-",
                f"{s.y_max:.5g}",
            )
        )
    numbers = {f"{s.type} {i + 1} ({name})": s.value for i, s in enumerate(br.special_points)}
    numbers.update(
        {
            "harmonics": REPORT_HARMONICS,
            "points": len(br.points),
            "max time-domain residual": float(np.max(hb.residual)),
            "max Hill-monodromy disagreement": float(np.max(hb.disagreement)),
            "harmonic balance time (s)": hb.elapsed_s,
            "shooting time (s)": sh.elapsed_s,
        }
    )
    body = (
        "<p>Multi-harmonic balance (Kahraman &amp; Singh 1990; Blankenship &amp; Kahraman 1995) "
        f"with {REPORT_HARMONICS} harmonics, the residual by alternating frequency-time on the "
        "model's compiled field (Cameron &amp; Griffin 1989), continued from "
        f"{html.escape(name)} = {start:g} to {stop:g}: {len(br.points)} points in "
        f"{hb.elapsed_s:.2f} s (shooting: {len(sh.points)} points in {sh.elapsed_s:.2f} s), end: "
        f"{html.escape(br.end_reason)}. Stability by Hill's method; the engine's monodromy of "
        f"the reconstructed orbit differs from it by at most {np.max(hb.disagreement):.1e}; the "
        f"relative time-domain residual is at most {np.max(hb.residual):.1e}.</p>"
        + _table(rows, ["type", f"{name} (HB)", f"{name} (shooting)", "difference", "DTE max"])
        + _figure(
            "harmonic_response.png",
            "The frequency response by harmonic balance over the shooting branch: solid where "
            "stable, dashed where unstable",
        )
        + _figure("harmonic_amplitudes.png", "Amplitudes of the DTE's harmonics along the branch")
    )
    return Section(title, body, numbers)


BASIN_GRID = (41, 31)
"""Cells of the report's basin grid over the first two states (kept modest: the report stays quick)."""


def _coexisting(branch):
    """The parameter value midway between the first two consecutive folds of the branch where
    two stable orbits of it coexist (:meth:`~gearctl.bifurcation.Branch.stable_at`); None
    when there is none."""
    folds = sorted(s.value for s in branch.special_points if s.type == "LP")
    for lo, hi in zip(folds[:-1], folds[1:]):
        mid = 0.5 * (lo + hi)
        if len(branch.stable_at(mid)) >= 2:
            return mid
    return None


def basins_section(model, params, out) -> Section:
    """Basins of attraction at a point where two period-1 responses coexist.

    The report's period-1 branch (as in :func:`continuation_section`) is searched for two folds
    with two stable orbits between them; midway, :func:`gearctl.basins` labels a
    :data:`BASIN_GRID` grid of initial states of the first two states (three times the range
    the response from rest visits, :func:`_basin_axis`) by the attractor each settles on
    (Nusse & Yorke 1998).

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : Path
        The folder of the figures.

    Returns
    -------
    Section
        The section.
    """
    import os

    from gearctl import plots
    from gearctl.errors import NumericalError
    from gearctl.global_dynamics import basins

    title = "Basins of attraction"
    setup = report_setup(model, params)
    if setup.param is None or len(model.states) < 2:
        return Section(title, "<p>The model has no parameter to continue in.</p>", {})
    name, (start, stop) = setup.param, setup.continuation
    try:
        br = _report_study(model, params, setup).branch
    except NumericalError as exc:
        return Section(title, f"<p>No branch: {html.escape(str(exc))}</p>", {})
    value = _coexisting(br)
    if value is None:
        return Section(
            title,
            f"<p>No two stable period-1 responses coexist on the branch in {html.escape(name)} "
            f"from {start:g} to {stop:g} (no pair of folds with two stable orbits between them)."
            "</p>",
            {},
        )
    at = {**(params or {}), name: value}
    states = model.state_names[:2]
    res = basins(
        model,
        at,
        grid=[(s, _basin_axis(model, at, s, n)) for s, n in zip(states, BASIN_GRID)],
        workers=os.cpu_count() or 1,
    )
    plots.save(plots.basins_plot(res), out / "basins.png")
    rows = [
        (
            a.label,
            a.kind,
            a.period if a.period is not None else "-",
            ", ".join(f"{v:.6g}" for v in a.state0),
            "-" if a.multipliers is None else _complexes(a.multipliers),
            f"{a.fraction:.3f}",
        )
        for a in res.attractors
    ]
    numbers = {
        f"{name} of the basins": value,
        "attractors": len(res.attractors),
        **{f"fraction {a.label}": float(a.fraction) for a in res.attractors},
        "basins time (s)": res.elapsed_s,
    }
    (n1, v1), (n2, v2) = res.grid
    body = (
        f"<p>Between the folds of the period-1 branch two stable responses coexist; at "
        f"{html.escape(name)} = {value:.6g} (midway between the folds) every initial state of a "
        f"{v1.size} x {v2.size} grid over {html.escape(n1)} in [{v1[0]:.3g}, {v1[-1]:.3g}] and "
        f"{html.escape(n2)} in [{v2[0]:.3g}, {v2[-1]:.3g}] (phase 0) was integrated until it "
        f"settled, and labelled by its attractor (periodic ones refined by shooting), in "
        f"{res.elapsed_s:.2f} s (<code>gearctl basins</code>; Nusse &amp; Yorke 1998).</p>"
        + _table(
            rows, ["attractor", "kind", "period", "state at phase 0", "multipliers", "fraction"]
        )
        + _figure(
            "basins.png",
            "Basins of attraction: one colour per attractor, its Poincaré points marked",
        )
    )
    return Section(title, body, numbers)


def _basin_axis(model, params, state, count):
    """Values of ``state`` for the report's basin grid: the range the response from rest visits
    at ``params`` (200 periods, then 8 kept), three times as wide about its middle."""
    from gearctl.simulation import simulate

    x = simulate(model, params, transient=200, periods=8).x[model.state_names.index(state)]
    mid, half = 0.5 * (x.max() + x.min()), 0.5 * np.ptp(x)
    half = half if half > 0 else max(abs(mid), 1.0)
    return np.linspace(mid - 3 * half, mid + 3 * half, count)


RESPONSE_BOUND = 10.0
"""A branch whose DTE grows past this many times the starting orbit's is shown only up to there."""


def _bounded(branch):
    """A branch that ran to :data:`CONTINUATION_POINTS` cut before its first point whose DTE
    exceeds :data:`RESPONSE_BOUND` times the starting orbit's, and the parameter value there
    (None: not cut; a branch that ended otherwise is kept whole)."""
    import dataclasses

    pts = branch.points
    if branch.end_reason != "maximum number of points":
        return branch, None
    scale = max(abs(pts[0].y_max), abs(pts[0].y_min), 1e-300)
    over = [
        i for i, q in enumerate(pts) if max(abs(q.y_max), abs(q.y_min)) > RESPONSE_BOUND * scale
    ]
    if not over or over[0] < 2:
        return branch, None
    k = over[0]
    return dataclasses.replace(
        branch,
        points=pts[:k],
        special_points=[q for q in branch.special_points if q.index < k],
    ), float(pts[k].value)


SECTIONS = [
    model_section,
    equations_section,
    simulation_section,
    orbit_section,
    sweep_section,
    linear_section,
    geometry_section,
    control_section,
    continuation_section,
    harmonic_section,
    basins_section,
]
"""The sections of the report, in order; each ``section(model, params, out)``."""

_STYLE = """body{font-family:sans-serif;max-width:960px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:3px 8px;font-size:90%}
figure{margin:1em 0}img{max-width:100%}.eq{margin:.6em 0;font-size:110%}figcaption{font-size:85%;color:#555}code{background:#f4f4f4}"""


def write_report(model, params, out, progress=None) -> Path:
    """Run every section and write ``out/index.html`` and ``out/report.json``.

    Parameters
    ----------
    model : Model
        The model.
    params : dict
        Parameter values overriding the model's defaults.
    out : str or Path
        The folder to write (created if needed).
    progress : callable, optional
        ``progress(done, total)`` after each section (``total`` = ``len(SECTIONS)``); the
        command line passes a :class:`gearctl.progress.ProgressBar`.

    Returns
    -------
    Path
        The path of ``index.html``.
    """
    from gearctl import __version__

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sections = []
    if progress is not None:
        progress(0, len(SECTIONS))
    for i, section in enumerate(SECTIONS):
        result = section(model, params, out)
        if result is not None:
            sections.append(result)
        if progress is not None:
            progress(i + 1, len(SECTIONS))
    parts = [f"<h2>{html.escape(s.title)}</h2>{s.body}" for s in sections]
    page = (
        f"<!doctype html><html><head><meta charset='utf-8'><title>gearctl report: {model.name}"
        f"</title><style>{_STYLE}</style></head><body><h1>gearctl report: "
        f"{html.escape(model.name)}</h1><p>gearctl {__version__}</p>{''.join(parts)}</body></html>"
    )
    path = out / "index.html"
    path.write_text(page, encoding="utf-8")
    values = model.parameter_dict(model.parameter_values(params))
    numbers = ReportNumbers(model.name, values, {s.title: s.numbers for s in sections})
    numbers.save(out / "report.json", model)
    return path
