r"""Gear-pair models as CasADi symbolic ODEs, compiled once into named Functions.

A :class:`Model` is :math:`\dot x = f(t, x, p, u)` with named states, named
parameters (default, unit, description, admissible range), named inputs
(actuation for the control tools, zero by default), one designated output
:math:`y = h(t, x, p)` -- the dynamic transmission error (DTE) -- and the
excitation period :math:`T(p)`. Every algorithm calls the same Functions of
:attr:`Model.functions`::

    rhs    (t, x, p, u) -> xdot        jac_x (t, x, p, u) -> A = df/dx
    output (t, x, p)    -> y           jac_p (t, x, p, u) -> df/dp
    period (p)          -> T           jac_u (t, x, p, u) -> B = df/du
    trace (t, x, p, u)  -> tr df/dx    (the Liouville integrand)
    switches (t, x, p, u) -> (g, dg/dt, d2g/dt2): the dead zones' switching functions and their
                             rates along the flow
    jumps (p)           -> J           per jump in time: the phase's rate, its value at t = 0 and
                                       the jump phase / 2 pi (:meth:`Model.jump_times`)
"""

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from types import MappingProxyType
from typing import Any

import casadi as ca
import numpy as np

from gearctl import waveforms
from gearctl.engine.codegen import buffered
from gearctl.errors import InputError

BACKLASH_MODES = ("exact", "smooth")


@dataclass(frozen=True)
class Parameter:
    """A named model parameter with its admissible range ``[min, max]``.

    Parameters
    ----------
    name : str
        The name the equations use.
    default : float
        The default value.
    unit : str
        Its unit ("1" when nondimensional).
    description : str
        What it is.
    min, max : float
        The admissible range.
    strict_min : bool
        Makes the lower bound exclusive (frequencies must be positive).
    source : str
        Where the default comes from: the paper, or a documented stand-in.
    """

    name: str
    default: float
    unit: str = "1"
    description: str = ""
    min: float = -math.inf
    max: float = math.inf
    strict_min: bool = False
    source: str = ""

    def check(self, value: Any) -> float:
        """Check a value against the admissible range.

        Parameters
        ----------
        value : float
            A candidate value.

        Returns
        -------
        float
            ``value`` as a float.

        Raises
        ------
        InputError
            Not a finite number, or outside the range (the message names the parameter).
        """
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise InputError(f"parameter {self.name}: {value!r} is not a number") from None
        if not math.isfinite(v):
            raise InputError(f"parameter {self.name}: {value!r} is not a finite number")
        low_bad = v <= self.min if self.strict_min else v < self.min
        if low_bad or v > self.max:
            lo = "(" if self.strict_min else "["
            raise InputError(
                f"parameter {self.name}: {v:g} is outside the admissible range "
                f"{lo}{self.min:g}, {self.max:g}]"
            )
        return v


@dataclass(frozen=True)
class State:
    """A named state variable (or input).

    Parameters
    ----------
    name : str
        The name the equations use.
    unit : str
        Its unit.
    description : str
        What it is.
    """

    name: str
    unit: str = "1"
    description: str = ""


