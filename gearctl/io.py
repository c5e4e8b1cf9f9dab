"""Result files: self-describing JSON with the model, every parameter and the versions inside.

Every file gearctl writes is one JSON object with a ``gearctl`` header::

    {"gearctl": {"version", "kind", "created", "model", "citation", "source",
                 "parameters", "options", "versions"}, "data": {...}}

JSON is read by every language and tool; arrays are nested lists, NaN is ``null``.
Files are written to a temporary name and renamed, so a killed run never leaves
a half-written file.
"""

import json
import math
import os
import platform
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from gearctl import __version__


def _versions():
    import casadi
    import scipy

    return {
        "gearctl": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "casadi": casadi.__version__,
    }


def header(kind: str, model: Any, params: dict, options: dict | None = None) -> dict:
    """The provenance header of a result file.

    Parameters
    ----------
    kind : str
        What the file holds (``"simulation"``, ``"sweep"``, ...): :func:`load` picks the
        result type by it.
    model : Model or object with ``name`` and ``meta``
        The model the result was computed on (its name, citation and source are recorded).
    params : dict
        Every parameter value used.
    options : dict, optional
        The algorithm's settings.

    Returns
    -------
    dict
        The ``gearctl`` member of the file, with the versions of gearctl and its libraries.
    """
    return {
        "version": __version__,
        "kind": kind,
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "model": model.name,
        "citation": model.meta.get("citation", ""),
        "source": model.meta.get("source"),
        "parameters": dict(params),
        "options": dict(options or {}),
        "versions": _versions(),
    }


def jsonable(obj: Any) -> Any:
    """Convert NumPy values, tuples and non-finite floats to plain JSON values.

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, arrays and numbers.

    Returns
    -------
    object
        The same structure with lists for arrays and tuples, Python numbers, and ``None``
        for NaN and infinities.
    """
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "f":  # whole arrays at once: NaN and infinities become null
            finite = np.isfinite(obj)
            return obj.tolist() if finite.all() else np.where(finite, obj, None).tolist()
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def dumps(obj: Any) -> str:
    """One-line strict JSON of ``obj`` (after :func:`jsonable`).

    Parameters
    ----------
    obj : object
        What to write.

    Returns
    -------
    str
        The JSON text.
    """
    return json.dumps(jsonable(obj), allow_nan=False)


def atomic_write(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file and a rename.

    A killed run leaves either the old file or the new one, never half of one.

    Parameters
    ----------
    path : str or Path
        The file; its folder is created.
    text : str
        The whole content (UTF-8).

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
    return path


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as JSON atomically (see :func:`atomic_write`).

    Parameters
    ----------
    path : str or Path
        The file.
    obj : object
        What to write (converted by :func:`jsonable`).

    Returns
    -------
    Path
        The file written.
    """
    return atomic_write(path, dumps(obj) + "\n")


def read_json(path: str | Path) -> Any:
    """Read a JSON file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    object
        Its content.
    """
    return json.loads(Path(path).read_text(encoding="utf-8"))


RESULT_MODULES = {
    "simulation": "gearctl.simulation",
    "branch": "gearctl.bifurcation",
    "curves": "gearctl.bifurcation",
    "sweep": "gearctl.sweeps",
    "basins": "gearctl.global_dynamics.results",
    "control": "gearctl.feedback.result",
    "gains": "gearctl.feedback.result",
    "report": "gearctl.report",
    "steady": "gearctl.linear.steady",
    "stability": "gearctl.linear.chart",
    "stiffness": "gearctl.gears.stiffness",
    "orbit": "gearctl.orbits.orbit",
    "harmonic": "gearctl.bifurcation.harmonic",
}
"""Where the result class of each file ``kind`` is defined (imported on first :func:`load`)."""


def load(path: str | Path) -> Any:
    """Read any file gearctl writes back into its result object.

    Parameters
    ----------
    path : str or Path
        A result file (``.json``, with a ``gearctl`` header) or a model file (``.toml``).

    Returns
    -------
    Result or Model
        The result type named by the header's ``kind`` (for example
        :class:`~gearctl.simulation.SimulationResult` for ``simulation.json``), or the
        :class:`~gearctl.model.Model` of a model file.

    Raises
    ------
    InputError
        When the file is not a gearctl file or its kind is unknown.
    """
    from gearctl.errors import InputError
    from gearctl.results import result_type

    path = Path(path)
    if path.suffix == ".toml":
        from gearctl.model.files import load_model

        return load_model(path)
    try:
        doc = read_json(path)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not a JSON file ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("gearctl"), dict) or "data" not in doc:
        raise InputError(f"{path}: not a gearctl result file (no 'gearctl' header and 'data')")
    return result_type(doc["gearctl"].get("kind", "")).from_dict(doc["data"])
