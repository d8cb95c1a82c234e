"""JSON helpers shared by the CLI and the writers, and the check every output folder passes."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from .errors import LoscaError


def check_output_folder(out: Path) -> None:
    """Refuse ``out`` before anything is written: it must not be a file nor lie under one, and the folder
    (or its nearest existing parent) must be writable."""
    for parent in (out, *out.parents):
        if parent.exists() and not parent.is_dir():
            raise LoscaError(f"--out {out}: {parent} is a file, not a folder; choose another --out")
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not os.access(existing, os.W_OK | os.X_OK):
        raise LoscaError(f"--out {out}: {existing} is not writable")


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
