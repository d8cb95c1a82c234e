"""Choosing a law's parameters on design specs, judging them on held-out ones (``losca tune``).

The design specs are the encounter sets laws may be tuned on; the held-out specs were written before
any tuning and are only ever reported on. :func:`tune` draws candidate points in the given parameter
box (seeded, plus the law's defaults), flies them all on the same draws of every design spec (common
random numbers, one :func:`~losca.evaluation.compare.compare_laws` call per spec, with the paper law as
the reference), keeps the Pareto front of (risk ratio, mean extra path), picks the front's lowest risk
ratio whose extra path stays within ``max_path_ratio`` times the paper law's, and reports that point on
the held-out specs.

Across several design specs the risk ratio of a point is the geometric mean of its risk ratios (each
floored at 1 / (2 x the spec's unavoided NMAC count), so that a spec where it reaches 0 still ranks),
and its extra path the mean of its mean extra paths.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from ..core import libm
from ..errors import ParameterError, check_integer, check_number
from ..flight.laws import LawChoice, get_law, make_law
from ..reprs import compact_repr
from ..seeds import generator
from .compare import compare_laws
from .encounters import load_campaign_spec

__all__ = ["DESIGN_SPECS", "HELD_OUT_SPECS", "TuneResult", "parse_box", "tune"]

DESIGN_SPECS = ("straight-line-v1", "manoeuvring-v1", "multi-intruder-design-v1", "fast-traffic-design-v1")
"""The specs laws are designed and tuned on."""
HELD_OUT_SPECS = ("near-miss-v1", "crossing-v1", "multi-intruder-v1", "mitll-fwse-v1", "mitll-fwme-v1", "mitll-rotorcraft-v1", "mitll-uncor-v1")
"""Specs written before any tuning; reported on, never tuned on."""
TUNE_KEY = 0x7E
"""Spawn-key entry of the candidate points' stream."""


def parse_box(law: str, items: list[str]) -> dict[str, tuple[float, float]]:
    """``NAME=LOW:HIGH`` strings as a parameter box of ``law``, each within the parameter's bounds."""
    declared = get_law(law).params
    box = {}
    for item in items:
        name, _, bounds = item.partition("=")
        low_text, _, high_text = bounds.partition(":")
        if name not in declared:
            raise ParameterError(f"--param {item!r}: law {law} has no parameter {name!r} (it has {', '.join(declared) or 'none'})")
        spec = declared[name]
        if spec.choices:
            raise ParameterError(f"--param {item!r}: {name} is a choice parameter; tune numeric parameters only")
        try:
            low, high = float(low_text), float(high_text)
        except ValueError:
            raise ParameterError(f"--param {item!r} must read NAME=LOW:HIGH with numbers") from None
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ParameterError(f"--param {item!r}: LOW must be below HIGH, both finite")
        if (spec.low is not None and low < spec.low) or (spec.high is not None and high > spec.high):
            raise ParameterError(f"--param {item!r}: {name} must stay within [{spec.low:g}, {spec.high:g}] {spec.unit}".rstrip())
        if name in box:
            raise ParameterError(f"--param names {name} twice")
        box[name] = (low, high)
    if not box:
        raise ParameterError("give at least one --param NAME=LOW:HIGH to search")
    return box


@dataclass(frozen=True)
class TuneResult:
    """What :func:`tune` found.

    Attributes
    ----------
    points : list of dict
        Every candidate: ``law`` (label), ``params``, per design spec ``risk_ratio``, ``risk_ratio_ci``,
        ``induced_nmac``, ``extra_path_length_mean`` [m]; the aggregates ``risk_ratio`` and
        ``extra_path_length_mean``; ``pareto`` (on the front).
    reference : dict
        The paper law's figures on the design specs (same keys).
    chosen : dict
        The chosen point.
    held_out : dict
        Per held-out spec, the compare summaries of the chosen point, the law at its defaults and the paper law.
    """

    __repr__ = compact_repr

    points: list
    reference: dict
    chosen: dict
    held_out: dict

    def to_dict(self) -> dict:
        return {"points": self.points, "reference": self.reference, "chosen": self.chosen, "held_out": self.held_out}


def _aggregate(per_spec: dict, floors: dict) -> tuple[float, float]:
    rr = [max(v["risk_ratio"], floors[s]) for s, v in per_spec.items()]
    if any(not math.isfinite(r) for r in rr):
        return math.nan, math.nan
    return math.exp(float(np.mean(libm.log(rr)))), float(np.mean([v["extra_path_length_mean"] for v in per_spec.values()]))


def _pareto(points: list[dict]) -> None:
    for p in points:
        p["pareto"] = not any(
            q is not p
            and q["risk_ratio"] <= p["risk_ratio"]
            and q["extra_path_length_mean"] <= p["extra_path_length_mean"]
            and (q["risk_ratio"] < p["risk_ratio"] or q["extra_path_length_mean"] < p["extra_path_length_mean"])
            for q in points
        )


