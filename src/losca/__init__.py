"""losca: UAV collision avoidance from the line-of-sight angle alone (Cichella et al., 2017)."""

from .errors import LoscaError, ParameterError, ScenarioError
from .flight.engine import Batch, fly
from .flight.laws import Law, LawChoice, Param, law_names, make_law, parse_law, register_law
from .flight.lowering import lower_scenario
from .flight.sensors import SensorSpec, sensor_profile
from .flight.sim import SimulationResult, simulate
from .scenarios import builtin_ids, load_scenario
from .version import __version__

__all__ = [
    "Batch",
    "Law",
    "LawChoice",
    "LoscaError",
    "Param",
    "ParameterError",
    "ScenarioError",
    "SensorSpec",
    "SimulationResult",
    "__version__",
    "builtin_ids",
    "fly",
    "law_names",
    "load_scenario",
    "lower_scenario",
    "make_law",
    "parse_law",
    "register_law",
    "sensor_profile",
    "simulate",
]
