"""The base of every schema: strict, frozen pydantic models, and one-line validation errors."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .errors import ScenarioError

__all__ = ["NonNegative", "Positive", "Spec", "validate"]

Positive = Annotated[float, Field(gt=0)]
NonNegative = Annotated[float, Field(ge=0)]


class Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True, allow_inf_nan=False)


_TAGS = {
    "straight", "virtual-target", "static", "turn-schedule", "attacker", "time", "detection",
    "random-turns", "pursuer", "constant", "uniform", "normal",
}  # fmt: skip
_PREFIX = "Value error, "


def _location(error: dict) -> str:
    parts = [str(p) for p in error["loc"] if p not in _TAGS and p not in ("float", "int", "bool", "str") and "[" not in str(p)]
    return ".".join(parts)


def _constraint(error: dict) -> str:
    kind = error["type"]
    if kind == "string_pattern_mismatch":
        return f"must match {error['ctx']['pattern']} (a lowercase name ending in a version, like 'my-case-v1')"
    message = error["msg"].replace("Input should be", "must be")
    return message[0].lower() + message[1:]


def _describe(errors: list[dict]) -> str:
    first = errors[0]
    loc = _location(first)
    kind = first["type"]
    if kind == "value_error":
        return first["msg"].removeprefix(_PREFIX)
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
