"""The argument parser of ``gearctl``: the commands, their options, and the argument types.

The types are argparse ``type=`` callables, so argparse reports a malformed value as
``error: argument --values: expected START:STOP:COUNT ...`` and ``--help`` shows the
format. Nothing here imports the numerical stack: ``gearctl --version`` stays light.

Two range forms, one parse function each, used by every option that takes them:

* :func:`sampled_values` -- ``START:STOP:COUNT`` (COUNT values, both ends included, as
  ``numpy.linspace``) or ``V1,V2,...``, wherever a list of values is sampled (``sweep
  --values``, ``sweep --poincare-at``, ``stability --values/--values2``, ``continue --values2``);
* :func:`interval` -- ``START:STOP`` wherever an interval is followed from START (``continue
  --values``).
"""

import argparse
import math
import re

from gearctl import __version__, limits

_NEGATIVE = re.compile(r"^-\.?\d")
"""An argument that starts like a negative number (``-1:2``, ``-0.5,0``, ``-1e-3``) is a value,
never an option: gearctl has no option that starts with a digit."""


class UsageError(Exception):
    """Bad command-line usage (exit status 2)."""


class Parser(argparse.ArgumentParser):
    """An argument parser that raises :class:`UsageError` instead of exiting, keeps the line
    breaks of its description and epilog, and takes ``--values -1:2`` (a value starting with
    ``-`` and a digit) as well as ``--values=-1:2``."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)
        # argparse takes only "-1" or "-1.5" for a negative number; a range or a list that
        # starts with one would be read as an unknown option
        self._negative_number_matcher = _NEGATIVE

    def error(self, message):
        raise UsageError(message)


# -- argument types -----------------------------------------------------------------------------
def assignment(text):
    """``NAME=VALUE`` as ``(name, value)`` strings (the value is checked by the model)."""
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name.strip(), value.strip()


def number(text):
    """A finite float (``nan`` and ``inf`` are refused: no option means them)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def teeth(text):
    """A number of teeth: a whole number, as a float (what :class:`GearPair` takes)."""
    v = number(text)
    if not v.is_integer():
        raise argparse.ArgumentTypeError(f"teeth must be a whole number, got {text!r}")
    return v


def floats(text):
    """Comma-separated finite numbers as a list of floats."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers, got {text!r}"
        ) from None
    if not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return values


def diameters(text):
    """One or two comma-separated numbers, as two (pinion, gear)."""
    values = floats(text)
    if len(values) not in (1, 2):
        raise argparse.ArgumentTypeError("give one diameter or two (pinion,gear), in mm")
    return (values * 2)[:2]


SAMPLED = "START:STOP:COUNT"
"""The sampled form: COUNT values from START to STOP, both ends included."""

INTERVAL = "START:STOP"
"""The followed form: an interval, followed from START towards STOP."""


def sampled_values(text):
    """``START:STOP:COUNT`` (COUNT values, both ends included, as ``numpy.linspace``), or
    ``V1,V2,...`` (or one value): the values an option samples."""
    if ":" not in text:
        return floats(text)
    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        lo, hi, count = number(parts[0]), number(parts[1]), int(parts[2])
    except (ValueError, argparse.ArgumentTypeError):
        hint = (
            "; START:STOP is an interval, which only 'continue --values' follows"
            if len(parts) == 2
            else ""
        )
        raise argparse.ArgumentTypeError(
            f"expected {SAMPLED} (e.g. 0.5:2.5:201) or V1,V2,..., got {text!r}{hint}"
        ) from None
    if count < 1:
        raise argparse.ArgumentTypeError(f"COUNT must be at least 1, got {count}")
    if count > limits.limit("sweep_values"):  # refused before the list is built
        raise argparse.ArgumentTypeError(limits.message("sweep_values", "COUNT", count))
    return _linspace(lo, hi, count)


def _linspace(lo, hi, count):
    """COUNT values from ``lo`` to ``hi``, both included, as ``numpy.linspace``."""
    if count == 1:
        return [lo]
    step = (hi - lo) / (count - 1)  # as numpy.linspace: start + i * step, the end exact
    return [lo + i * step for i in range(count - 1)] + [hi]


sweep_values = sampled_values
"""The 0.2 name of :func:`sampled_values`, kept for scripts."""


GRID = "NAME=START:STOP:COUNT"
"""The form of one axis of a grid of initial states: a state and its sampled values."""


def grid_axis(text):
    """``NAME=START:STOP:COUNT`` as ``(name, values)``: a state and COUNT >= 2 values from START
    to STOP, both ends included (as ``numpy.linspace``); the command checks the name against
    the model."""
    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    try:
        if not sep or not name.strip() or len(parts) != 3:
            raise ValueError
        lo, hi, count = number(parts[0]), number(parts[1]), int(parts[2])
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(
            f"expected {GRID} (e.g. x=-3:3:61), got {text!r}"
        ) from None
    if count < 2:
        raise argparse.ArgumentTypeError(
            f"COUNT must be at least 2 (a grid axis needs two values), got {count} in {text!r}"
        )
    if lo == hi:
        raise argparse.ArgumentTypeError(f"START and STOP must differ, got {text!r}")
    if count > limits.limit("basin_cells"):  # refused before the list is built
        raise argparse.ArgumentTypeError(limits.message("basin_cells", "COUNT", count))
    return name.strip(), _linspace(lo, hi, count)


def interval(text):
    """``START:STOP`` as two different floats: the interval an option follows from START."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        lo, hi = number(parts[0]), number(parts[1])
    except (ValueError, argparse.ArgumentTypeError):
        hint = "; continuation follows the branch, it takes no COUNT" if len(parts) == 3 else ""
        raise argparse.ArgumentTypeError(
            f"expected {INTERVAL} (e.g. 2.5:0.5), got {text!r}{hint}"
        ) from None
    if lo == hi:
        raise argparse.ArgumentTypeError(f"START and STOP must differ, got {text!r}")
    return lo, hi