class Symbols:
    """The symbols a model's equations are written in.

    Attributes ``t`` (time), ``state``, ``param`` and ``input`` are CasADi ``SX``
    symbols; every state, parameter and input is reachable by its name
    (``s.x``, ``s.zeta``). ``s.backlash(d, b)`` is the model's dead zone
    (exact or smooth) and ``s.ddt(e)`` the partial time derivative.

    Parameters
    ----------
    states, parameters, inputs : sequence of State / Parameter / State
        The model's variables.
    backlash : {"exact", "smooth"}
        What :meth:`backlash` means.
    sharpness : float
        The smooth dead zone's :math:`\\sigma`.

    Attributes
    ----------
    t : casadi.SX
        Time.
    state, param, input : casadi.SX
        The state, parameter and input vectors.
    scope : dict
        Every name (states, parameters, inputs, ``t``) to its symbol.
    switches : list of casadi.SX
        The state switching functions of the dead zones, each once.
    jumps : list
        (rate, phase at t = 0, jump phase / 2 pi) of the waveforms that jump in time.
    """

    def __init__(self, states, parameters, inputs, backlash, sharpness):
        self.t = ca.SX.sym("t")
        self.state = ca.SX.sym("x", len(states))
        self.param = ca.SX.sym("p", len(parameters))
        self.input = ca.SX.sym("u", len(inputs))
        names = [s.name for s in states] + [q.name for q in parameters] + [i.name for i in inputs]
        values = (
            [self.state[i] for i in range(len(states))]
            + [self.param[i] for i in range(len(parameters))]
            + [self.input[i] for i in range(len(inputs))]
        )
        self.scope = dict(zip(names, values), t=self.t)
        self._backlash, self._sharpness = backlash, sharpness
        self.switches = []  # the state switching functions g_i of the dead zones, each once
        self.frozen = False  # building the mode-frozen field (see Model.symbolic)
        self.sides = []  # frozen: the symbol sigma_i whose sign selects the side of g_i
        self.t_mode = ca.SX.sym("t_m")  # frozen: the time at which jumps in time are selected
        self.jumps = []  # (rate, phase at t = 0, jump phases / 2 pi) of the waveforms that jump in time

    def __getattr__(self, name):
        try:
            return self.__dict__["scope"][name]
        except KeyError:
            raise AttributeError(name) from None

    def backlash(self, d: Any, b: Any) -> Any:
        """The model's dead zone: :func:`~gearctl.model.waveforms.deadzone` or its smooth form.

        Parameters
        ----------
        d : casadi.SX
            Deflection.
        b : casadi.SX or float
            Half clearance.

        Returns
        -------
        casadi.SX
            The dead zone of ``d``.
        """
        if self._backlash == "exact":
            return self.deadzone(d, b)
        return waveforms.deadzone_smooth(d, b, self._sharpness)

    def deadzone(self, d: Any, b: Any) -> Any:
        """The exact dead zone (its switching functions are recorded while the model is built).

        Parameters
        ----------
        d : casadi.SX
            Deflection.
        b : casadi.SX or float
            Half clearance.

        Returns
        -------
        casadi.SX
            The dead zone of ``d``.
        """
        return waveforms.deadzone(d, b)

    def switch(self, g: Any) -> Any:
        r"""Record the state switching function ``g`` (once).

        Parameters
        ----------
        g : casadi.SX
            A switching function of the state.

        Returns
        -------
        casadi.SX
            The expression whose sign selects the side: ``g`` itself, or in the mode-frozen
            field the symbol :math:`\sigma_i`.
        """
        g = ca.SX(g)
        i = next((j for j, known in enumerate(self.switches) if ca.is_equal(g, known, 64)), None)
        if i is None:
            i = len(self.switches)
            self.switches.append(g)
            self.sides.append(ca.SX.sym(f"sigma_{i}"))
        return self.sides[i] if self.frozen else g

    def jump_phase(self, theta: Any, phases: Any) -> Any:
        r"""Record a waveform of the phase :math:`\theta(t)` that jumps where :math:`\theta/2\pi` is an
        integer plus one of ``phases``. :math:`\theta` must be linear in time and free of
        the states and inputs, so that the jump instants are known in advance.

        Parameters
        ----------
        theta : casadi.SX
            The phase :math:`\theta(t)`.
        phases : sequence
            The jump phases over :math:`2\pi`.

        Returns
        -------
        casadi.SX
            The phase at which the pieces are selected: :math:`\theta`, or in the mode-frozen
            field :math:`\theta(t_m)`.
        """
        theta = ca.SX(theta)
        rate = ca.jacobian(theta, self.t)
        if ca.depends_on(theta, ca.vertcat(self.state, self.input)) or ca.depends_on(rate, self.t):
            raise InputError(
                "a waveform that jumps in time needs a phase linear in t and free of the states "
                "and inputs (e.g. Omega*t)"
            )
        self.jumps += [(rate, ca.substitute(theta, self.t, 0), ca.SX(q)) for q in phases]
        return ca.substitute(theta, self.t, self.t_mode) if self.frozen else theta

    def ddt(self, expr: Any) -> Any:
        """Partial derivative of ``expr`` in time (for the error rate e'(t)).

        Parameters
        ----------
        expr : casadi.SX
            An expression.

        Returns
        -------
        casadi.SX
            :math:`\\partial e/\\partial t`.
        """
        return ca.jacobian(expr, self.t)

    def define(self, name: str, expr: Any) -> Any:
        """A named intermediate expression (a model file's ``[definitions]``).

        Parameters
        ----------
        name : str
            The definition's name.
        expr : casadi.SX
            Its expression.

        Returns
        -------
        casadi.SX
            What the equations use for it (here ``expr``; printing keeps the name).
        """
        return expr

    def block(self, name: str, function: Any) -> Any:
        """The building block ``function`` as the equations should call it.

        Parameters
        ----------
        name : str
            The block's name (:data:`gearctl.model.expressions.BLOCKS`).
        function : callable
            The block.

        Returns
        -------
        callable
            What the equations call (here ``function``; printing keeps it a call).
        """
        return function


