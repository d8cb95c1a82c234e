"""The error hierarchy. Every message names the field, the constraint and the value."""

import math
import numbers
import os


class LoscaError(Exception):
    """Base class of every error losca raises on purpose."""


class ScenarioError(LoscaError, ValueError):
    """A scenario (file, id or override) is invalid."""


class ParameterError(LoscaError, ValueError):
    """A numeric parameter of an API call is outside its domain."""


class PluginError(LoscaError):
    """An installed ``losca.laws`` entry point does not load or does not register. Not a ValueError: no
    scenario or spec field it is met in is at fault, so a validator passes it on as it is."""


def is_number(value) -> bool:
    """True for a real number (Python's or numpy's); a bool is not one."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_integer(name: str, value, low: int, high: int | None = None, why: str = "") -> int:
    """``value`` as an int if it is an integer (numpy's too; a bool is not) in [low, high] (no upper bound
    where ``high`` is None); otherwise a :class:`ParameterError` naming ``name``, the range and the value,
    then ``why`` (where the bounds come from) if given."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low or (high is not None and value > high):
        bound = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ParameterError(f"{name} must be an integer {bound} (got {value!r}){f': {why}' if why else ''}")
    return int(value)


def check_flag(name: str, value, error: type[LoscaError] = ParameterError) -> bool:
    """``value`` as a bool if it is one (numpy's too); otherwise ``error`` naming ``name``. A string such as
    ``"false"`` or a number is refused rather than read by its truth value."""
    import numpy as np

    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{name} must be True or False (got {type(value).__name__} {value!r})")
    return bool(value)


def check_path(name: str, value, error: type[LoscaError] = ParameterError):
    """``value`` if it is a name or a path (str or os.PathLike); otherwise ``error`` naming ``name``."""
    if not isinstance(value, (str, os.PathLike)):
        raise error(f"{name} must be a name or a path (got {type(value).__name__} {value!r})")
    return value


def check_numbers(name: str, values, low: float, high: float):
    """``values`` (a number or a sequence of them) as a non-empty float array, every one finite in [low,
    high]; otherwise a :class:`ParameterError` naming ``name``, the range and the first value outside it."""
    import numpy as np

    try:
        array = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be numbers in [{low:g}, {high:g}] (got {values!r})") from None
    if array.size == 0 or array.ndim != 1 or isinstance(values, bool):
        raise ParameterError(f"{name} must be one number or a non-empty list of numbers in [{low:g}, {high:g}] (got {values!r})")
    outside = [v for v in array if not (math.isfinite(v) and low <= v <= high)]
    if outside:
        raise ParameterError(f"{name} must lie in [{low:g}, {high:g}] (got {float(outside[0])!r})")
    return array


def check_number(name: str, value, low: float, high: float, unit: str = "", error: type[LoscaError] = ParameterError) -> float:
    """``value`` as a float if it is one finite real number (numpy's too; a bool is not) in [low, high];
    otherwise ``error`` naming ``name``, the range (in ``unit``) and the value."""
    if not (is_number(value) and math.isfinite(value) and low <= value <= high):
        raise error(f"{name} must be a number in [{low:g}, {high:g}]{' ' + unit if unit else ''} (got {value!r})")
    return float(value)