def tune(
    law: str,
    box: dict[str, tuple[float, float]],
    design: list[str],
    held_out: list[str],
    n: int,
    points: int,
    seed: int,
    sensor=None,
    max_path_ratio: float = 1.3,
    threads: int | None = None,
    progress=None,
) -> TuneResult:
    """Search ``law``'s parameters in ``box`` on the ``design`` specs; report the choice on ``held_out``.

    Parameters
    ----------
    law : str
        A registered law.
    box : dict
        Parameter name -> (low, high), in the parameter's unit (:func:`parse_box`).
    design, held_out : list of str
        Spec ids or paths; a held-out spec (:data:`HELD_OUT_SPECS`) cannot be a design spec, and no spec
        can be both (by id, whatever the path).
    n : int
        Paired encounters per spec.
    points : int
        Candidate points drawn uniformly in the box (the law's defaults are added), 1 to 256.
    seed : int
        Seed of the draws and of the candidate points.
    sensor : SensorSpec, optional
        Overrides every spec's sensor.
    max_path_ratio : float
        The chosen point's mean extra path may be at most this times the paper law's.
    progress : callable, optional
        Called with the fraction done.

    Returns
    -------
    TuneResult
    """
    get_law(law)
    for name, specs in (("design", design), ("held_out", held_out)):
        if not isinstance(specs, (list, tuple)) or not all(isinstance(spec, (str, os.PathLike)) for spec in specs):
            raise ParameterError(f"{name} must be a list of spec ids or paths (got {specs!r})")
    if not isinstance(box, dict) or not box or not all(isinstance(b, (tuple, list)) and len(b) == 2 for b in box.values()):
        raise ParameterError(f"box must map parameter names to (low, high), as parse_box gives it (got {box!r})")
    for name, (low, high) in box.items():
        if check_number(f"box[{name!r}] low", low, -math.inf, math.inf) >= check_number(f"box[{name!r}] high", high, -math.inf, math.inf):
            raise ParameterError(f"box[{name!r}]: low must be below high (got {low!r} >= {high!r})")
    leaked = [s for s in design if s in HELD_OUT_SPECS]
    if leaked:
        raise ParameterError(f"--design {leaked[0]} is a held-out spec: it is kept for reporting; tune on {', '.join(DESIGN_SPECS)} or your own specs")
    if not design:
        raise ParameterError(f"name at least one --design spec (for example {DESIGN_SPECS[0]})")
    design_specs = [load_campaign_spec(spec_id) for spec_id in design]
    held_out_specs = [load_campaign_spec(spec_id) for spec_id in held_out]
    for flag, specs in (("--design", design_specs), ("--held-out", held_out_specs)):
        ids = [spec.id for spec in specs]
        twice = next((spec_id for spec_id in ids if ids.count(spec_id) > 1), None)
        if twice is not None:
            raise ParameterError(f"{flag} {twice} is given twice: each spec counts once; name it once")
    tuned_on = {spec.id for spec in design_specs}
    reused = [spec.id for spec in held_out_specs if spec.id in tuned_on]
    if reused:
        raise ParameterError(
            f"--held-out {reused[0]} is also a --design spec: a held-out result must come from encounters the search"
            " did not see; drop it from one of the two"
        )
    check_integer("points", points, 1, 256)
    check_integer("n", n, 1)
    rng = generator(seed, TUNE_KEY)
    names = list(box)
    raw = rng.uniform([box[k][0] for k in names], [box[k][1] for k in names], (points, len(names)))
    candidates: dict[str, LawChoice] = {}
    default = make_law(law)
    candidates[default.label] = default
    for row in raw:
        choice = make_law(law, **{k: float(f"{v:.4g}") for k, v in zip(names, row)})
        candidates.setdefault(choice.label, choice)
    reference = make_law("paper")
    flown = [reference, *[c for c in candidates.values() if c.label != reference.label]]
    total = len(design) + len(held_out)
    results: dict[str, dict] = {}
    floors = {}
    for i, spec in enumerate(design_specs):
        out = compare_laws(spec, flown, sensor, n, seed, threads)
        results[spec.id] = {r.law: r.summary for r in out}
        floors[spec.id] = 1.0 / (2.0 * max(results[spec.id][reference.label]["nmac_without"], 1.0))
        if progress:
            progress((i + 1) / total)

    def figures(label: str) -> dict:
        per_spec = {
            s: {k: results[s][label][k] for k in ("risk_ratio", "risk_ratio_ci", "induced_nmac", "extra_path_length_mean")} for s in results
        }
        rr, path = _aggregate(per_spec, floors)
        return {"law": label, "params": candidates[label].params if label in candidates else reference.params, "specs": per_spec,
                "risk_ratio": rr, "extra_path_length_mean": path}  # fmt: skip

    table = [figures(label) for label in candidates]
    table = [p for p in table if math.isfinite(p["risk_ratio"])]
    _pareto(table)
    ref = figures(reference.label)
    allowed = [p for p in table if p["pareto"] and p["extra_path_length_mean"] <= max_path_ratio * ref["extra_path_length_mean"]]
    pool = allowed or [p for p in table if p["pareto"]]
    chosen = min(pool, key=lambda p: (p["risk_ratio"], p["extra_path_length_mean"]))
    chosen = {**chosen, "within_path_limit": bool(allowed)}
    report = {}
    judged = [reference, default] + ([candidates[chosen["law"]]] if chosen["law"] != default.label else [])
    judged = list({c.label: c for c in judged}.values())
    for j, spec in enumerate(held_out_specs):
        report[spec.id] = {r.law: r.summary for r in compare_laws(spec, judged, sensor, n, seed, threads)}
        if progress:
            progress((len(design) + j + 1) / total)
    return TuneResult(table, ref, chosen, report)
