"""Declarative model files (TOML) and the built-in literature models.

A model file names its states, inputs and parameters and writes its equations
as strings (see :mod:`gearctl.model.expressions`)::

    name = "wang2017"
    period = "2*pi/Omega"
    output = "x"
    backlash = "exact"            # or "smooth", with sharpness = 200
    [[states]]      name = "x" ...
    [[parameters]]  name = "zeta"  default = 0.04  min = 0.0 ...
    [definitions]   k = "harmonic(Omega*t, eps)"     # optional, in order
    [equations]     x = "v"   v = "Fm - 2*zeta*v - k*backlash(x, b)"

The file is validated on load: every problem is an :class:`InputError` naming
the file and the field. The built-in models live in ``models/`` and are
installed as the package data ``gearctl.models``.
"""

import tomllib
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from gearctl.errors import InputError
from gearctl.model.core import Model
from gearctl.model.expressions import BLOCKS, FUNCTIONS, parse
from gearctl.model.schema import (
    check_definitions,
    check_keys,
    check_name,
    need,
    number,
    parse_parameters,
    parse_states,
)

_TOP = {
    "name",
    "description",
    "citation",
    "equation",
    "notes",
    "backlash",
    "sharpness",
    "period",
    "output",
    "states",
    "inputs",
    "parameters",
    "definitions",
    "equations",
    "stochastic",
    "report",
}


def models_dir() -> Path:
    """The folder of the built-in model files (package data ``gearctl.models``, else ``models/``).

    Returns
    -------
    Path
        The installed package data, or the source tree's ``models/`` folder.
    """
    try:
        path = resources.files("gearctl.models")
        if path.is_dir():
            return Path(str(path))
    except ModuleNotFoundError:
        pass
    return Path(__file__).resolve().parents[2] / "models"


def builtin_names() -> list[str]:
    """Names of the built-in literature models, sorted.

    Returns
    -------
    list of str
        The stems of ``models/*.toml``.
    """
    return sorted(p.stem for p in models_dir().glob("*.toml"))


def list_models() -> list[Model]:
    """The built-in models, loaded.

    Returns
    -------
    list of Model
        One per built-in model file, in name order.
    """
    return [load_model(n) for n in builtin_names()]


@lru_cache(maxsize=64)
def _load_cached(path, mtime):
    where = path.name
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"model file {where}: malformed TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"model file {where}: cannot read it: {exc}") from None
    return model_from_dict(data, where=f"model file {where}", source=str(path))


def load_model(name_or_path: Any) -> Model:
    """Load a built-in model by name, or a model file by path.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in model's name (``"wang2017"``) or the path of a model file.

    Returns
    -------
    Model
        The model (cached per file and modification time).

    Raises
    ------
    InputError
        Unknown model name, missing file, or a malformed file (the message names the field).
    """
    text = str(name_or_path)
    path = Path(text)
    if not (text.endswith(".toml") or path.is_file()):
        path = models_dir() / f"{text}.toml"
        if not path.is_file():
            raise InputError(
                f"unknown model {text!r}; built-in models: {', '.join(builtin_names())} "
                "(or give the path of a model file)"
            )
    elif not path.is_file():
        raise InputError(f"model file {text}: no such file")
    path = path.resolve()
    return _load_cached(path, path.stat().st_mtime_ns)


def _stochastic(table, parameters, where):
    names = {q.name for q in parameters}
    out = {}
    for name, spec in table.items():
        w = f"{where}.{name}"
        if name not in names:
            raise InputError(f"{w}: no parameter {name!r} to perturb")
        check_keys(spec, {"sigma", "bound"}, w)
        sigma, bound = number(spec, "sigma", w, None), number(spec, "bound", w, None)
        if not (sigma > 0 and bound > 0):
            raise InputError(f"{w}: sigma and bound must be positive")
        out[name] = {"sigma": sigma, "bound": bound}
    return out


def _report(table: dict, parameters: list, where: str) -> dict:
    """The ``[report]`` table: ``param``, its ``values = [start, stop]``, the ``continuation``
    range ``[start, stop]`` (default ``values``), a ``point`` (values)."""
    check_keys(table, {"param", "values", "continuation", "point"}, where)
    names = {q.name for q in parameters}
    out = {}
    if "param" in table:
        if table["param"] not in names:
            raise InputError(f"{where}: param {table['param']!r} is not a parameter")
        out["param"] = table["param"]
    if "values" in table:
        values = table["values"]
        if not isinstance(values, list) or len(values) != 2 or values[0] == values[1]:
            raise InputError(f"{where}: values must be [start, stop], two different numbers")
        out["values"] = [number({"v": v}, "v", f"{where}.values", None) for v in values]
    if "continuation" in table:
        values = table["continuation"]
        if not isinstance(values, list) or len(values) != 2 or values[0] == values[1]:
            raise InputError(f"{where}: continuation must be [start, stop], two different numbers")
        out["continuation"] = [number({"v": v}, "v", f"{where}.continuation", None) for v in values]
    point = table.get("point", {})
    for name in point:
        if name not in names:
            raise InputError(f"{where}.point: no parameter {name!r}")
    out["point"] = {k: number(point, k, f"{where}.point", None) for k in point}
    return out


