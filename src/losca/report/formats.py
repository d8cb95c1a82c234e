"""The reference page of the scenario and campaign file formats, generated from the schemas.

``python -m losca.report.formats > docs/files.md`` regenerates it; a test checks that it is current.
"""

from __future__ import annotations

import inspect
import re
import typing

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from ..evaluation.encounters import CampaignSpec
from ..scenarios.schema import Scenario

__all__ = ["reference_markdown"]

_UNITS = {
    "m/s": ("speed", "speed_min", "speed_max", "obstacle_speed"),
    "rad/s": ("turn_rate", "turn_rate_max", "threat_rate"),
    "m": ("x", "y", "range", "acquire_range", "release_range", "safety_distance", "nmac_distance", "collision_distance", "miss_distance", "detection_range",
          "ownship_altitude", "edges", "max_hmd_shift", "max_vmd_shift", "horizontal", "vertical"),
    "s": ("horizon", "time", "t_on", "t_off", "coast_time", "latency_s", "time_to_cpa", "start", "duration"),
    "rad": ("heading", "bearing", "relative_heading"),
    "Hz": ("control_rate", "frame_rate_hz"),
    "deg": ("noise_deg", "bias_deg", "half_fov_deg", "half_vfov_deg", "pan_limit_deg"),
    "deg/s": ("slew_rate_deg_s",),
    "px": ("image_width_px",),
    "frames": ("burst_length",),
}
UNITS = {name: unit for unit, names in _UNITS.items() for name in names}
"""The unit of every dimensioned key (the rest are numbers without a unit, names or tables)."""

_BOUNDS = {"ge": ">=", "gt": ">", "le": "<=", "lt": "<", "min_length": "length >=", "max_length": "length <="}


def _models(annotation) -> list[type[BaseModel]]:
    if inspect.isclass(annotation) and issubclass(annotation, BaseModel):
        return [annotation]
    found = []
    for arg in typing.get_args(annotation):
        found += _models(arg)
    return found


def _type(annotation) -> str:
    text = getattr(annotation, "__name__", None) if inspect.isclass(annotation) else None
    if text is None:
        text = repr(annotation).replace("typing.", "")
    text = re.sub(r"losca\.[\w.]+\.", "", text)
    text = re.sub(r"Annotated\[(\w+), [^\]]*\]", r"\1", text)
    text = text.replace("NoneType", "None").replace("<class '", "").replace("'>", "")
    return text.replace(" | ", " or ")


def _constraints(field) -> str:
    parts = []
    for item in field.metadata:
        for name, symbol in _BOUNDS.items():
            value = getattr(item, name, None)
            if value is not None:
                parts.append(f"{symbol} {value:g}" if isinstance(value, float) else f"{symbol} {value}")
        pattern = getattr(item, "pattern", None)
        if pattern:
            parts.append(f"matches `{pattern}`")
    return ", ".join(parts)


def _default(field) -> str:
    if field.default is PydanticUndefined and field.default_factory is None:
        return "required"
    value = field.default_factory() if field.default_factory is not None else field.default
    if isinstance(value, BaseModel):
        return "(table defaults)"
    if isinstance(value, str):
        return f'`"{value}"`' if value else '`""`'
    return f"`{value!r}`".replace("`True`", "`true`").replace("`False`", "`false`").replace("`None`", "absent")


def _first_paragraph(model) -> str:
    doc = inspect.cleandoc(model.__dict__.get("__doc__") or "")
    return " ".join(doc.split("\n\n")[0].split())


def _section(model, path: str, seen: set, out: list[str]) -> None:
    kind = model.model_fields.get("kind")
    tag = f' (kind = "{typing.get_args(kind.annotation)[0]}")' if kind is not None and typing.get_args(kind.annotation) else ""
    where = f"`[{path}]`" if path else "top level"
    out += [f"### {where}{tag}: {model.__name__}", "", _first_paragraph(model), "", "| key | type | unit | default | constraint |", "|---|---|---|---|---|"]
    children = []
    for name, field in model.model_fields.items():
        unit = UNITS.get(name, "")
        out.append(f"| `{name}` | {_type(field.annotation)} | {unit} | {_default(field)} | {_constraints(field)} |")
        for child in _models(field.annotation):
            children.append((child, f"{path}.{name}" if path else name))
    out.append("")
    for child, child_path in children:
        key = (child, child_path)
        if key not in seen:
            seen.add(key)
            _section(child, child_path, seen, out)


def reference_markdown() -> str:
    """The reference page (Markdown) of scenario files and campaign specs.

    Returns
    -------
    str
    """
    out = [
        "# File formats: scenarios and campaign specs",
        "",
        "Generated from the schemas by `python -m losca.report.formats` (a test checks that this page is current).",
        "TOML, SI units (m, s, rad, m/s, rad/s; degrees only where a key ends in `_deg`). Unknown keys, wrong",
        "types, NaN and inf are errors; every bound below is checked, and a violation is one line naming the",
        "key, the constraint and the value. The built-in files in `src/losca/scenarios/builtin/` and",
        "`src/losca/scenarios/campaigns/` are complete examples. A table whose key is `kind` is one of",
        "several alternatives, chosen by that key.",
        "",
    ]
    for title, model in (("Scenario files (`losca run`, `losca sixdof`)", Scenario), ("Campaign specs (`losca campaign`, `losca compare`)", CampaignSpec)):
        out += [f"## {title}", ""]
        _section(model, "", set(), out)
    return "\n".join(line.rstrip() for line in out).rstrip() + "\n"


if __name__ == "__main__":
    print(reference_markdown(), end="")