def noise(text):
    """``NAME=SIGMA,BOUND`` as ``(name, (sigma, bound))``."""
    name, sep, spec = text.partition("=")
    try:
        values = floats(spec) if sep else []
    except argparse.ArgumentTypeError:
        values = []
    if len(values) != 2 or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=SIGMA,BOUND, got {text!r}")
    return name.strip(), tuple(values)


def count(text):
    """A whole number >= 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 0, got {text!r}")
    return v


def positive_count(text):
    """A whole number >= 1."""
    v = count(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return v


def tolerance(text):
    """A positive finite number (a tolerance)."""
    v = number(text)
    if v <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


# -- the commands ---------------------------------------------------------------------------------
_SAMPLED_HELP = (
    "START:STOP:COUNT (COUNT values, both ends included) or V1,V2,...; a negative START: "
    "--values -1:2:31 or --values=-1:2:31"
)

RANGES = """\
ranges (one syntax in every command):
  START:STOP:COUNT  COUNT values from START to STOP, both ends included (numpy.linspace), where
                    a list of values is sampled: sweep --values and --poincare-at, map and
                    stability --values and --values2, continue --values2. A list V1,V2,... or
                    one value works there too: --values 0.5:2.5:201, --values 1.2,1.45,1.8;
                    a state's values in basins --grid NAME=START:STOP:COUNT (COUNT >= 2)
  START:STOP        an interval, followed from START until the branch leaves it: continue
                    --values 2.5:0.5, harmonic --values 2.5:0.5 (STOP below START continues
                    downwards)
  A negative START or first value is a value, not an option: --values -1:2:31 and
  --values=-1:2:31 are the same, as are --x0 -0.5,0 and --x0=-0.5,0."""

EPILOG = (
    """\
examples (built-in models; 'gearctl models' lists them, 'gearctl COMMAND --help' explains each):
  gearctl simulate wang2017 --set Omega=1.2 --x0 -0.5,0
  gearctl sweep wang2017 --param Omega --values 0.5:2.5:201 --out sweep1
  gearctl map wang2017 --param Omega --values 0.5:2.5:41 --param2 Fm --values2 0.02:0.2:21 \\
          --curves --out map1
  gearctl basins wang2017 --set Omega=0.7 --set eps=0.2 --set Fm=0.1 --set Fah=0.1 \\
          --set zeta=0.05 --grid x=-3:3:61 --grid v=-3:3:41 --out basins1
  gearctl orbit wang2017 --set Omega=1.45 --multiple 2
  gearctl orbit wang2017 --set Omega=0.7 --set eps=0.2 --set Fm=0.1 --set Fah=0.1 \\
          --set zeta=0.05 --guess 1.2,0.2        # the saddle between two stable orbits
  gearctl continue wang2017 --param Omega --values 2.5:0.5
  gearctl harmonic wang2017 --param Omega --values 2.5:0.5 --harmonics 20
  gearctl orbit wang2017 --set Omega=1.45 --method harmonic --harmonics 20
  gearctl stability zajicek2017 --param Omega --values 0.3:2.5:100 --param2 kappa --values2 0:3:100
  gearctl report wang2017 --out report

"""
    + RANGES
    + """

The commands on a model take --set NAME=VALUE, --json (one JSON object on stdout) and --out
DIR (data as JSON, figures as PNG). Bad input prints one line 'error: ...' and exits 2; a numerical failure exits 1."""
)

DESCRIPTIONS = {
    "models": """\
List the built-in models: for each its description, states and parameters with their
defaults; a model given by gear geometry also shows its computed mesh stiffness and scales.
Each built-in model names the paper it comes from (Wang et al. 2017, Samani et al. 2021,
Zajicek & Dupal 2017).""",
    "simulate": """\
