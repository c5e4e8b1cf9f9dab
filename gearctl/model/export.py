r"""Exports of a model for other tools: C, serialised CasADi Functions, MATLAB/Octave, LaTeX, text.

One printer serves MATLAB, LaTeX and text: it walks the CasADi SX expression
tree of each equation and writes it with a :class:`Syntax` table. The model is
rebuilt for printing with named scalar symbols and with each dead zone kept
as a call (``deadzone(d, b)`` / :math:`f_b(d)`) instead of its clip form, so
the printed equations read like the paper's. In LaTeX a name is typeset by one rule,
:func:`latex_name` (shared with the report): base symbol, the whole tail after ``_`` as its
subscript, Greek names as Greek letters, ``_dot`` as a dot over the base symbol; ``ddt`` of a
variable is the dot over its symbol, of an expression :math:`\frac{d}{dt}(\dots)`. The text form is gearctl's own
equation language: it parses back into the same model (tested), and a model
derived by :mod:`gearctl.model.derive` is written as a model file that way.

C comes from CasADi's code generator (``rhs(t, x, p) -> xdot`` and
``jac_x(t, x, p) -> A``, states and parameters in the model's order, inputs at
zero), with a ``main`` that reads the inputs from stdin, so the file builds and
runs with nothing but a C compiler.

**What an export embeds.** Every file is written inside the folder ``out`` (its resolved path is
checked, see :func:`output_path`), under a name made of the model's name, which must be a
letter followed by letters, digits, ``_`` or ``-``. Names that become variables (states,
parameters, inputs, definitions) must be ASCII identifiers; the MATLAB export also refuses
MATLAB keywords and the names its code calls (``min``, ``sin``, ``xdot``, ...). Free text
(the citation) goes only into comments, on one line: line breaks and other control characters
become spaces, ``*/`` is broken in C and ``^^`` in TeX, so no text can end the comment.
"""

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca

from gearctl.errors import InputError
from gearctl.model.core import Model, Symbols
from gearctl.model.schema import check_name, check_symbol

FORMATS = ("c", "casadi", "matlab", "latex", "text")

GREEK = {
    "alpha",
    "beta",
    "gamma",
    "delta",
    "zeta",
    "eta",
    "theta",
    "kappa",
    "lambda",
    "mu",
    "nu",
    "xi",
    "pi",
    "rho",
    "sigma",
    "tau",
    "phi",
    "chi",
    "psi",
    "omega",
    "Omega",
    "Gamma",
    "Delta",
    "Theta",
    "Lambda",
    "Phi",
}
LATEX_NAMES = {
    "eps": r"\varepsilon",
    "contact_ratio": r"\varepsilon_\alpha",
    "Tg": r"\bar T_g",
    "nf": "n_f",
}


@dataclass(frozen=True)
class Syntax:
    """How one target language writes operators, functions and special calls.

    Parameters
    ----------
    binary : dict
        Operator to (format with ``{a}``, ``{b}``, precedence).
    unary : dict
        Operator to format with ``{a}``.
    calls : dict
        Placeholder kind (dead zone, building block) to format.
    constant : callable
        Float to text.
    name : callable
        Symbol name to text.
    escape : callable
        A block's name inside the target text.
    dot : callable, optional
        A variable's name to its time derivative (LaTeX: the dot over the symbol); None:
        the ``ddt`` call format.
    """

    binary: dict
    unary: dict
    calls: dict
    constant: object
    name: object
    escape: object = staticmethod(lambda n: n)
    dot: object = None


_P_ADD, _P_MUL, _P_NEG, _P_POW, _P_ATOM, _P_CMP = 1, 2, 3, 4, 9, 0


def _num(v):
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(float(v))


_ACCENTS = {"dot": 1, "ddot": 2}
_DOTS = {1: r"\dot", 2: r"\ddot", 3: r"\dddot"}


