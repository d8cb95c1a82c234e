"""losca: UAV collision avoidance from the line-of-sight angle alone (Cichella et al., 2017)."""

__version__ = "0.2.0"

from .errors import LoscaError, ParameterError, ScenarioError  # noqa: E402
from .flight.engine import Batch, fly  # noqa: E402
from .flight.laws import Law, LawChoice, Param, law_names, make_law, parse_law, register_law  # noqa: E402
from .flight.lowering import lower_scenario  # noqa: E402
from .flight.sensors import SensorSpec, sensor_profile  # noqa: E402
from .flight.sim import SimulationResult, simulate  # noqa: E402
from .scenarios import builtin_ids, load_scenario  # noqa: E402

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