Simulate a model from --x0 for --transient excitation periods (discarded), then --periods
kept ones, and print the RMS and range of the output (the dynamic transmission error, DTE)
and the last Poincare sample x(kT). rk4 is the compiled engine's Runge-Kutta, each step split
exactly at the backlash contacts (--steps per period); cvodes is SUNDIALS' BDF/Adams
integrator through CasADi; scipy is SciPy's solve_ivp, a slow reference (tens of seconds).
--out writes simulation.json, time_series.png, phase_portrait.png and poincare.png.""",
    "report": """\
Run the main analyses of a model and write an HTML page with figures and key numbers into
--out (index.html, report.json): the model and its equations, a simulation, its periodic
orbit by shooting and by collocation with Floquet multipliers, a bifurcation diagram (sweep)
and a continuation over the parameter of the model's [report] table, a controller of the
orbit, for a linear model the periodic steady state and stability chart (Zajicek & Dupal
2017), for a model given by gear geometry its mesh stiffness. The first run of a model
compiles its engine (cached afterwards).""",
    "sweep": """\
Brute-force sweep of one parameter: at each value a transient of --transient periods, then
--periods kept periods whose Poincare samples x(kT) make the bifurcation diagram, with the
RMS of the DTE, the period (up to 32; --period-tol) and the largest Lyapunov exponent from
the tangent carried through the same RK4 steps (kind: periodic, quasi-periodic, chaotic or
long-period). --direction up/down carries the final state into the next value (jumps,
hysteresis); --start fresh starts each value from every --x0. --seed and --noise add Wang et
al. 2017's stochastic perturbations. --out writes sweep.json, a resumable sweep.jsonl,
bifurcation.png, rms.png, lyapunov.png, poincare.png and phase portraits.""",
    "map": """\
Two-parameter map of the response: at every cell of --values (columns, --param) x --values2
(rows, --param2) a transient of --transient periods, then --periods kept periods giving the
period (up to 32; --period-tol), the largest Lyapunov exponent from the tangent carried
through the same RK4 steps, the RMS of the DTE and the kind (periodic, quasi-periodic,
chaotic, long-period). Each row is the one-parameter sweep at that --values2 value, exactly:
--start fresh starts every cell from --x0; --start follow carries the state along each row
up --values, as a slow sweep does. --curves adds the fold (LP) and period-doubling (PD) curves
of the period-1 branch's two-parameter continuation (--curves-at: the --param2 value where it
starts, default the first). --out writes map.json, a resumable map.jsonl, map_period.png and
map_lyapunov.png.""",
    "basins": """\
Basins of attraction over a grid of initial states: every cell of --grid NAME=START:STOP:COUNT
(columns, the first state) x --grid NAME2=START:STOP:COUNT (rows, the second; the other
states at --x0) is integrated on the compiled engine until it settles, at most --transient
periods, each cell stopping as soon as it has. Periodic attractors are recognised by their
stroboscopic samples x(kT) up to the shift of an n-cycle, merged across cells and refined by
shooting into exact orbits with their Floquet multipliers; the cells not periodic by then get
a --periods window of the largest Lyapunov exponent (chaotic, quasi-periodic, long-period);
divergent cells are an attractor too, and cells that settled on nothing are labelled -1
(cell-by-cell basins as in Nusse & Yorke 1998). Prints the attractors with their period,
multipliers and basin fraction; --out writes basins.json, a resumable basins.jsonl,
basins.png and a phase portrait attractor_LABEL.png of each attractor.""",
    "stiffness": """\
Mesh stiffness of a spur or helical gear pair from its geometry: ISO 6336-1:2019 method B
(the single-pair stiffness c' and the mesh stiffness c_gamma_alpha, as a rectangular wave
over the contact ratio) or the potential-energy method (Hertz, bending, shear and axial
compression of each tooth, Yang & Lin 1987 and Tian 2004, with the fillet foundation of
Sainsot, Velex & Duverger 2004, over the mesh cycle). Prints the contact ratios, c',
c_gamma_alpha, the mean stiffness k_mean (N/m) and its Fourier coefficients; --out writes
stiffness.json and stiffness.png.""",
    "derive": """\
Derive the equations of motion of a torsional gear train (a .toml description of bodies,
shafts and meshes) by Lagrange's equations: kinetic energy, shaft and mesh potentials with
the time-varying stiffness, backlash and transmission error, Rayleigh dissipation and
applied torques (Samani et al. 2021 eq. 1 for a pair). A free train's rigid-body rotation
is removed. Prints the equations; --out writes them as a model file every command takes
(e.g. from models/trains/four-dof.toml).""",
    "export": """\
Export a model's equations into --out: C source of rhs(t, x, p) and jac_x with a main, the
serialised CasADi Functions, a self-contained MATLAB/Octave function, LaTeX with the
paper's symbols, or plain text in gearctl's equation language (it reads back as the same
model). Prints the files written.""",
    "stability": """\