def _latex_piece(piece):
    """One part of a name: a Greek letter, a one-character or digit part as is, else upright."""
    if piece in LATEX_NAMES:
        return LATEX_NAMES[piece]
    if piece in GREEK:
        return "\\" + piece
    if len(piece) == 1 or piece.isdigit():
        return piece
    return rf"\mathrm{{{piece}}}"


def latex_name(name: str, dots: int = 0) -> str:
    r"""A variable's name in LaTeX, by one rule shared by the LaTeX export and the report.

    The rule: a name in :data:`LATEX_NAMES` is written as given there (``eps`` ->
    :math:`\varepsilon`); a trailing ``_dot`` or ``_ddot`` is a time derivative, written as
    a dot (two dots) over the base symbol only; the rest splits at its first ``_`` into a base
    and a tail. The base's trailing digits join the subscript (``phi1`` -> :math:`\phi_{1}`);
    a base that is a Greek name is the Greek letter, one letter stays itself, a capital and
    more letters is the capital subscripted by the rest (``Fah`` -> :math:`F_{ah}`, the
    convention of Wang et al. 2017), any other word is upright (``\mathrm``). The whole tail
    is the subscript, its ``_``-separated parts written by the same rule and joined by commas
    (``k_mesh`` -> :math:`k_{\mathrm{mesh}}`, ``omega_n`` -> :math:`\omega_{n}`,
    ``phi1_dot`` -> :math:`\dot{\phi}_{1}`). Every ``_`` of a name is read by the rule, so
    none is left for TeX to typeset as a stray subscript.

    Parameters
    ----------
    name : str
        The variable's name (an identifier).
    dots : int
        Further time derivatives to write over the base symbol (1 for the left-hand side
        :math:`\dot x` of an equation of motion).

    Returns
    -------
    str
        The LaTeX.
    """
    for suffix, k in _ACCENTS.items():
        if name.endswith("_" + suffix) and len(name) > len(suffix) + 1:
            return latex_name(name[: -len(suffix) - 1], dots + k)
    head, _, tail = ("", "", "") if name in LATEX_NAMES else name.partition("_")
    stem = head.rstrip("0123456789")
    sub = [head[len(stem) :]] if stem and stem != head else []
    head = stem or head
    if name in LATEX_NAMES:
        base = LATEX_NAMES[name]
    elif head in LATEX_NAMES:
        base = LATEX_NAMES[head]
    elif head in GREEK:
        base = "\\" + head
    elif len(head) == 1:
        base = head
    elif head[:1].isupper() and head[1:].isalpha() and head.isascii():
        base, sub = head[0], [head[1:], *sub]
    elif head:
        base = rf"\mathrm{{{head}}}"
    else:  # a name starting with "_"
        base = r"\mathrm{\_}"
    sub += [_latex_piece(q) for q in tail.split("_") if q]
    if dots:
        if "_" in base or "^" in base:  # a base with its own subscript (eps_alpha): dot it whole
            base = "{" + base + "}"
        base = (
            f"{_DOTS[dots]}{{{base}}}"
            if dots in _DOTS
            else rf"\frac{{\mathrm{{d}}^{{{dots}}}{base}}}{{\mathrm{{d}}t^{{{dots}}}}}"
        )
    return f"{base}_{{{','.join(sub)}}}" if sub else base


