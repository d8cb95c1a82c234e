"""losca: UAV collision avoidance from the line-of-sight angle alone (Cichella et al., 2017)."""

from .errors import LoscaError, ParameterError, ScenarioError
from .scenarios import builtin_ids, load_scenario
from .sim import SimulationResult, build_problem, simulate

__version__ = "0.1.0"

__all__ = [
    "LoscaError",
    "ParameterError",
    "ScenarioError",
    "SimulationResult",
    "__version__",
    "build_problem",
    "builtin_ids",
    "load_scenario",
    "simulate",
]
