"""gearctl: nonlinear dynamics and control of gear pairs.

The data flow is one line, and the folders follow it::

    model/  (Model, model files, waveforms, derivation, exports)     gears/ (geometry, stiffness)
      -> engine/  (the model compiled once: the event-exact RK4 period maps and tangents)
      -> simulation, orbits/, bifurcation/, sweeps/, linear/, feedback/  (the algorithms)
      -> results (frozen dataclasses: to_dict, save, gearctl.load)
      -> plots/, report, cli/

Public names are imported lazily so that ``gearctl --version`` and light CLI
commands do not pay for CasADi, SciPy or python-control.
"""

__version__ = "0.1.0"

_LAZY = {
    "Model": "gearctl.model.core",
    "Parameter": "gearctl.model.core",
    "State": "gearctl.model.core",
    "load_model": "gearctl.model.files",
    "model_from_dict": "gearctl.model.files",
    "list_models": "gearctl.model.files",
    "simulate": "gearctl.simulation",
    "find_orbit": "gearctl.orbits",
    "PeriodicOrbit": "gearctl.orbits",
    "Shooting": "gearctl.orbits",
    "Collocation": "gearctl.orbits",
    "HarmonicBalance": "gearctl.orbits",
    "NewtonOptions": "gearctl.orbits.newton",
    "Floquet": "gearctl.orbits.floquet",
    "sweep": "gearctl.sweeps",
    "SweepResult": "gearctl.sweeps",
    "basins": "gearctl.global_dynamics",
    "attractors": "gearctl.global_dynamics",
    "BasinResult": "gearctl.global_dynamics",
    "Attractor": "gearctl.global_dynamics",
    "parameter_map": "gearctl.global_dynamics",
    "ParameterMap": "gearctl.global_dynamics",
    "SimulationResult": "gearctl.simulation",
    "nondimensionalise": "gearctl.model.scaling",
    "Scales": "gearctl.model.scaling",
    "GearPair": "gearctl.gears.geometry",
    "BevelPair": "gearctl.gears.geometry",
    "mesh_stiffness": "gearctl.gears.stiffness",
    "MeshStiffness": "gearctl.gears.stiffness",
    "continuation": "gearctl.bifurcation",
    "ContinuationOptions": "gearctl.bifurcation",
    "Branch": "gearctl.bifurcation",
    "load_branch": "gearctl.bifurcation",
    "cascade": "gearctl.bifurcation",
    "two_parameter": "gearctl.bifurcation",
    "waveforms": "gearctl.model.waveforms",
    "load": "gearctl.io",
    "Result": "gearctl.results",
    "GearctlError": "gearctl.errors",
    "InputError": "gearctl.errors",
    "NumericalError": "gearctl.errors",
    "stabilise": "gearctl.feedback",
    "ControlResult": "gearctl.feedback",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        import importlib

        module = importlib.import_module(_LAZY[name])
        return module if name == "waveforms" else getattr(module, name)
    raise AttributeError(f"module 'gearctl' has no attribute {name!r}")