_FUNCS = ["sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "floor"]

TEXT = Syntax(
    binary={
        ca.OP_ADD: ("{a} + {b}", _P_ADD),
        ca.OP_SUB: ("{a} - {b}", _P_ADD),
        ca.OP_MUL: ("{a}*{b}", _P_MUL),
        ca.OP_DIV: ("{a}/{b}", _P_MUL),
        ca.OP_POW: ("{a}**{b}", _P_POW),
        ca.OP_CONSTPOW: ("{a}**{b}", _P_POW),
        ca.OP_FMIN: ("fmin({a}, {b})", _P_ATOM),
        ca.OP_FMAX: ("fmax({a}, {b})", _P_ATOM),
        ca.OP_FMOD: ("fmod({a}, {b})", _P_ATOM),
        ca.OP_ATAN2: ("atan2({a}, {b})", _P_ATOM),
        ca.OP_IF_ELSE_ZERO: ("if_else({a}, {b}, 0)", _P_ATOM),
        ca.OP_LT: ("{a} < {b}", _P_CMP),
        ca.OP_LE: ("{a} <= {b}", _P_CMP),
        ca.OP_EQ: ("{a} == {b}", _P_CMP),
        ca.OP_NE: ("{a} != {b}", _P_CMP),
        ca.OP_AND: ("if_else({a}, {b} != 0, 0)", _P_ATOM),
        ca.OP_OR: ("if_else({a}, 1, {b} != 0)", _P_ATOM),
    },
    unary={
        ca.OP_NEG: ("-{a}", _P_NEG),
        ca.OP_SQ: ("{a}**2", _P_POW),
        ca.OP_TWICE: ("2*{a}", _P_MUL),
        ca.OP_INV: ("1/{a}", _P_MUL),
        ca.OP_FABS: ("abs({a0})", _P_ATOM),
        ca.OP_SIGN: ("sign({a0})", _P_ATOM),
        ca.OP_NOT: ("({a0} == 0)", _P_ATOM),
        **{getattr(ca, f"OP_{f.upper()}"): (f + "({a0})", _P_ATOM) for f in _FUNCS},
    },
    calls={
        "deadzone": "deadzone({0}, {1})",
        "deadzone_smooth": "deadzone_smooth({0}, {1}, {2})",
        "ddt": "ddt({0})",
        "block": "{name}({args})",
    },
    constant=_num,
    name=lambda n: n,
)

MATLAB = Syntax(
    binary={
        **TEXT.binary,
        ca.OP_POW: ("{a}^{b}", _P_POW),
        ca.OP_CONSTPOW: ("{a}^{b}", _P_POW),
        ca.OP_FMIN: ("min({a}, {b})", _P_ATOM),
        ca.OP_FMAX: ("max({a}, {b})", _P_ATOM),
        ca.OP_FMOD: ("rem({a}, {b})", _P_ATOM),
        ca.OP_IF_ELSE_ZERO: ("if_else_zero({a}, {b})", _P_ATOM),
        ca.OP_NE: ("{a} ~= {b}", _P_CMP),
        ca.OP_AND: ("({a} && {b})", _P_ATOM),
        ca.OP_OR: ("({a} || {b})", _P_ATOM),
    },
    unary={**TEXT.unary, ca.OP_SQ: ("{a}^2", _P_POW), ca.OP_NOT: ("~{a}", _P_NEG)},
    calls=TEXT.calls,
    constant=_num,
    name=lambda n: n,
)

LATEX = Syntax(
    binary={
        ca.OP_ADD: ("{a} + {b}", _P_ADD),
        ca.OP_SUB: ("{a} - {b}", _P_ADD),
        ca.OP_MUL: ("{a}\\,{b}", _P_MUL),
        ca.OP_DIV: ("\\frac{{{a0}}}{{{b0}}}", _P_ATOM),
        ca.OP_POW: ("{a}^{{{b0}}}", _P_POW),
        ca.OP_CONSTPOW: ("{a}^{{{b0}}}", _P_POW),
        ca.OP_FMIN: ("\\min({a0}, {b0})", _P_ATOM),
        ca.OP_FMAX: ("\\max({a0}, {b0})", _P_ATOM),
        ca.OP_FMOD: ("\\operatorname{{mod}}({a0}, {b0})", _P_ATOM),
        ca.OP_ATAN2: ("\\operatorname{{atan2}}({a0}, {b0})", _P_ATOM),
        ca.OP_IF_ELSE_ZERO: ("[{a0}]\\,{b}", _P_MUL),
        ca.OP_LT: ("{a} < {b}", _P_CMP),
        ca.OP_LE: ("{a} \\le {b}", _P_CMP),
        ca.OP_EQ: ("{a} = {b}", _P_CMP),
        ca.OP_NE: ("{a} \\ne {b}", _P_CMP),
        ca.OP_AND: ("{a} \\wedge {b}", _P_CMP),
        ca.OP_OR: ("{a} \\vee {b}", _P_CMP),
    },
    unary={
        ca.OP_NEG: ("-{a}", _P_NEG),
        ca.OP_SQ: ("{a}^{{2}}", _P_POW),
        ca.OP_TWICE: ("2\\,{a}", _P_MUL),
        ca.OP_INV: ("\\frac{{1}}{{{a0}}}", _P_ATOM),
        ca.OP_FABS: ("\\left|{a0}\\right|", _P_ATOM),
        ca.OP_SIGN: ("\\operatorname{{sign}}({a0})", _P_ATOM),
        ca.OP_NOT: ("\\neg {a}", _P_NEG),
        ca.OP_SQRT: ("\\sqrt{{{a0}}}", _P_ATOM),
        ca.OP_FLOOR: ("\\lfloor {a0} \\rfloor", _P_ATOM),
        **{
            getattr(ca, f"OP_{f.upper()}"): (f"\\{f}\\left({{a0}}\\right)", _P_ATOM)
            for f in ["sin", "cos", "tan", "exp", "log", "tanh"]
        },
    },
    calls={
        "deadzone": "f_{{{1}}}\\left({0}\\right)",
        "deadzone_smooth": "f_{{{1},{2}}}\\left({0}\\right)",
        "ddt": "\\dot{{{0}}}",
        "ddt_expr": "\\frac{{\\mathrm{{d}}}}{{\\mathrm{{d}}t}}\\left({0}\\right)",
        "block": "\\operatorname{{{name}}}\\left({args}\\right)",
    },
    constant=lambda v: _num(v) if v == int(v) else f"{v:.6g}",
    name=latex_name,
    dot=lambda n: latex_name(n, 1),
    escape=lambda n: n.replace("_", "\\_"),
)


class _PrintSymbols(Symbols):
    """Symbols for printing: named scalars; dead zones and ``ddt`` stay calls, definitions stay names.

    Each call is a fresh symbol remembered with its arguments in ``calls``; each
    definition a symbol of its own name, its expression kept in ``definitions``.
    """

    def __init__(self, model, keep_blocks):
        super().__init__(
            model.states, model.parameters, model.inputs, model.backlash, model.sharpness
        )
        self.keep_blocks = keep_blocks
        named = {n: ca.SX.sym(n) for n in self.scope if n != "t"}
        self.scope.update(named)
        self.t = self.scope["t"]
        self.calls, self.definitions, self._symbols = {}, {}, []

    def define(self, name, expr):
        if isinstance(expr, list):
            return expr
        sym = ca.SX.sym(name)
        self.definitions[name] = ca.SX(expr)
        self._symbols.append((sym, ca.SX(expr)))
        return sym

    def ddt(self, expr):
        if self.keep_blocks:
            return self._call("ddt", expr)
        for sym, definition in reversed(self._symbols):  # differentiate the definitions themselves
            expr = ca.substitute(ca.SX(expr), sym, definition)
        return ca.jacobian(expr, self.t)

    def block(self, name, function):
        if not self.keep_blocks:
            return function
        return lambda *args: self._call(name, *args)

    def _call(self, kind, *args):
        sym = ca.SX.sym(f"__call{len(self.calls)}")
        self.calls[sym.name()] = (kind, args)
        return sym

    def deadzone(self, d, b):
        return self._call("deadzone", d, b)

    def backlash(self, d, b):
        return (
            self.deadzone(d, b)
            if self._backlash == "exact"
            else self._call("deadzone_smooth", d, b, self._sharpness)
        )


def printable(model: Model, keep_blocks: bool = True) -> tuple[list, Any, Any, Any]:
    """The model's equations, output and period as SX in named symbols, and its calls (see above).

    Parameters
    ----------
    model : Model
        The model.
    keep_blocks : bool
        Keep the building blocks (and dead zones) as calls instead of expanding them.

    Returns
    -------
    rhs : list of casadi.SX
        One expression per state.
    output, period : casadi.SX
        The output and the period.
    symbols : Symbols
        The printing symbols, with their ``calls`` and ``definitions``.
    """
    s = _PrintSymbols(model, keep_blocks)
    return [ca.SX(e) for e in model.rhs(s)], ca.SX(model.output(s)), ca.SX(model.period(s)), s


def _is_symbol(arg, calls):
    """Whether a call's argument is one named variable (not an expression, not a call)."""
    e = ca.SX(arg) if not isinstance(arg, (list, tuple)) else None
    return e is not None and e.is_symbolic() and e.name() not in calls


def to_code(expr: Any, syntax: Syntax, calls: dict | None = None) -> str:
    """Write the scalar SX ``expr`` in ``syntax``.

    Parameters
    ----------
    expr : casadi.SX
        A scalar expression.
    syntax : Syntax
        The target language (:data:`TEXT`, :data:`MATLAB`, :data:`LATEX`, ...).
    calls : dict, optional
        Placeholder names to (kind, args) of the calls kept by :func:`printable`.

    Returns
    -------
    str
        The code.
    """
    calls = calls or {}

    def walk(e):
        if e.is_constant():
            v = float(e)
            for k in (1, 2, 4):
                if v == k * math.pi:
                    return (
                        (syntax.name("pi"), _P_ATOM)
                        if k == 1
                        else (syntax.binary[ca.OP_MUL][0].format(a=k, b=syntax.name("pi")), _P_MUL)
                    )
            return syntax.constant(v), (_P_ATOM if v >= 0 else _P_NEG)
        if e.is_symbolic():
            n = e.name()
            if n in calls:
                kind, args = calls[n]
                printed = [
                    ("[" + ", ".join(walk(ca.SX(x))[0] for x in a) + "]")
                    if isinstance(a, (list, tuple))
                    else walk(ca.SX(a))[0]
                    for a in args
                ]
                if kind == "ddt" and _is_symbol(args[0], calls) and syntax.dot is not None:
                    return syntax.dot(ca.SX(args[0]).name()), _P_ATOM  # the dot on the symbol
                if kind == "ddt" and not _is_symbol(args[0], calls):
                    kind = "ddt_expr"  # a dot over a symbol only; d/dt of an expression
                fmt = (
                    syntax.calls.get(kind) or syntax.calls["ddt" if kind == "ddt_expr" else "block"]
                )
                return fmt.format(
                    *printed, name=syntax.escape(kind), args=", ".join(printed)
                ), _P_ATOM
            return syntax.name(n), _P_ATOM
        op = e.op()
        if e.n_dep() == 2 and op in syntax.binary:
            fmt, prec = syntax.binary[op]
            (a, pa), (b, pb) = walk(e.dep(0)), walk(e.dep(1))
            wa = a if pa >= prec else f"({a})"
            right_needs = pb > prec or (pb == prec and op in (ca.OP_ADD, ca.OP_MUL))
            wb = b if right_needs else f"({b})"
            return fmt.format(a=wa, b=wb, a0=a, b0=b), prec
        if e.n_dep() == 1 and op in syntax.unary:
            fmt, prec = syntax.unary[op]
            a, pa = walk(e.dep(0))
            return fmt.format(a=a if pa > prec else f"({a})", a0=a), prec
        raise InputError(f"export: CasADi operation {op} has no printed form")

    return walk(ca.SX(expr))[0]


def equations(
    model: Model, syntax: Syntax, keep_blocks: bool = True
) -> tuple[list[tuple[str, str]], list[tuple[str, str]], str, str]:
    """The model's equations printed in ``syntax``.

    Parameters
    ----------
    model : Model
        The model.
    syntax : Syntax
        The target language.
    keep_blocks : bool
        Keep the building blocks as calls.

    Returns
    -------
    definitions : list of (str, str)
        (name, expression) of the definitions.
    equations : list of (str, str)
        (state, right-hand side), one per state.
    output, period : str
        The output and the period.
    """
    rhs, out, period, s = printable(model, keep_blocks)
    for n in s.definitions:  # a definition's name is printed as a variable
        check_symbol(n, "name", "export: definitions")
    defs = [(n, to_code(e, syntax, s.calls)) for n, e in s.definitions.items()]
    eqs = [(n, to_code(e, syntax, s.calls)) for n, e in zip(model.state_names, rhs)]
    return defs, eqs, to_code(out, syntax, s.calls), to_code(period, syntax, s.calls)


# -- writers ------------------------------------------------------------------------------------
def _c(model, out):
    s = model.symbolic
    u0 = ca.DM.zeros(s.input.numel())
    f = model.functions
    rhs = ca.Function(
        "rhs",
        [s.t, s.state, s.param],
        [f.rhs(s.t, s.state, s.param, u0)],
        ["t", "x", "p"],
        ["xdot"],
    )
    jac = ca.Function(
        "jac_x",
        [s.t, s.state, s.param],
        [f.jac_x(s.t, s.state, s.param, u0)],
        ["t", "x", "p"],
        ["A"],
    )
    name = f"{_ident(model.name)}_rhs.c"
    path, header = output_path(out, name), output_path(out, name.replace(".c", ".h"))
    gen = ca.CodeGenerator(name, {"main": True, "with_header": True})
    gen.add(rhs)
    gen.add(jac)
    gen.generate(str(out) + "/")
    head = (
        f"/* gearctl export of model {_c_comment(model.name)}: xdot = rhs(t, x, p), A = jac_x(t, x, p), inputs at zero.\n"
        f"   x = [{_c_comment(', '.join(model.state_names))}]\n"
        f"   p = [{_c_comment(', '.join(model.parameter_names))}]\n"
        f"   Build: cc {name} -lm -o rhs; run: echo 't x1 .. xn p1 .. pm' | ./rhs rhs */\n"
    )
    path.write_text(head + path.read_text(encoding="utf-8"), encoding="utf-8")
    return [path, header]


def _casadi(model, out):
    paths = []
    for name in ("rhs", "jac_x", "jac_p", "jac_u", "output", "period"):
        path = output_path(out, f"{_ident(model.name)}_{name}.casadi")
        getattr(model.functions, name).save(str(path))
        paths.append(path)
    return paths


def _matlab(model, out):
    defs, eqs, _, period = equations(
        model, MATLAB, keep_blocks=False
    )  # self-contained: blocks expanded
    fname = f"{_ident(model.name)}_rhs"
    _check_variables(model, defs, MATLAB_RESERVED | {fname}, "MATLAB")
    lines = [
        f"function xdot = {fname}(t, state, param)",
        f"% {fname}: right-hand side of gearctl model {_one_line(model.name)} (inputs at zero).",
        f"%   state = [{'; '.join(model.state_names)}], param = [{'; '.join(model.parameter_names)}]",
        f"%   excitation period T = {_one_line(period)}",
        "% Generated by gearctl export.",
    ]
    lines += [f"  {n} = state({i + 1});" for i, n in enumerate(model.state_names)]
    lines += [f"  {q} = param({i + 1});" for i, q in enumerate(model.parameter_names)]
    lines += [f"  {n} = 0;" for n in model.input_names]
    lines += [f"  {n} = {e};" for n, e in defs]
    lines += ["  xdot = zeros(" + str(len(eqs)) + ", 1);"]
    lines += [f"  xdot({i + 1}) = {e};" for i, (_, e) in enumerate(eqs)]
    lines += [
        "end",
        "",
        "function y = deadzone(d, b)",
        "  y = d - max(min(d, b), -b);",
        "end",
        "",
        "function y = deadzone_smooth(d, b, s)",
        "  y = d + 0.5*((d - b)*tanh(s*(d - b)) - (d + b)*tanh(s*(d + b)));",
        "end",
        "",
        "function y = if_else_zero(c, x)",
        "  if c",
        "    y = x;",
        "  else",
        "    y = 0;",
        "  end",
        "end",
    ]
    path = output_path(out, f"{fname}.m")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [path]


def latex(model: Model) -> str:
    """The equations of motion in LaTeX (an ``align`` body), with the paper's symbols.

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    str
        Rows separated by ``\\\\``.
    """
    defs, eqs, out, period = equations(model, LATEX)
    rows = [f"{latex_name(n)} &= {e}" for n, e in defs]
    rows += [f"{latex_name(n, 1)} &= {e}" for n, e in eqs]
    rows.append(f"y &= {out}, \\qquad T = {period}")
    return " \\\\\n".join(rows)


def _latex(model, out):
    _check_variables(model, [], frozenset(), "LaTeX")
    path = output_path(out, f"{_ident(model.name)}.tex")
    path.write_text(
        f"% gearctl export of model {_tex_comment(model.name)}\n"
        f"% {_tex_comment(str(model.meta.get('citation', '')))}\n"
        f"\\begin{{align}}\n{latex(model)}\n\\end{{align}}\n",
        encoding="utf-8",
    )
    return [path]


def text(model: Model) -> str:
    """The model as plain-text formulas in gearctl's equation language (parseable back).

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    str
        One formula per line.
    """
    defs, eqs, out, period = equations(model, TEXT)
    return "\n".join(
        [f"{n} = {e}" for n, e in defs]
        + [f"d{n}/dt = {e}" for n, e in eqs]
        + [f"output = {out}", f"period = {period}"]
    )


def _text(model, out):
    _check_variables(model, [], frozenset(), "text")
    path = output_path(out, f"{_ident(model.name)}.txt")
    path.write_text(
        f"# gearctl model {_one_line(model.name)}: states {', '.join(model.state_names)}; "
        f"parameters {', '.join(model.parameter_names)}\n{text(model)}\n",
        encoding="utf-8",
    )
    return [path]


def model_file(model: Model) -> str:
    """The model as a gearctl model file (TOML text): it loads back into the same equations.

    Written by ``tomli_w``, so any text (quotes, tabs, control characters) in a description
    gives valid TOML.

    Parameters
    ----------
    model : Model
        The model.

    Returns
    -------
    str
        The TOML text.
    """
    import tomli_w

    defs, eqs, out, period = equations(model, TEXT)
    doc = {"name": model.name}
    doc.update(
        {
            k: str(model.meta[k])
            for k in ("description", "citation", "equation", "notes")
            if model.meta.get(k)
        }
    )
    doc.update(backlash=model.backlash, sharpness=float(model.sharpness), period=period, output=out)
    for table, items in (("states", model.states), ("inputs", model.inputs)):
        if items:
            doc[table] = [
                {"name": it.name, "unit": it.unit, "description": it.description} for it in items
            ]
    doc["parameters"] = [_parameter_row(q) for q in model.parameters]
    if defs:
        doc["definitions"] = dict(defs)
    doc["equations"] = dict(eqs)
    return tomli_w.dumps(doc)


def _parameter_row(q):
    row = {
        "name": q.name,
        "default": float(q.default),
        "unit": q.unit,
        "description": q.description,
        "source": q.source,
    }
    row.update({k: float(getattr(q, k)) for k in ("min", "max") if math.isfinite(getattr(q, k))})
    if q.strict_min:
        row["strict_min"] = True
    return row


def _ident(name):
    """The file stem and C/MATLAB name of a model's name: ``-`` and runs of ``_`` to one ``_``,
    none at either end (CasADi's code generator takes no ``__``, C and MATLAB no leading ``_``)."""
    stem = re.sub("_+", "_", "".join(c if c.isascii() and c.isalnum() else "_" for c in name))
    return stem.strip("_") or "model"


MATLAB_RESERVED = frozenset(
    "break case catch classdef continue else elseif end for function global if otherwise "
    "parfor persistent return spmd switch try while "  # keywords
    "t state param xdot zeros deadzone deadzone_smooth if_else_zero pi min max rem atan2 abs "
    "sign sin cos tan exp log sqrt tanh floor".split()  # what the exported code calls
)
"""Names a MATLAB export cannot give a variable: the keywords and what its code calls."""

_CONTROL = re.compile(r"[\x00-\x1f\x7f-\x9f\u2028\u2029]")


def _one_line(text):
    """``text`` with every line break and control character replaced by a space."""
    return _CONTROL.sub(" ", str(text))


def _c_comment(text):
    """``text`` for a C block comment: one line, ``*/`` broken up."""
    return _one_line(text).replace("*/", "* /")


def _tex_comment(text):
    """``text`` for a TeX comment: one line, ``^^`` (TeX's character code notation) broken up."""
    return re.sub(r"\^(?=\^)", "^ ", _one_line(text))


def _check_variables(model, defs, reserved, target):
    """Refuse names the target cannot take as variables (non-identifiers, ``reserved``)."""
    names = [
        (kind, n)
        for kind, items in (
            ("state", model.state_names),
            ("parameter", model.parameter_names),
            ("input", model.input_names),
            ("definition", [n for n, _ in defs]),
        )
        for n in items
    ]
    for kind, n in names:
        check_symbol(n, "name", f"export: {kind}s")
        if n in reserved:
            raise InputError(
                f"export: {kind} {n!r} is a {target} keyword or a name the {target} code "
                "uses; rename it"
            )


def output_path(out: Any, file_name: str) -> Path:
    """The path of ``file_name`` in the folder ``out``, checked to lie inside it.

    The path is resolved (symbolic links followed) before the check, so a name with a
    separator, ``..``, or an existing link that points elsewhere is refused.

    Parameters
    ----------
    out : str or Path
        The folder.
    file_name : str
        A bare file name.

    Returns
    -------
    Path
        ``out / file_name``.

    Raises
    ------
    InputError
        When the file would lie outside ``out``.
    """
    folder = Path(out)
    path = folder / file_name
    if Path(file_name).name != file_name or path.resolve().parent != folder.resolve():
        raise InputError(
            f"out: the file {file_name!r} would be written outside the folder {str(folder)!r}"
        )
    return path


_WRITERS = {"c": _c, "casadi": _casadi, "matlab": _matlab, "latex": _latex, "text": _text}


def export(model: Model, fmt: str, out: Any) -> list[str]:
    """Write ``model`` in format ``fmt`` into folder ``out``.

    Parameters
    ----------
    model : Model
        The model.
    fmt : {"c", "casadi", "matlab", "latex", "text"}
        One of :data:`FORMATS`.
    out : str or Path
        The folder (created if needed).

    Returns
    -------
    list of str
        The paths written.

    Raises
    ------
    InputError
        When ``fmt`` is unknown, the model's name cannot name a file (see
        :func:`gearctl.model.schema.check_name`), a variable's name is no identifier of the
        target language, or ``out`` is empty.
    """
    if fmt not in _WRITERS:
        raise InputError(f"fmt: expected one of {', '.join(FORMATS)}, got {fmt!r}")
    check_name(model.name, "model.name", "export")
    if not str(out).strip():
        raise InputError(f"out: expected a folder, got {str(out)!r}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return [str(p) for p in _WRITERS[fmt](model, out)]
