"""Short reprs for the result objects a notebook shows: what they are and their headline figures, not every
array and table they hold (a campaign's result had a repr of 50,000 characters, a batch's 52,000)."""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from .spec import Spec

HEADLINE = ("encounters", "risk_ratio", "risk_ratio_ci", "induced_nmac")
"""The entries of a risk estimate's dict (``summary``, ``bound``) that a short repr keeps."""


def _short(value) -> str:
    if isinstance(value, np.ndarray):
        return f"array(shape={value.shape}, dtype={value.dtype})"
    if isinstance(value, Spec) and hasattr(value, "id"):
        return f"{type(value).__name__}(id={value.id!r}, ...)"
    if isinstance(value, dict) and value and all(isinstance(v, np.ndarray) for v in value.values()):
        shapes = {v.shape for v in value.values()}
        return f"{{{len(value)} arrays of shape {shapes.pop()}}}" if len(shapes) == 1 else f"{{{len(value)} arrays}}"
    kept = [key for key in HEADLINE if isinstance(value, dict) and key in value]
    if kept:
        shown = ", ".join(f"{key!r}: {value[key]!r}" for key in kept)
        return "{" + shown + (", ..." if len(value) > len(kept) else "") + "}"
    if isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
        if len(value) <= 2:
            return "{" + ", ".join(f"{key!r}: {_short(v)}" for key, v in value.items()) + "}"
        return "{" + ", ".join(f"{key!r}: {{...}}" for key in list(value)[:2]) + f", ... ({len(value)} entries)}}"
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        return f"[{len(value)} dicts]"
    return repr(value)


def compact_repr(self) -> str:
    """A dataclass's repr with every field shortened: an array as its shape and dtype, a spec as its id, a
    dict of arrays as their count and shape, a risk estimate as its headline (``encounters``,
    ``risk_ratio``, ``risk_ratio_ci``, ``induced_nmac``, then ``...``), a dict of more than two dicts
    as its first two keys and its length, a list of dicts as its length."""
    shown = ", ".join(f"{f.name}={_short(getattr(self, f.name))}" for f in fields(self) if f.repr)
    return f"{type(self).__name__}({shown})"