def model_from_dict(data: dict, where: str = "model", source: str | None = None) -> Model:
    """Build a :class:`~gearctl.model.core.Model` from the parsed contents of a model file.

    A ``[geometry]`` table (a pair given by geometry, material, load and speed) is first expanded by
    :func:`gearctl.gears.geometry_table.expand_geometry` into the stiffness and default parameters; the pair,
    stiffness and scales go into ``meta["geometry"]``.

    Parameters
    ----------
    data : dict
        The parsed TOML.
    where : str
        Where it came from, the start of every error message.
    source : str, optional
        The file's path, kept in ``meta["source"]``.

    Returns
    -------
    Model
        The model.

    Raises
    ------
    InputError
        A missing, unknown or malformed field (the message names it).
    """
    extra = {}
    if "geometry" in data:
        from gearctl.gears.geometry_table import expand_geometry

        data, extra = expand_geometry(data, where)
    check_keys(data, _TOP, where)
    name = check_name(need(data, "name", str, where), "name", where)
    states = parse_states(data.get("states"), f"{where}: states")
    inputs = parse_states(data.get("inputs", []), f"{where}: inputs") if data.get("inputs") else []
    parameters = parse_parameters(data.get("parameters", []), f"{where}: parameters")
    equations = need(data, "equations", dict, where)
    definitions = data.get("definitions", {})
    if not isinstance(definitions, dict):
        raise InputError(f"{where}: field 'definitions' must be a table")
    check_definitions(definitions, states + inputs + parameters, f"{where}: definitions")
    state_names = [s.name for s in states]
    if list(equations) != state_names:
        raise InputError(
            f"{where}: [equations] must give one equation per state, in the order "
            f"{', '.join(state_names)} (got {', '.join(equations)})"
        )
    period, output = need(data, "period", str, where), need(data, "output", str, where)

    def scope(s):
        # The definitions are parsed once per Symbols and pass: the mode-frozen pass
        # (Model.symbolic) parses them again, so a dead zone or a jump in time inside a
        # definition is frozen and recorded like one in the equations.
        key = "file_scope_frozen" if s.frozen else "file_scope"
        if key not in s.__dict__:
            funcs = dict(FUNCTIONS, backlash=s.backlash, deadzone=s.deadzone, ddt=s.ddt)
            funcs.update({name: s.block(name, FUNCTIONS[name]) for name in BLOCKS})
            env = dict(s.scope)
            for key_, text in definitions.items():
                env[key_] = s.define(key_, parse(text, env, funcs, f"{where}: definitions.{key_}"))
            s.__dict__[key] = (env, funcs)
        return s.__dict__[key]

    def rhs(s):
        env, funcs = scope(s)
        return [parse(equations[n], env, funcs, f"{where}: equations.{n}") for n in state_names]

    def period_fn(s):
        env, funcs = scope(s)
        return parse(period, env, funcs, f"{where}: period")

    def output_fn(s):
        env, funcs = scope(s)
        return parse(output, env, funcs, f"{where}: output")

    def signals_fn(s):
        env, _ = scope(s)
        return {k: env[k] for k in definitions if not isinstance(env[k], list)}

    backlash = data.get("backlash", "exact")
    meta = {k: str(data.get(k, "")) for k in ("description", "citation", "equation", "notes")}
    meta["stochastic"] = _stochastic(data.get("stochastic", {}), parameters, f"{where}: stochastic")
    meta["report"] = _report(data.get("report", {}), parameters, f"{where}: report")
    meta["source"] = source
    meta.update(extra)
    try:
        return Model(
            name=name,
            states=states,
            parameters=parameters,
            inputs=inputs,
            rhs=rhs,
            period=period_fn,
            output=output_fn,
            signals=signals_fn,
            backlash=backlash,
            sharpness=number(data, "sharpness", where, 100.0),
            meta=meta,
        )
    except InputError as exc:
        msg = str(exc)
        raise InputError(msg if msg.startswith(where) else f"{where}: {msg}") from None