RESERVED = {
    "t",
    "pi",
    "state",
    "param",
    "input",
    "scope",
    "switches",
    "backlash",
    "deadzone",
    "ddt",
    "frozen",
    "sides",
    "t_mode",
    "jumps",
    "switch",
    "jump_phase",
    "frozen_rhs_expr",
    "jump_expr",
    "rhs_expr",
    "output_expr",
    "period_expr",
    "switch_expr",
    "switch_rate_expr",
    "switch_accel_expr",
    "signal_exprs",
}


def _unique(items, what):
    names = [i.name for i in items]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise InputError(f"{what}: duplicate name(s) {', '.join(sorted(dup))}")
    bad = [n for n in names if n in RESERVED or not n.isidentifier() or n.startswith("_")]
    if bad:
        raise InputError(
            f"{what}: {', '.join(bad)} cannot name a state, parameter or input "
            "(reserved, or not an identifier)"
        )


@dataclass(frozen=True, eq=False)
class Model:
    r"""A gear-pair model :math:`\dot x = f(t, x, p, u)`, :math:`y = h(t, x, p)`, period :math:`T(p)`.

    Parameters
    ----------
    name : str
        The model's name.
    states, parameters, inputs : sequence of State / Parameter / State
        The named variables.
    rhs : callable
        ``rhs(s) -> sequence`` of the state derivatives, written in the
        :class:`Symbols` ``s``.
    period : callable
        ``period(s) -> expression`` in the parameters only.
    output : callable
        ``output(s) -> expression``: the DTE.
    signals : callable, optional
        ``signals(s) -> dict`` of named intermediate expressions (mesh stiffness,
        error, ...) for plots and reports.
    backlash : {"exact", "smooth"}
        Which dead zone ``s.backlash`` means.
    sharpness : float
        The smooth form's :math:`\sigma`.
    meta : dict
        Description, citation, equation, notes, stochastic settings, source file.

    Examples
    --------
    >>> m = Model("oscillator", [State("x"), State("v")],
    ...           [Parameter("zeta", 0.05, min=0), Parameter("Omega", 1.0, min=0, strict_min=True)],
    ...           rhs=lambda s: [s.v, ca.cos(s.Omega * s.t) - 2 * s.zeta * s.v - s.x],
    ...           period=lambda s: 2 * ca.pi / s.Omega, output=lambda s: s.x)
    """

    name: str
    states: tuple
    parameters: tuple
    rhs: object
    period: object
    output: object
    inputs: tuple = ()
    signals: object = None
    backlash: str = "exact"
    sharpness: float = 100.0
    meta: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self):
        object.__setattr__(self, "states", tuple(self.states))
        object.__setattr__(self, "parameters", tuple(self.parameters))
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "meta", MappingProxyType(dict(self.meta)))
        if not self.states:
            raise InputError(f"model {self.name}: it has no states")
        _unique(list(self.states) + list(self.parameters) + list(self.inputs), f"model {self.name}")
        if self.backlash not in BACKLASH_MODES:
            raise InputError(
                f"model {self.name}: backlash must be one of {', '.join(BACKLASH_MODES)}, "
                f"not {self.backlash!r}"
            )
        if not self.sharpness > 0:
            raise InputError(f"model {self.name}: backlash sharpness must be positive")
        for q in self.parameters:
            q.check(q.default)
        _ = self.symbolic  # build now: a malformed model fails on construction, not later

    # -- names and values -------------------------------------------------------------
    @property
    def state_names(self):
        return [s.name for s in self.states]

    @property
    def parameter_names(self):
        return [q.name for q in self.parameters]

    @property
    def input_names(self):
        return [i.name for i in self.inputs]

    @property
    def defaults(self):
        """Default parameter values as a dict, in the model's order."""
        return {q.name: q.default for q in self.parameters}

    def parameter(self, name: str) -> Parameter:
        """The parameter called ``name``.

        Parameters
        ----------
        name : str
            A parameter name.

        Returns
        -------
        Parameter
            The parameter.

        Raises
        ------
        InputError
            When the model has no such parameter (the message lists them).
        """
        for q in self.parameters:
            if q.name == name:
                return q
        raise InputError(
            f"model {self.name} has no parameter {name!r}; "
            f"its parameters: {', '.join(self.parameter_names)}"
        )

    def parameter_values(self, params: dict | None = None) -> np.ndarray:
        """The parameter vector ``p`` (model order): defaults with ``params`` applied, checked.

        Parameters
        ----------
        params : dict, optional
            Parameter values that override the defaults.

        Returns
        -------
        ndarray, shape (n_params,)
            The full parameter vector.
        """
        values = self.defaults
        for name, value in (params or {}).items():
            values[name] = self.parameter(name).check(value)
        return np.array([values[n] for n in self.parameter_names], dtype=float)

    def parameter_dict(self, p: Any) -> dict[str, float]:
        """Name -> value for a parameter vector ``p``.

        Parameters
        ----------
        p : array_like, shape (n_params,)
            A parameter vector in model order.

        Returns
        -------
        dict
            Name to value.
        """
        return dict(zip(self.parameter_names, (float(v) for v in np.asarray(p, float))))

    def state_vector(self, x0: Any) -> np.ndarray:
        """A checked initial state.

        Parameters
        ----------
        x0 : array_like or None
            One finite value per state; ``None`` is the zero state.

        Returns
        -------
        ndarray, shape (n_states,)
            The state.
        """
        n = len(self.states)
        if x0 is None:
            return np.zeros(n)
        x = np.asarray(x0, dtype=float).ravel()
        if x.size != n or not np.all(np.isfinite(x)):
            raise InputError(
                f"x0: expected {n} finite numbers ({', '.join(self.state_names)}), got "
                f"[{', '.join(f'{v:g}' for v in x)}]"
            )
        return x

    # -- variants ------------------------------------------------------------------------
    def with_defaults(self, **values: float) -> "Model":
        """The same model with other default parameter values (each checked).

        Parameters
        ----------
        **values : float
            New defaults by parameter name.

        Returns
        -------
        Model
            The new model.
        """
        for name in values:
            self.parameter(name)
        params = [
            replace(q, default=q.check(values[q.name])) if q.name in values else q
            for q in self.parameters
        ]
        return replace(self, parameters=tuple(params))

    def with_backlash(self, mode: str, sharpness: float | None = None) -> "Model":
        """The same model with the exact or the smooth dead zone.

        Parameters
        ----------
        mode : {"exact", "smooth"}
            The dead zone.
        sharpness : float, optional
            The smooth form's :math:`\\sigma` (default: unchanged).

        Returns
        -------
        Model
            The new model.
        """
        return replace(
            self, backlash=mode, sharpness=self.sharpness if sharpness is None else float(sharpness)
        )

    # -- symbolic form and compiled Functions ------------------------------------------
    @cached_property
    def symbolic(self):
        """The :class:`Symbols` with ``xdot``, ``y`` and ``T`` expressions attached."""
        s = Symbols(self.states, self.parameters, self.inputs, self.backlash, self.sharpness)
        where = f"model {self.name}"
        with waveforms.recording(s):
            xdot = list(self.rhs(s))
        if len(xdot) != len(self.states):
            raise InputError(f"{where}: {len(xdot)} equations for {len(self.states)} states")
        xdot = [ca.SX(e) for e in xdot]
        if any(e.numel() != 1 for e in xdot):
            raise InputError(f"{where}: each equation must be a scalar expression")
        s.rhs_expr = ca.vertcat(*xdot)
        s.output_expr = ca.SX(self.output(s))
        s.period_expr = ca.SX(self.period(s))
        if s.output_expr.numel() != 1 or s.period_expr.numel() != 1:
            raise InputError(f"{where}: the output and the period must be scalars")
        if ca.depends_on(s.period_expr, ca.vertcat(s.t, s.state, s.input)):
            raise InputError(f"{where}: the period may depend on the parameters only")
        if ca.depends_on(s.output_expr, s.input):
            raise InputError(f"{where}: the output may not depend on the inputs")
        # The mode-frozen field: the same equations with each dead zone's side given by sigma_i and each
        # jump in time selected at t_m. Inside one smooth piece it is smooth; with sigma = g, t_m = t it
        # is the field above. The engine (gearctl.engine) integrates it piece by piece.
        n_switch, n_jumps = len(s.switches), len(s.jumps)
        s.frozen, s.jumps = True, []
        with waveforms.recording(s):
            s.frozen_rhs_expr = ca.vertcat(*[ca.SX(e) for e in self.rhs(s)])
        s.frozen = False
        if len(s.switches) != n_switch or len(s.jumps) != n_jumps:
            raise InputError(
                f"{where}: the equations build different dead zones on a second evaluation"
            )
        g = ca.vertcat(*s.switches) if s.switches else ca.SX(0, 1)
        s.switch_expr = g
        s.jump_expr = ca.horzcat(*[ca.vertcat(*j) for j in s.jumps]) if s.jumps else ca.SX(3, 0)

        def rate(e):  # total time derivative along the flow
            return (
                ca.jacobian(e, s.t) + ca.mtimes(ca.jacobian(e, s.state), s.rhs_expr)
                if s.switches
                else e
            )

        s.switch_rate_expr = rate(g)
        s.switch_accel_expr = rate(s.switch_rate_expr)
        s.signal_exprs = {k: ca.SX(v) for k, v in (self.signals(s) if self.signals else {}).items()}
        return s

    def expression_text(self) -> str:
        """The text of the expressions that define the model's numbers.

        The smooth and mode-frozen fields, the output, the period, the switching functions
        and the jumps in time, one per line: what the engine's cache key and a sweep's
        checkpoint fingerprint are built from.

        Returns
        -------
        str
            The expressions as CasADi prints them.
        """
        s = self.symbolic
        exprs = (
            s.rhs_expr,
            s.frozen_rhs_expr,
            s.output_expr,
            s.period_expr,
            s.switch_expr,
            s.jump_expr,
        )
        return "\n".join(map(str, exprs))

    @cached_property
    def functions(self):
        """Named CasADi Functions shared by every algorithm (built once per model)."""
        s = self.symbolic
        t, x, p, u, f = s.t, s.state, s.param, s.input, s.rhs_expr
        args, names = [t, x, p, u], ["t", "x", "p", "u"]
        F = ca.Function
        return _Functions(
            rhs=F("rhs", args, [f], names, ["xdot"]),
            jac_x=F("jac_x", args, [ca.jacobian(f, x)], names, ["A"]),
            jac_p=F("jac_p", args, [ca.jacobian(f, p)], names, ["dfdp"]),
            jac_u=F("jac_u", args, [ca.jacobian(f, u)], names, ["B"]),
            trace=F("trace", args, [ca.trace(ca.jacobian(f, x))], names, ["tr"]),
            output=F("output", [t, x, p], [s.output_expr], ["t", "x", "p"], ["y"]),
            period=F("period", [p], [s.period_expr], ["p"], ["T"]),
            switches=F(
                "switches",
                args,
                [s.switch_expr, s.switch_rate_expr, s.switch_accel_expr],
                names,
                ["g", "gdot", "gddot"],
            ),
            signals=F(
                "signals",
                [t, x, p],
                list(s.signal_exprs.values()),
                ["t", "x", "p"],
                list(s.signal_exprs),
            ),
            jumps=F("jumps", [p], [ca.densify(ca.vec(s.jump_expr))], ["p"], ["J"]),
        )

    def excitation_period(self, p: Any) -> float:
        """The excitation period :math:`T(p)`, checked to be positive and finite.

        Parameters
        ----------
        p : array_like, shape (n_params,)
            A parameter vector.

        Returns
        -------
        float
            :math:`T`.
        """
        T = float(buffered(self.functions.period)(p)[0][0, 0])
        if not (math.isfinite(T) and T > 0):
            raise InputError(
                f"model {self.name}: the excitation period is {T!r}; check the frequency parameter"
            )
        return T

    def jump_times(self, p: Any) -> np.ndarray:
        """The instants in (0, T) where a stiffness of this model jumps in time, sorted.

        Parameters
        ----------
        p : array_like, shape (n_params,)
            A parameter vector.

        Returns
        -------
        ndarray
            The jump instants (the waveforms' jump phases); empty without jumps.
        """
        if not self.symbolic.jump_expr.size2():
            return np.zeros(0)
        return jump_instants(buffered(self.functions.jumps)(p)[0], self.excitation_period(p))

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description (as ``gearctl models --json`` lists it).

        Returns
        -------
        dict
            Name, description, citation, equation, backlash, states, inputs, parameters
            (and the geometry of a model given by one).
        """
        return {
            "name": self.name,
            "description": self.meta.get("description", ""),
            "citation": self.meta.get("citation", ""),
            "equation": self.meta.get("equation", ""),
            "backlash": self.backlash,
            "states": self.state_names,
            "inputs": self.input_names,
            "parameters": [
                {
                    "name": q.name,
                    "default": q.default,
                    "unit": q.unit,
                    "description": q.description,
                    "min": _finite(q.min),
                    "max": _finite(q.max),
                    "source": q.source,
                }
                for q in self.parameters
            ],
            **({"geometry": self.meta["geometry"]} if "geometry" in self.meta else {}),
        }


def jump_instants(J: Any, T: float) -> np.ndarray:
    r"""The instants in (0, T) of the jumps ``J`` (3 x jumps, or its column-major ``vec``: per jump the phase's
    rate :math:`a`, its value :math:`c` at t = 0 and the jump phase :math:`\varphi`), sorted: the solutions
    of :math:`a t + c = 2\pi(\varphi + m)`, m an integer. ``kernel.c`` computes the same per period.

    Parameters
    ----------
    J : array_like
        The jumps, 3 x jumps or its column-major ``vec``.
    T : float
        The period.

    Returns
    -------
    ndarray
        The sorted instants in (0, T).
    """
    out = []
    for rate, c, phase in np.asarray(J, float).reshape(3, -1, order="F").T:
        if rate == 0:
            continue
        lo, hi = sorted((c, c + rate * T))
        m = np.arange(
            math.ceil(lo / (2 * math.pi) - phase), math.floor(hi / (2 * math.pi) - phase) + 1
        )
        t = (2 * math.pi * (m + phase) - c) / rate
        out.extend(t[(t > 0) & (t < T)])
    return np.unique(out)


def _finite(v):
    """JSON has no infinity: an open bound is ``None``."""
    return v if math.isfinite(v) else None


@dataclass(frozen=True)
class _Functions:
    rhs: ca.Function
    jac_x: ca.Function
    jac_p: ca.Function
    jac_u: ca.Function
    trace: ca.Function
    output: ca.Function
    period: ca.Function
    switches: ca.Function
    signals: ca.Function
    jumps: ca.Function
