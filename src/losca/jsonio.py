"""JSON helpers shared by the CLI and the writers."""

from __future__ import annotations

import json
import math
from pathlib import Path


def json_ready(value):
    """Replace non-finite floats by None (strict JSON) in nested dicts and lists."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value) -> str:
    return json.dumps(json_ready(value), indent=2)


def write_json(path: Path, value) -> Path:
    path.write_text(dumps(value) + "\n", encoding="utf-8")
    return path
