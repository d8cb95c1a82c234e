"""The registry of avoidance laws: the LOS-only family and the FULL-INFORMATION baselines.

Every LOS-only law runs on one interface (time, heading, measured bearings in; turn-rate command out);
see :func:`losca.core.laws.los_command`. Baselines marked ``full_info`` read the true relative position
and velocity (:mod:`losca.core.baselines`) and exist for comparison only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .core import layout as L
from .errors import ScenarioError

__all__ = ["LAWS", "LawChoice", "LawInfo", "apply_law", "parse_law", "parse_laws"]

POLICIES = {"fixed": L.SIDE_FIXED, "shortest": L.SIDE_SHORTEST, "pass-behind": L.SIDE_PASS_BEHIND}
SIDES = {"left": 1.0, "right": -1.0}


@dataclass(frozen=True)
class Param:
    default: float | str
    low: float | None = None
    high: float | None = None
    unit: str = ""
    doc: str = ""
    choices: tuple[str, ...] = ()


@dataclass(frozen=True)
class LawInfo:
    name: str
    code: int
    full_info: bool
    description: str
    params: dict[str, Param] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "full_info": self.full_info,
            "description": self.description,
            "params": {
                k: {"default": v.default, "low": v.low, "high": v.high, "unit": v.unit, "doc": v.doc, "choices": list(v.choices)}
                for k, v in self.params.items()
            },
        }


_K = Param(1.1, 1e-6, 100.0, "1/s", "gain k of Eq. (7)")
_TAU = Param(0.5, 0.0, 60.0, "s", "time constant of the bearing-rate filter")
_POLICY = Param("fixed", unit="", doc="side at activation: fixed, shortest turn, or pass-behind (sign of lambda_dot)", choices=tuple(POLICIES))
_SIDE = Param("left", doc="side of the fixed policy (obstacle kept on the left or right)", choices=tuple(SIDES))
_BETA = Param(0.7, 0.0, 1.5, "rad", "bias beta: eta_s is driven to -s beta, so the range opens (static obstacle)")
_PROTECT = Param(150.0, 1.0, 1e4, "m", "protected radius")
_HGAIN = Param(1.0, 1e-3, 100.0, "1/s", "heading-error gain")

LAWS: dict[str, LawInfo] = {
    info.name: info
    for info in (
        LawInfo("none", L.LAW_NONE, True, "no avoidance (baseline)"),
        LawInfo("paper", L.LAW_PAPER, False, "omega_ca = -k eta, Eq. (7): obstacle kept on the left", {"k": _K, "tau": _TAU}),
        LawInfo(
            "mirrored", L.LAW_PAPER, False, "omega_ca = -k eta_s with the side chosen at activation",
            {"k": _K, "policy": Param("shortest", doc=_POLICY.doc, choices=tuple(POLICIES)), "side": Param("right", doc=_SIDE.doc, choices=tuple(SIDES)), "tau": _TAU},
        ),
        LawInfo(
            "biased", L.LAW_BIASED, False, "omega_ca = -k (eta_s + s beta): tangent flight tilted outward by beta",
            {"k": _K, "beta": _BETA, "policy": _POLICY, "side": _SIDE, "tau": _TAU},
        ),
        LawInfo(
            "adaptive", L.LAW_ADAPTIVE, False,
            "biased, with beta (1 + gain exp(-|lambda_dot|/rate)): more outward tilt on a near-constant bearing",
            {
                "k": _K, "beta": Param(0.3, 0.0, 1.5, "rad", "base bias"), "gain": Param(1.0, 0.0, 20.0, "", "bias boost"),
                "rate": Param(0.01, 1e-6, 1.0, "rad/s", "bearing-rate scale"), "policy": _POLICY, "side": _SIDE, "tau": _TAU,
            },
        ),
        LawInfo("velocity-obstacle", L.LAW_VELOCITY_OBSTACLE, True, "collision-cone heading choice (TRUE relative state)", {"protect_radius": _PROTECT, "heading_gain": _HGAIN}),
        LawInfo("mvp", L.LAW_MVP, True, "modified voltage potential, heading only, as BlueSky (TRUE relative state)", {"protect_radius": _PROTECT, "heading_gain": _HGAIN}),
    )
}  # fmt: skip


@dataclass(frozen=True)
class LawChoice:
    """A law with its parameters, validated."""

    name: str
    params: dict

    @property
    def info(self) -> LawInfo:
        return LAWS[self.name]

    @property
    def label(self) -> str:
        changed = {k: v for k, v in self.params.items() if v != self.info.params[k].default}
        return self.name + "".join(f":{k}={v}" for k, v in changed.items())


def make_law(name: str, **params) -> LawChoice:
    if name not in LAWS:
        raise ScenarioError(f"unknown law {name!r}: choose one of {', '.join(LAWS)} (see `losca laws`)")
    info = LAWS[name]
    values = {k: v.default for k, v in info.params.items()}
    for key, value in params.items():
        if key not in info.params:
            raise ScenarioError(f"law {name!r} has no parameter {key!r} (has: {', '.join(info.params) or 'none'})")
        spec = info.params[key]
        if spec.choices:
            if value not in spec.choices:
                raise ScenarioError(f"law {name}.{key} must be one of {', '.join(spec.choices)} (got {value!r})")
        else:
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ScenarioError(f"law {name}.{key} must be a number (got {value!r})") from None
            if not math.isfinite(value) or not spec.low <= value <= spec.high:
                raise ScenarioError(f"law {name}.{key} must lie in [{spec.low:g}, {spec.high:g}] {spec.unit} (got {value!r})")
        values[key] = value
    return LawChoice(name, values)


def parse_law(text: str) -> LawChoice:
    """``name`` or ``name:key=value:key=value`` (e.g. ``biased:beta=0.4:policy=shortest``)."""
    name, *pairs = text.strip().split(":")
    params = {}
    for pair in pairs:
        if "=" not in pair:
            raise ScenarioError(f"law parameter {pair!r} must read key=value (in {text!r})")
        key, value = pair.split("=", 1)
        params[key.strip()] = value.strip()
    return make_law(name.strip(), **params)


def parse_laws(text: str) -> list[LawChoice]:
    """Comma-separated laws; ``all`` is every registered law with its defaults."""
    if text.strip() == "all":
        return [make_law(name) for name in LAWS]
    laws = [parse_law(part) for part in text.split(",") if part.strip()]
    if not laws:
        raise ScenarioError("--laws must name at least one law (see `losca laws`)")
    return laws


def apply_law(p: np.ndarray, law: LawChoice) -> None:
    """Write the law's code and parameters into the parameter rows ``p`` (1-D or 2-D)."""
    v = law.params
    p[..., L.P_LAW] = law.info.code
    if law.info.full_info:
        p[..., L.P_PROTECT_RADIUS] = v.get("protect_radius", 0.0)
        p[..., L.P_HEADING_GAIN] = v.get("heading_gain", 0.0)
        return
    p[..., L.P_K] = v["k"]
    p[..., L.P_RATE_TAU] = v["tau"]
    p[..., L.P_BETA] = v.get("beta", 0.0)
    p[..., L.P_ADAPT_GAIN] = v.get("gain", 0.0)
    p[..., L.P_ADAPT_RATE] = v.get("rate", 1.0)
    p[..., L.P_SIDE] = SIDES[v.get("side", "left")]
    p[..., L.P_SIDE_POLICY] = POLICIES[v.get("policy", "fixed")]