Stability chart of a model that is linear in its state, x' = A(t) x + f(t), over two
parameters (--param, e.g. Omega, and --param2, the stiffness fluctuation, e.g. kappa).
pgf (default): the borders of the unstable regions from real eigenvalues of the system
(Hill) matrix of the truncated Fourier series, one eigenvalue problem per column when A is
affine in --param2 (the periodic Green's function approach of Zajicek & Dupal 2017); floquet:
the engine's monodromy at every grid point; hill: Hill's method. Prints the unstable points
and the borders of kind T (multiplier +1) and 2T (multiplier -1); --out writes
stability.json and stability.png.""",
    "steady": """\
Periodic steady state of a model that is linear in its state, x' = A(t) x + f(t), by the
periodic Green's function (Zajicek & Dupal 2017): the Fourier series of x solves the system
(Hill) matrix equation H X = F of the truncated series. Prints x(0), the DTE range, the
first harmonics and the truncation tail; --out writes steady.json and steady_state.png.""",
    "orbit": """\
Find a periodic orbit x(nT) = x(0) of period nT (n = --multiple, T the excitation period),
stable or unstable, by Newton's method on single shooting (the engine's RK4, split at the
contacts), on collocation (Gauss-Legendre, the mesh split at the contact instants) or by
harmonic balance (--harmonics H, AFT; its multipliers by Hill's method, cross-checked
against the engine's monodromy), and its Floquet multipliers from the exact monodromy
matrix M = dx(nT)/dx(0). The forcing fixes
the period, so no phase condition is needed. Newton starts from the closest n-period return
of an attractor simulated from rest, or from the state --guess. When the orbit found closes
already at mT (m a divisor of n), a note on stderr says so and the period-m orbit is
reported with its own multipliers. The time printed is the search's; a first compilation of
the model's engine is done before it and said apart. --out writes orbit.json (monodromy,
sensitivities, the orbit, minimal_multiple), orbit_phase.png and multipliers.png.""",
    "control": """\
Design a controller and verify it on the nonlinear system. Orbit targeting: the target
periodic orbit is linearised with its actuation held over --holds sub-intervals per period
and stabilised by dlqr, pole placement (place), OGY (Ott, Grebogi & Yorke 1990), periodic
LQR or Pyragas's delayed feedback (Pyragas 1992); the laws of Wang et al. 2017 section 4
(linear, nonlinear, periodic-signal, constant-load, phase) act on the chaotic gear pair.
Every run reports the open- and closed-loop multipliers, a controlled run from a perturbed
state and the control effort; --out writes control.json, gains.json, statespace.txt,
before_after.png and control_signal.png.""",
    "harmonic": """\
Frequency response by multi-harmonic balance, the method of Kahraman & Singh 1990 and
Blankenship & Kahraman 1995 for gear pairs with backlash and time-varying stiffness: the
states over the response period n T (--multiple n) as Fourier series of --harmonics H
harmonics, the residual evaluated by alternating frequency-time (AFT, Cameron & Griffin
1989) on the model's compiled right-hand side (the exact dead zone included) with exact
Jacobians, continued in --param by pseudo-arclength through folds, with the folds (LP),
period doublings (PD) and Neimark-Sacker points (NS) located. Stability by Hill's method on
the HB solution and by the engine's monodromy of the reconstructed orbit (the branch's),
with their disagreement; at every point the time-domain residual and the amplitudes of the harmonics. --adaptive
TOL raises H until the time-domain residual is below TOL. --out writes harmonic.json,
branch.json, harmonic_response.png (over the shooting branch and a brute-force sweep),
harmonic_amplitudes.png and multipliers.png.""",
    "continue": """\
Continue a branch of periodic orbits (period n T) in one parameter by pseudo-arclength
continuation (Keller 1977) from START until the parameter leaves [START, STOP], through
folds, with the Floquet multipliers at every point. Folds (LP), period doublings (PD) and
Neimark-Sacker points (NS) are located, not only bracketed. --switch PD follows the
period-doubled branches down the cascade (Feigenbaum ratios); --param2 gives the LP and PD
curves in two parameters. --out writes branch.json (restartable), branch.png over a
brute-force sweep, the multipliers and the curves.""",
}
"""The paragraph that opens each command's ``--help``: what it computes and writes."""


def _json(p):
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _common(p, out_required=False):
    p.add_argument("model", metavar="MODEL", help="built-in model name or model file (.toml)")
    p.add_argument(
        "--set",
        action="append",
        type=assignment,
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter (repeatable)",
    )
    _json(p)
    p.add_argument(
        "--out",
        metavar="DIR",
        required=out_required,
        help="write data (JSON) and figures (PNG) here",
    )


def _add(sub, name, help, module=None):
    p = sub.add_parser(name, help=help, description=DESCRIPTIONS[name])
    p.set_defaults(command=module or name)
    return p


