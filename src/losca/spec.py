"""The base of every schema: strict, frozen pydantic models, and one-line validation errors."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .errors import ScenarioError

__all__ = ["NonNegative", "Positive", "Spec", "validate"]

MAX_SPEED = 1000.0
"""Any speed [m/s]: three times the speed of sound; a larger one is a unit mistake."""
MAX_COORDINATE = 1e7
"""Any position coordinate [m] (10,000 km)."""
MAX_ANGLE = 1e3
"""Any angle [rad]; headings are wrapped, so a larger one is a unit mistake."""
MAX_TURN_RATE = 10.0
"""Any turn rate [rad/s]."""
MAX_DURATION = 1e5
"""Any time or horizon [s] (about 28 h)."""
MAX_CONTROL_RATE = 1e4
"""The control rate [Hz]."""
MAX_RANGE = 1e6
"""Any range or distance [m] (1,000 km)."""
MAX_GAIN = 1e3
"""Any gain of the tracking and attacker laws."""
MAX_STEPS = 10**8
"""Control periods of one run (horizon times control rate)."""

def check_steps(horizon: float, control_rate: float) -> None:
    """Refuse a run of more than :data:`MAX_STEPS` control periods (a ``ValueError`` naming both keys)."""
    steps = horizon * control_rate
    if steps > MAX_STEPS:
        raise ValueError(
            f"simulation.horizon x simulation.control_rate must be at most {MAX_STEPS} control periods"
            f" (got {horizon:g} s x {control_rate:g} Hz = {steps:.3g})"
        )


Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]
Speed = Annotated[float, Field(ge=0, le=MAX_SPEED)]
PositiveSpeed = Annotated[float, Field(gt=0, le=MAX_SPEED)]
Coordinate = Annotated[float, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Angle = Annotated[float, Field(ge=-MAX_ANGLE, le=MAX_ANGLE)]
TurnRate = Annotated[float, Field(ge=-MAX_TURN_RATE, le=MAX_TURN_RATE)]
TurnRateBound = Annotated[float, Field(gt=0, le=MAX_TURN_RATE)]
Time = Annotated[float, Field(ge=0, le=MAX_DURATION)]
Duration = Annotated[float, Field(gt=0, le=MAX_DURATION)]
Range = Annotated[float, Field(gt=0, le=MAX_RANGE)]
Distance = Annotated[float, Field(ge=0, le=MAX_RANGE)]
Gain = Annotated[float, Field(gt=0, le=MAX_GAIN)]
ControlRate = Annotated[float, Field(gt=0, le=MAX_CONTROL_RATE)]


class Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


_TAGS = {
    "straight", "virtual-target", "static", "turn-schedule", "attacker", "time", "detection",
    "random-turns", "pursuer", "constant", "uniform", "normal",
}  # fmt: skip
_PREFIX = "Value error, "


def _location(error: dict) -> str:
    parts = [
        str(p) for p in error["loc"]
        if p not in _TAGS and p not in ("float", "int", "bool", "str", "constrained-float") and "[" not in str(p) and not str(p)[:1].isupper()
    ]  # fmt: skip
    return ".".join(parts)


def _constraint(error: dict) -> str:
    kind = error["type"]
    if kind == "string_pattern_mismatch":
        return f"must match {error['ctx']['pattern']} (a lowercase name ending in a version, like 'my-case-v1')"
    message = error["msg"].replace("Input should be", "must be")
    return message[0].lower() + message[1:]


def _describe(errors: list[dict]) -> str:
    first = errors[0]
    mismatch = ("_type", "literal_error")
    specific = [e for e in errors if not e["type"].endswith(mismatch) and len(e["loc"]) > len(first["loc"]) - 1]
    if first["type"].endswith(mismatch) and specific:
        first = specific[0]  # a table given for a union: report what is wrong inside it, not that it is no string
    loc = _location(first)
    kind = first["type"]
    if kind == "value_error":
        message = first["msg"].removeprefix(_PREFIX)
        return message if not loc or message.startswith(loc.split(".")[0]) else f"{loc}: {message}"
    if kind == "extra_forbidden":
        return f"{loc}: unknown key (got {first['input']!r})"
    if kind == "missing":
        return f"{loc}: required key is missing"
    if kind == "union_tag_invalid":
        return f"{loc}.kind must be one of {first['ctx']['expected_tags']} (got {first['ctx']['tag']!r})"
    if kind == "union_tag_not_found":
        return f"{loc}.kind: required key is missing"
    alternatives = [_constraint(e) for e in errors if _location(e) == loc]
    return f"{loc} {' or '.join(dict.fromkeys(alternatives))} (got {first['input']!r})"


def validate(model: type[BaseModel], data: dict, source: str):
    """Validate a parsed TOML document against ``model``; raise :class:`ScenarioError` with one line."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(f"{source}: {_describe(exc.errors(include_url=False))}") from None
