"""losca: UAV collision avoidance from the line-of-sight angle alone (Cichella et al., 2017).

The names below load on first use (``import losca`` itself loads nothing heavy): numba, pydantic and
the kernels come in with the first ``losca.simulate`` or ``losca.load_scenario``.
"""

from importlib import import_module

from .version import __version__ as __version__

_PUBLIC = {
    "Batch": "losca.flight.engine",
    "fly": "losca.flight.engine",
    "Law": "losca.flight.laws",
    "LawChoice": "losca.flight.laws",
    "Param": "losca.flight.laws",
    "law_names": "losca.flight.laws",
    "make_law": "losca.flight.laws",
    "parse_law": "losca.flight.laws",
    "register_law": "losca.flight.laws",
    "lower_scenario": "losca.flight.lowering",
    "SensorSpec": "losca.flight.sensors",
    "sensor_profile": "losca.flight.sensors",
    "SimulationResult": "losca.flight.sim",
    "simulate": "losca.flight.sim",
    "builtin_ids": "losca.scenarios",
    "load_scenario": "losca.scenarios",
    "LoscaError": "losca.errors",
    "ParameterError": "losca.errors",
    "ScenarioError": "losca.errors",
}

__all__ = sorted([*_PUBLIC, "__version__"])


def __getattr__(name: str):
    if name in _PUBLIC:
        value = getattr(import_module(_PUBLIC[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'losca' has no attribute {name!r}")


def __dir__():
    return __all__