def _simulate(sub):
    p = _add(sub, "simulate", "simulate a model over many excitation periods")
    _common(p)
    p.add_argument(
        "--transient", type=count, default=300, metavar="N", help="periods discarded (default 300)"
    )
    p.add_argument(
        "--periods", type=count, default=100, metavar="N", help="periods kept (default 100)"
    )
    p.add_argument(
        "--x0",
        type=floats,
        metavar="X,V",
        help="initial state at t = 0, one number per state (default zero); a negative first "
        "value: --x0 -1,0 or --x0=-1,0",
    )
    p.add_argument(
        "--method",
        choices=["rk4", "cvodes", "scipy"],
        default="rk4",
        help="integrator (default rk4)",
    )
    p.add_argument(
        "--steps", type=count, default=512, metavar="N", help="rk4 steps per period (default 512)"
    )


def _run_options(
    p,
    per="value",
    transient=(300, "periods discarded per {per}"),
    periods=(100, "periods kept per {per}"),
):
    """--transient, --periods, --steps, --workers, --scheduler: how each value (cell) is run;
    ``transient`` and ``periods`` are ``(default, help)`` of the first two."""
    for option, metavar, (default, text) in (
        ("--transient", "N", transient),
        ("--periods", "M", periods),
    ):
        p.add_argument(
            option,
            type=count,
            default=default,
            metavar=metavar,
            help=text.format(per=per) + f" (default {default})",
        )
    p.add_argument(
        "--steps", type=count, default=144, metavar="N", help="rk4 steps per period (default 144)"
    )
    p.add_argument(
        "--workers",
        type=count,
        default=None,
        metavar="K",
        help="local threads (default: every core)",
    )
    p.add_argument(
        "--scheduler", metavar="ADDR", help="run on a dask.distributed cluster (tcp://HOST:PORT)"
    )


def _resume_options(p, what="sweep"):
    """--resume and --period-tol."""
    p.add_argument(
        "--resume",
        action="store_true",
        help=f"finish an interrupted {what} in --out without recomputing",
    )
    p.add_argument(
        "--period-tol",
        type=number,
        default=1e-6,
        metavar="TOL",
        help="period detection tolerance, relative to the state's size (default 1e-6; ~0.03 with noise)",
    )


def _sweep(sub):
    p = _add(sub, "sweep", "bifurcation diagram / frequency response: sweep a parameter")
    _common(p)
    p.add_argument("--param", required=True, metavar="NAME", help="the parameter to sweep")
    p.add_argument(
        "--values",
        required=True,
        type=sampled_values,
        metavar="START:STOP:COUNT",
        help="the values swept: " + _SAMPLED_HELP,
    )
    p.add_argument(
        "--direction",
        choices=["up", "down", "both"],
        default="up",
        help="up (increasing), down, or both branches (default up)",
    )
    p.add_argument(
        "--start",
        choices=["carry", "fresh"],
        default="carry",
        help="carry the final state into the next value (default), or start each value from x0",
    )
    p.add_argument(
        "--x0",
        action="append",
        type=floats,
        metavar="X,V",
        help="initial state (default zero); repeat for several; a negative first value: --x0 -1,0 "
        "or --x0=-1,0",
    )
    _run_options(p)
    p.add_argument(
        "--seed",
        type=count,
        default=None,
        metavar="S",
        help="turn on the model's [stochastic] perturbations, seeded with S",
    )
    p.add_argument(
        "--noise",
        action="append",
        type=noise,
        default=[],
        metavar="NAME=SIGMA,BOUND",
        help="perturb NAME by a Gaussian truncated at BOUND each period (repeatable; with --seed)",
    )
    _resume_options(p)
    p.add_argument(
        "--poincare-at",
        type=sampled_values,
        metavar="V1,V2,...",
        help="with --out: values for the Poincare maps and phase portraits, V1,V2,... or "
        "START:STOP:COUNT (default: a few spread over --values)",
    )


MAP_EPILOG = """\
a 400 x 400 map on a Dask cluster (the same numbers as locally; finished cells are
checkpointed in DIR/map.jsonl, so the same command with --resume continues after an
interruption):
  dask scheduler                     # on the head node; prints its address tcp://HEAD:8786
  dask worker tcp://HEAD:8786        # on every node, one thread per core
  gearctl map wang2017 --param Omega --values 0.5:2.5:400 --param2 Fm --values2 0.02:0.2:400 \\
      --scheduler tcp://HEAD:8786 --out map400 --resume
cost: wang2017 at the defaults (300 + 100 periods of 144 steps per cell) runs about
CELLS_PER_S cells per second per core (measured on a 41 x 21 map), so 160,000 cells take about
CORE_MIN core-minutes: about CORE_MIN min on one core, CLUSTER_MIN min on 16 cores. --start follow runs one
cell of every row per round (parallel over the 400 rows only)."""


