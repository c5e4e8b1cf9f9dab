"""gearctl: nonlinear dynamics and control of gear pairs.

The data flow is one line::

    model file / Python  ->  Model (CasADi symbolic ODE, compiled Functions)
                         ->  algorithms (simulate, ...)  ->  frozen result objects
                         ->  plots, data files, report

Public names are imported lazily so that ``gearctl --version`` and light CLI
commands do not pay for CasADi, SciPy or python-control.
"""

__version__ = "0.1.0"

_LAZY = {
    "Model": "gearctl.model",
    "Parameter": "gearctl.model",
    "State": "gearctl.model",
    "load_model": "gearctl.modelfile",
    "model_from_dict": "gearctl.modelfile",
    "list_models": "gearctl.modelfile",
    "simulate": "gearctl.simulation",
    "find_orbit": "gearctl.orbits",
    "PeriodicOrbit": "gearctl.orbits",
    "Shooting": "gearctl.orbits",
    "Collocation": "gearctl.orbits",
    "NewtonOptions": "gearctl.newton",
    "Floquet": "gearctl.floquet",
    "sweep": "gearctl.sweep",
    "SweepResult": "gearctl.sweep",
    "SimulationResult": "gearctl.simulation",
    "nondimensionalise": "gearctl.scaling",
    "Scales": "gearctl.scaling",
    "GearPair": "gearctl.geometry",
    "BevelPair": "gearctl.geometry",
    "mesh_stiffness": "gearctl.stiffness",
    "MeshStiffness": "gearctl.stiffness",
    "continuation": "gearctl.continuation",
    "ContinuationOptions": "gearctl.continuation",
    "Branch": "gearctl.continuation",
    "load_branch": "gearctl.continuation",
    "cascade": "gearctl.continuation",
    "two_parameter": "gearctl.continuation",
    "waveforms": "gearctl.waveforms",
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
