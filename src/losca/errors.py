"""The error hierarchy. Every message names the field, the constraint and the value."""

import numbers


class LoscaError(Exception):
    """Base class of every error losca raises on purpose."""


class ScenarioError(LoscaError, ValueError):
    """A scenario (file, id or override) is invalid."""


class ParameterError(LoscaError, ValueError):
    """A numeric parameter of an API call is outside its domain."""


def check_integer(name: str, value, low: int, high: int | None = None) -> int:
    """``value`` as an int if it is an integer (numpy's too; a bool is not) in [low, high] (no upper bound
    where ``high`` is None); otherwise a :class:`ParameterError` naming ``name``, the range and the value."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low or (high is not None and value > high):
        bound = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ParameterError(f"{name} must be an integer {bound} (got {value!r})")
    return int(value)