def _map(sub):
    p = _add(sub, "map", "two-parameter map of the period and Lyapunov exponent", module="map_")
    p.epilog = MAP_EPILOG
    _common(p)
    p.add_argument("--param", required=True, metavar="NAME", help="the parameter of the columns")
    p.add_argument(
        "--values",
        required=True,
        type=sampled_values,
        metavar="A:B:N",
        help="its values (at least 2): " + _SAMPLED_HELP,
    )
    p.add_argument("--param2", required=True, metavar="NAME2", help="the parameter of the rows")
    p.add_argument(
        "--values2",
        required=True,
        type=sampled_values,
        metavar="C:D:M",
        help="its values (at least 2): " + _SAMPLED_HELP.replace("--values", "--values2"),
    )
    p.add_argument(
        "--start",
        choices=["fresh", "follow"],
        default="fresh",
        help="start every cell from x0 (default), or follow each row up --values carrying the state",
    )
    p.add_argument(
        "--x0",
        type=floats,
        metavar="X,V",
        help="initial state (default zero); a negative first value: --x0 -1,0 or --x0=-1,0",
    )
    p.add_argument(
        "--curves",
        action="store_true",
        help="overlay the LP and PD curves of the period-1 branch's two-parameter continuation",
    )
    p.add_argument(
        "--curves-at",
        type=number,
        metavar="V2",
        help="with --curves: the --param2 value where the continuation starts (default the first)",
    )
    _run_options(p, per="cell")
    _resume_options(p, what="map")


BASINS_EPILOG = """\
use: which responses of a gear pair with backlash coexist at one operating point (a
no-impact and an impacting period-1 response between two folds, a period-2 beside a chaotic
one), and from which initial states the gearbox runs on each. wang2017 between its two
folds has two stable period-1 responses (the saddle between them: 'gearctl --help', orbit):
  gearctl basins wang2017 --set Omega=0.7 --set eps=0.2 --set Fm=0.1 --set Fah=0.1 \\
      --set zeta=0.05 --grid x=-3:3:61 --grid v=-3:3:41 --out basins1
the JSON 'labels' has one row per value of the second --grid state and one column per value
of the first: an index into 'attractors', -1 for a cell that settled on nothing. Finished
blocks of rows are checkpointed in DIR/basins.jsonl: the same command with --resume continues
an interrupted run; --scheduler tcp://HOST:8786 runs the cells on a dask.distributed cluster
with the same labels."""


def _basins(sub):
    p = _add(sub, "basins", "basins of attraction over a grid of two states: coexisting responses")
    p.epilog = BASINS_EPILOG
    _common(p)
    p.add_argument(
        "--grid",
        required=True,
        action="append",
        type=grid_axis,
        metavar=GRID,
        help="a state and its COUNT >= 2 values, both ends included (e.g. x=-3:3:61); give "
        "exactly two, the columns first, then the rows",
    )
    p.add_argument(
        "--x0",
        type=floats,
        metavar="X,V",
        help="the state of every cell, one number per state, outside the two --grid states "
        "(default zero); a negative first value: --x0 -1,0 or --x0=-1,0",
    )
    _run_options(
        p,
        per="cell",
        transient=(200, "most periods a cell may take to settle on a periodic attractor"),
        periods=(64, "periods of the Lyapunov window of a cell not periodic by then"),
    )
    _resume_options(p, what="basin run")


def _stiffness(sub):
    p = _add(
        sub, "stiffness", "mesh stiffness of a gear pair from its geometry (ISO 6336-1 B or PEM)"
    )
    p.add_argument("--z1", type=teeth, required=True, help="pinion teeth")
    p.add_argument("--z2", type=teeth, required=True, help="gear teeth")
    p.add_argument("--module", type=number, required=True, metavar="M", help="normal module, mm")
    p.add_argument("--face-width", type=number, required=True, metavar="B", help="face width, mm")
    p.add_argument(
        "--pressure-angle",
        type=number,
        default=20.0,
        metavar="A",
        help="normal pressure angle, deg (20)",
    )
    p.add_argument(
        "--helix-angle", type=number, default=0.0, metavar="H", help="helix angle, deg (0: spur)"
    )
    p.add_argument("--x1", type=number, default=0.0, help="pinion profile shift coefficient (0)")
    p.add_argument("--x2", type=number, default=0.0, help="gear profile shift coefficient (0)")
    p.add_argument("--E", type=number, default=206000.0, help="Young's modulus, N/mm^2 (206000)")
    p.add_argument("--nu", type=number, default=0.3, help="Poisson's ratio (0.3)")
    p.add_argument(
        "--method",
        choices=["iso6336", "pem"],
        default="iso6336",
        help="ISO 6336-1 method B (default) or the potential-energy method",
    )
    p.add_argument(
        "--harmonics",
        type=count,
        default=20,
        metavar="S",
        help="Fourier harmonics in k_fourier (20)",
    )
    p.add_argument(
        "--bore",
        type=diameters,
        metavar="D[,D2]",
        help="PEM: bore diameters, mm (default half the root diameters)",
    )
    p.add_argument(
        "--torque",
        type=number,
        metavar="T",
        help="ISO: pinion torque, N m, for the load correction",
    )
    _json(p)
    p.add_argument("--out", metavar="DIR", help="write stiffness.json and stiffness.png here")


