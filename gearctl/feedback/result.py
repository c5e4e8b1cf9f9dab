r"""The result of :func:`~gearctl.feedback.stabilise` and its gains, as files.

:class:`ControlResult` (file kind ``control``, ``control.json``) holds the target orbit, the
open- and closed-loop Floquet multipliers, the verification (final distance, effort, capture
radius, robustness) and the controlled run; :class:`Gains` (file kind ``gains``,
``gains.json``) the gains as data.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from gearctl.io import jsonable
from gearctl.orbits import PeriodicOrbit
from gearctl.results import ComplexArray, Result
from gearctl.simulation import SimulationResult


@dataclass(frozen=True, eq=False)
class Gains(Result, dict):
    """The gains of a controller as data: a dict of JSON-ready values (``gains["K"]``).

    For a sampled loop the keys are ``kind`` (``"sampled"``), ``holds_per_period``,
    ``multiple``, ``hold_length``, ``actuation``, ``bound``, ``rule``, ``terms`` (per hold the
    ``[lag, K]`` pairs), ``x_ref``, ``K``, ``Phi``, ``Gamma`` and by method
    ``riccati_P0``, ``design_spectral_radius``, ``periods_to_capture``; for a law of Wang et
    al. (2017) ``kind`` (``"law"``), ``law``, ``gain``, ``multiple`` and ``phi``,
    ``reference_fourier_harmonics``. It is a ``dict`` (so that scripts and ``json.dumps`` keep
    working) filled from ``data``; read it, do not change it.

    Parameters
    ----------
    data : dict
        The gains (JSON-ready values); :meth:`to_dict` gives exactly this.
    model : str, optional
        The model's name (for the file header only).
    params : dict, optional
        The full parameter set (for the file header only).
    options : dict, optional
        The design's options (for the file header only).
    """

    kind: ClassVar[str] = "gains"

    data: dict
    model: str = ""
    params: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        dict.update(self, self.data)

    def to_dict(self) -> dict[str, Any]:
        """The gains as JSON values (the ``data`` of ``gains.json``).

        Returns
        -------
        dict
            ``data``, made JSON-ready.
        """
        from gearctl.io import jsonable

        return jsonable(self.data)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Gains":
        """Rebuild the gains from the ``data`` of ``gains.json``.

        Parameters
        ----------
        data : dict
            The stored gains.

        Returns
        -------
        Gains
            Gains with that data.
        """
        return cls(data=dict(data))


RUN_ARRAYS = ("t", "x", "u", "strobe", "dense")
"""The array entries of :attr:`ControlResult.run`."""

_NOT_STORED = ("law", "statespace")


@dataclass(frozen=True)
class ControlResult(Result):
    r"""Result of :func:`~gearctl.feedback.stabilise`.

    Attributes
    ----------
    method : str
        The design (one of :data:`~gearctl.feedback.METHODS`).
    model : str
        The model's name.
    params : dict
        The full parameter set (for a law: the derived model's, with ``gain``).
    target : PeriodicOrbit
        The orbit the controller stabilises (for the laws of Wang et al. 2017: the orbit the
        controlled system settles on).
    open_loop_multipliers : ComplexArray
        Floquet multipliers of the uncontrolled orbit (same period).
    closed_loop_multipliers : ComplexArray
        Multipliers of the nonlinear closed loop.
    design_multipliers : ComplexArray
        What the linear design predicts (eigenvalues of the designed lifted loop); for the
        other methods the closed-loop ones, empty for the laws.
    stabilized : bool
        Closed-loop multipliers inside the unit circle and the controlled run converged; False
        with the reason in ``message`` otherwise.
    final_distance : float
        :math:`\|x_{\text{last}} - x^*\|` at the last stroboscopic sample of the controlled run.
    control_rms, control_max : float
        RMS and peak of the actuation over the controlled run.
    gains : Gains
        The gains as data (``gains.json``).
    capture_radius : float or None
        Smallest, over 8 directions, of the largest initial deviation still captured
        (:func:`~gearctl.feedback.verify.capture_radius`); None when not computed.
    robustness : dict
        Under the model's stochastic perturbations
        (:func:`~gearctl.feedback.verify.stochastic_deviation`); empty when not computed.
    run : dict
        The controlled simulation: ``t`` (hold or sample instants), ``x`` (states x time),
        ``u``, ``strobe`` (stroboscopic samples), ``uncontrolled`` (a
        :class:`~gearctl.simulation.SimulationResult` without control) and by method ``hold``,
        ``dense`` (the first periods densely), ``detected_period``.
    law : callable or None
        ``law(t, x) -> u``, to put in your own simulation (stateful for sampled loops: it
        samples :math:`x` at the hold instants and holds :math:`u`); None when read from a file.
    statespace : control.StateSpace or None
        The python-control system of the linearised period map (sampled loops); None for the
        laws and when read from a file.
    message : str
        ``"stabilised"`` or why not.
    elapsed_s : float
        Wall time.
    options : dict
        The settings used (holds, actuation, gain, periods, ...).
    """

    kind: ClassVar[str] = "control"

    method: str
    model: str
    params: dict
    target: PeriodicOrbit
    open_loop_multipliers: ComplexArray
    closed_loop_multipliers: ComplexArray
    design_multipliers: ComplexArray
    stabilized: bool
    final_distance: float
    control_rms: float
    control_max: float
    gains: Gains
    capture_radius: float | None
    robustness: dict
    run: dict = field(repr=False, compare=False)
    law: Any = field(default=None, repr=False, compare=False)
    statespace: Any = field(default=None, repr=False, compare=False)
    message: str = ""
    elapsed_s: float = 0.0
    options: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Whether the orbit was stabilised (:attr:`stabilized`)."""
        return self.stabilized

    @property
    def signal_label(self) -> str:
        """What the control signal is: ``"δFm (added to Fm = 0.063)"`` or ``"u (control input)"``.

        A parameter actuation (OGY's default ``Fm``; Ott, Grebogi & Yorke 1990) is a
        perturbation added to the parameter's nominal value, not the parameter; the model's
        input ``u`` (a correction force added to the right-hand side, or a law of Wang et al.
        2017) is the signal itself.

        Returns
        -------
        str
            The name, with what it is in parentheses.
        """
        name = (self.gains.get("actuation") if isinstance(self.gains, dict) else None) or "u"
        if name == "u":
            return "u (control input)"
        if name in self.params:
            return f"δ{name} (added to {name} = {float(self.params[name]):.4g})"
        return f"δ{name} (added to {name})"

    def summary(self) -> dict[str, Any]:
        """The CLI's JSON fields.

        Returns
        -------
        dict
            ``method``, ``target`` (the orbit's summary), ``open_loop_multipliers``,
            ``closed_loop_multipliers`` (``[re, im]``), ``stabilized``, ``final_distance``,
            ``control_rms``, ``control_max``.
        """
        c = lambda mu: [[complex(m).real, complex(m).imag] for m in mu]  # noqa: E731
        out = {
            "method": self.method,
            "target": self.target.summary(),
            "open_loop_multipliers": c(self.open_loop_multipliers),
            "closed_loop_multipliers": c(self.closed_loop_multipliers),
            "stabilized": self.stabilized,
            "final_distance": self.final_distance,
            "control_rms": self.control_rms,
            "control_max": self.control_max,
        }
        return jsonable(out)  # plain Python types, no np.float64

    def to_dict(self) -> dict[str, Any]:
        """The stored fields as JSON values (``law`` and ``statespace`` are not stored).

        Returns
        -------
        dict
            Every other field, ``target`` and ``target_orbit`` the orbit's full dict.
        """
        out = super().to_dict()
        for name in _NOT_STORED:
            out.pop(name)
        return out

    def extra_dict(self) -> dict[str, Any]:
        """The target orbit as data under ``target`` and (the 0.1 key) ``target_orbit``.

        Returns
        -------
        dict
            ``target`` and ``target_orbit``.
        """
        orbit = self.target.to_dict()
        return {"target": orbit, "target_orbit": orbit}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "ControlResult":
        """Rebuild a result from ``control.json``'s data.

        Parameters
        ----------
        data : dict
            The stored result.

        Returns
        -------
        ControlResult
            The result (``law`` and ``statespace`` None).
        """
        res = super().from_dict({k: v for k, v in data.items() if k not in _NOT_STORED})
        return dataclasses.replace(
            res,
            final_distance=math.inf if res.final_distance is None else res.final_distance,
            run=_run_from_dict(data.get("run", {})),
        )


def _run_from_dict(run):
    out = dict(run)
    for key in RUN_ARRAYS:
        if key in out:
            out[key] = np.array(out[key], dtype=float)
    if "uncontrolled" in out:
        out["uncontrolled"] = SimulationResult.from_dict(out["uncontrolled"])
    return out