def _derive_export(sub):
    p = _add(sub, "derive", "derive a torsional gear train's equations by Lagrange")
    p.add_argument("spec", metavar="SPEC", help="train description file (.toml)")
    _json(p)
    p.add_argument("--out", metavar="DIR", help="write the derived model file here")

    p = _add(sub, "export", "export a model: C, CasADi, MATLAB/Octave, LaTeX or text")
    p.add_argument("model", metavar="MODEL", help="built-in model name or model file (.toml)")
    p.add_argument(
        "--set",
        action="append",
        type=assignment,
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter (repeatable)",
    )
    p.add_argument("--format", required=True, choices=["c", "casadi", "matlab", "latex", "text"])
    p.add_argument("--out", metavar="DIR", required=True, help="folder for the exported files")
    _json(p)


def _linear(sub):
    p = _add(sub, "stability", "stability chart of a linear model: borders and unstable regions")
    _common(p)
    p.add_argument("--param", required=True, metavar="NAME", help="first axis (e.g. Omega)")
    p.add_argument(
        "--values",
        required=True,
        type=sampled_values,
        metavar="START:STOP:COUNT",
        help="its values: " + _SAMPLED_HELP,
    )
    p.add_argument(
        "--param2", required=True, metavar="NAME2", help="second axis, the fluctuation (e.g. kappa)"
    )
    p.add_argument(
        "--values2",
        required=True,
        type=sampled_values,
        metavar="START:STOP:COUNT",
        help="its values: " + _SAMPLED_HELP.replace("--values", "--values2"),
    )
    p.add_argument(
        "--method",
        choices=["pgf", "floquet", "hill"],
        default="pgf",
        help="pgf: borders from the system matrix' real eigenvalues (default); floquet; hill",
    )
    p.add_argument(
        "--harmonics", type=count, default=20, metavar="N", help="harmonics -N..N (default 20)"
    )
    p.add_argument(
        "--steps",
        type=count,
        default=256,
        metavar="N",
        help="RK4 steps per period, floquet (default 256)",
    )

    p = _add(sub, "steady", "periodic steady state of a linear model (periodic Green's function)")
    _common(p)
    p.add_argument(
        "--harmonics",
        type=count,
        default=None,
        metavar="N",
        help="harmonics -N..N (default: twice the bandwidth of the coefficients, at least 20)",
    )


def _orbit_control(sub):
    p = _add(
        sub,
        "orbit",
        "periodic orbit (stable or not) by shooting or collocation, Floquet multipliers",
    )
    _common(p)
    p.add_argument(
        "--multiple",
        type=count,
        default=1,
        metavar="N",
        help="orbit of period N x T (default 1); an orbit that closes at a divisor of N is "
        "reported with its minimal period",
    )
    p.add_argument(
        "--method",
        choices=["shooting", "collocation", "harmonic"],
        default="shooting",
        help="shooting on the event-split RK4 map (default), collocation split at the contacts, "
        "or harmonic balance (AFT, Hill's multipliers)",
    )
    p.add_argument(
        "--harmonics",
        type=positive_count,
        default=None,
        metavar="H",
        help="with --method harmonic: harmonics of the response frequency (default 20)",
    )
    p.add_argument(
        "--guess",
        type=floats,
        metavar="X,V,...",
        help="start Newton from this state x(0), one number per state in the order of "
        "'gearctl models' (default: the closest n-period return of the attractor simulated "
        "from rest); reaches unstable orbits, e.g. the saddle between two stable ones; a "
        "negative first value: --guess -0.5,0 or --guess=-0.5,0",
    )

    p = _add(
        sub,
        "control",
        "design and verify a controller: stabilise a periodic orbit, or the laws of Wang et al. 2017",
    )
    _common(p)
    p.add_argument(
        "--method",
        required=True,
        choices=[
            "dlqr",
            "place",
            "ogy",
            "periodic-lqr",
            "pyragas",
            "linear",
            "nonlinear",
            "periodic-signal",
            "constant-load",
            "phase",
        ],
    )
    p.add_argument(
        "--multiple",
        type=count,
        default=1,
        metavar="N",
        help="period multiple of the target orbit (phase: signal at Omega/N) (default 1)",
    )
    p.add_argument(
        "--gain",
        type=number,
        default=None,
        metavar="G",
        help="dlqr/periodic-lqr: input weight R; place: pole radius; ogy: bound on the parameter "
        "change; pyragas: gain-grid half-width; Wang et al. 2017 laws: their amplitude",
    )
    p.add_argument(
        "--holds", type=count, default=None, metavar="M", help="held sub-intervals per period"
    )
    p.add_argument(
        "--actuation", metavar="NAME", default=None, help="ogy: the parameter changed (default Fm)"
    )
    p.add_argument(
        "--phase",
        type=number,
        default=0.0,
        metavar="PHI",
        help="phase method: phase, rad (default 0)",
    )
    p.add_argument(
        "--periods", type=count, default=60, metavar="N", help="length of the controlled run (60)"
    )


def _continue(sub):
    p = _add(
        sub,
        "continue",
        "continue periodic orbits in a parameter: folds, period doublings, cascades",
        module="continue_",
    )
    _common(p)
    p.add_argument("--param", required=True, metavar="NAME", help="the continued parameter")
    p.add_argument(
        "--values",
        required=True,
        type=interval,
        metavar="START:STOP",
        help="the interval followed: start at START, follow the branch until it leaves "
        "[START, STOP] (no COUNT: the steps adapt); a negative START: --values -1:2 or "
        "--values=-1:2",
    )
    p.add_argument(
        "--multiple", type=count, default=1, metavar="n", help="orbits of period n T (default 1)"
    )
    p.add_argument(
        "--switch", choices=["PD"], help="switch at the PD points onto the period-doubled branches"
    )
    p.add_argument(
        "--levels",
        type=count,
        default=3,
        metavar="K",
        help="with --switch: cascade levels (default 3)",
    )
    p.add_argument(
        "--param2", metavar="NAME2", help="second parameter: curves of the LP and PD points"
    )
    p.add_argument(
        "--values2",
        type=sampled_values,
        metavar="START:STOP:COUNT",
        help="values of NAME2 at which the LP and PD points are located: "
        + _SAMPLED_HELP.replace("--values", "--values2")
        + " (default +-25 %% of its value, 11 values)",
    )
    p.add_argument(
        "--method",
        choices=["shooting", "collocation"],
        default="shooting",
        help="orbit discretisation (default shooting: exact at the backlash)",
    )
    p.add_argument(
        "--steps", type=count, default=256, metavar="N", help="shooting: RK4 steps per period (256)"
    )
    p.add_argument(
        "--intervals", type=count, default=60, metavar="N", help="collocation: mesh intervals (60)"
    )
    p.add_argument(
        "--max-points",
        type=count,
        default=2000,
        metavar="N",
        help="points per branch at most (2000)",
    )
    p.add_argument(
        "--sweep",
        type=count,
        default=101,
        metavar="N",
        help="with --out: overlay a brute-force sweep of N values (default 101; 0: none)",
    )


def _harmonic(sub):
    p = _add(
        sub,
        "harmonic",
        "frequency response by harmonic balance (AFT), continued, with Hill stability",
    )
    _common(p)
    p.add_argument("--param", required=True, metavar="NAME", help="the continued parameter")
    p.add_argument(
        "--values",
        required=True,
        type=interval,
        metavar="START:STOP",
        help="the interval followed: start at START, follow the branch until it leaves "
        "[START, STOP] (no COUNT: the steps adapt); a negative START: --values=-1:2",
    )
    p.add_argument(
        "--harmonics",
        type=positive_count,
        default=20,
        metavar="H",
        help="harmonics of the response frequency 2 pi/(n T) (default 20)",
    )
    p.add_argument(
        "--multiple",
        type=positive_count,
        default=1,
        metavar="n",
        help="orbits of period n T (default 1; 2, 4, ... after period doublings)",
    )
    p.add_argument(
        "--adaptive",
        type=tolerance,
        default=None,
        metavar="TOL",
        help="raise H at each point until the time-domain residual is below TOL",
    )
    p.add_argument(
        "--max-points",
        type=count,
        default=2000,
        metavar="N",
        help="points on the branch at most (2000)",
    )
    p.add_argument(
        "--sweep",
        type=count,
        default=101,
        metavar="N",
        help="with --out: draw the branch over a brute-force sweep of N values (default 101; "
        "0: none) and the shooting branch",
    )


def build_parser():
    """The ``gearctl`` parser; each command sets ``args.command``, its module under
    :mod:`gearctl.cli.commands`."""
    parser = Parser(
        prog="gearctl",
        description="Nonlinear dynamics and control of gear pairs: simulation, bifurcation "
        "diagrams,\nperiodic orbits and their stability, continuation, linear periodic analysis, "
        "chaos control,\nmesh stiffness from gear geometry.",
        epilog=EPILOG,
    )
    parser.add_argument("--version", action="version", version=f"gearctl {__version__}")
    parser.add_argument(
        "-v", "--verbose", action="store_true", help="log the library's progress (INFO) on stderr"
    )
    sub = parser.add_subparsers(dest="command_name", metavar="COMMAND", parser_class=Parser)
    p = _add(sub, "models", "list the built-in models")
    _json(p)
    _simulate(sub)
    p = _add(sub, "report", "run the main analyses and write an HTML report")
    _common(p, out_required=True)
    _sweep(sub)
    _map(sub)
    _basins(sub)
    _stiffness(sub)
    _derive_export(sub)
    _linear(sub)
    _orbit_control(sub)
    _continue(sub)
    _harmonic(sub)
    return parser
