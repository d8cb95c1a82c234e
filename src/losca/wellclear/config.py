"""DAIDALUS configuration files (``key = value [unit]``): the alerters, their levels and detectors.

Values are converted to SI on reading. Only the detection and alerting parameters are interpreted
(lookahead time, M-of-N, hysteresis, persistence, corrective region, alerters); the bands parameters
of a DAIDALUS file are read and kept but play no part in well-clear detection.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path

from ..errors import LoscaError, check_path

__all__ = ["UNITS", "Alerter", "Configuration", "Detector", "Level", "WellClearError", "builtin_configurations", "load_configuration", "parse_configuration"]

UNITS = {
    "": 1.0, "none": 1.0, "unitless": 1.0, "unspecified": 1.0,
    "m": 1.0, "km": 1000.0, "ft": 0.3048, "nmi": 1852.0, "NM": 1852.0, "mi": 1609.344,
    "s": 1.0, "min": 60.0, "h": 3600.0, "hr": 3600.0,
    "m/s": 1.0, "knot": 1852.0 / 3600.0, "kn": 1852.0 / 3600.0, "kts": 1852.0 / 3600.0, "fpm": 0.3048 / 60.0,
    "ft/min": 0.3048 / 60.0, "km/h": 1000.0 / 3600.0, "nmi/s": 1852.0, "m/s^2": 1.0, "G": 9.80665,
    "deg": math.pi / 180.0, "rad": 1.0, "deg/s": math.pi / 180.0, "rad/s": 1.0,
}  # fmt: skip
"""Unit names accepted in brackets, and their SI factors."""

DETECTORS = ("WCV_TAUMOD", "WCV_TCPA", "WCV_TAUMOD_SUM")

BUILTIN = {"DO_365B_no_SUM": "DO_365B_no_SUM.conf", "DO_365B_SUM": "DO_365B_SUM.conf"}
"""Bundled DAIDALUS v2.0.4 configurations (NASA Open Source Agreement v1.3, ``wellclear/data``)."""


class WellClearError(LoscaError, ValueError):
    """A DAIDALUS configuration or scenario file is malformed or asks for what losca does not do."""


@dataclass(frozen=True)
class Detector:
    """A well-clear detector: kind (WCV_TAUMOD, WCV_TCPA or WCV_TAUMOD_SUM) and thresholds DTHR [m],
    ZTHR [m], TTHR [s], TCOA [s]."""

    kind: str
    dthr: float
    zthr: float
    tthr: float
    tcoa: float


@dataclass(frozen=True)
class Level:
    """One alert level: bands region, alerting and early alerting times [s], detector."""

    region: str
    alerting_time: float
    early_alerting_time: float
    detector: Detector


@dataclass(frozen=True)
class Alerter:
    """A named alerter: its levels, lowest first."""

    name: str
    levels: tuple[Level, ...]


@dataclass(frozen=True)
class Configuration:
    """The detection and alerting parameters of a DAIDALUS configuration (SI).

    Attributes
    ----------
    lookahead_time, hysteresis_time, persistence_time : float
        [s].
    alerting_m, alerting_n : int
        The M-of-N filter.
    corrective_region : str
        The bands region of the corrective level.
    alerters : tuple of Alerter
        In file order (an aircraft's ``alerter`` is a 1-based index into them).
    horizontal_nmac, vertical_nmac : float
        The NMAC volume [m].
    values : dict
        Every key of the file, converted to SI where it has a unit.
    """

    lookahead_time: float
    hysteresis_time: float
    persistence_time: float
    alerting_m: int
    alerting_n: int
    corrective_region: str
    alerters: tuple[Alerter, ...]
    horizontal_nmac: float
    vertical_nmac: float
    values: dict

    def corrective_detector(self, alerter: int = 1) -> Detector:
        """The detector of the corrective level of ``alerter`` (1-based)."""
        for level in self.alerters[alerter - 1].levels:
            if level.region == self.corrective_region:
                return level.detector
        raise WellClearError(f"alerter {self.alerters[alerter - 1].name} has no level in corrective_region {self.corrective_region}")

    def uses_sum(self) -> bool:
        return any(level.detector.kind.endswith("_SUM") for a in self.alerters for level in a.levels)


def builtin_configurations() -> list[str]:
    return sorted(BUILTIN)


_LINE = re.compile(r"^\s*([A-Za-z0-9_]+)\s*=\s*(.*?)\s*(?:\[\s*([^\]]*?)\s*\])?\s*$")


def parse_values(lines, name: str) -> dict:
    """``key = value [unit]`` lines (``#`` comments and blanks skipped) as a dict; numbers in SI."""
    values = {}
    for number, raw in enumerate(lines, 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        match = _LINE.match(line)
        if not match:
            raise WellClearError(f"{name}:{number}: expected 'key = value [unit]' (got {raw.strip()!r})")
        key, text, unit = match.group(1), match.group(2), match.group(3)
        if unit is not None and unit not in UNITS:
            raise WellClearError(f"{name}:{number}: {key}: unknown unit [{unit}] (known: {', '.join(u for u in UNITS if u)})")
        try:
            value: object = float(text) * UNITS[unit or ""]
        except ValueError:
            if unit:
                raise WellClearError(f"{name}:{number}: {key} must be a number with unit [{unit}] (got {text!r})") from None
            value = text
        values[key] = value
    return values


def _number(values: dict, key: str, name: str, low: float = 0.0, default: float | None = None) -> float:
    if key not in values and default is None:
        raise WellClearError(f"{name}: missing {key}")
    value = values.get(key, default)
    if not isinstance(value, float) or not math.isfinite(value) or value < low:
        raise WellClearError(f"{name}: {key} must be a finite number >= {low:g} (got {value!r})")
    return value


REGIONS = ("NONE", "FAR", "MID", "NEAR")
"""The bands' regions an alert level (and ``corrective_region``) may name."""


def _region(values: dict, key: str, default: str, name: str) -> str:
    region = values.get(key, default)
    if region not in REGIONS:
        raise WellClearError(f"{name}: {key} must be one of {', '.join(REGIONS)} (got {region!r})")
    return region


def _alerter_names(values: dict) -> list[str]:
    return [a.strip() for a in str(values.get("alerters", "")).split(",") if a.strip()]


@cache
def daidalus_keys() -> frozenset[str]:
    """The keys of a DAIDALUS v2 configuration that belong to no alerter: those of the bundled
    ``DO_365B_no_SUM`` (DAIDALUS writes every one of them; the other configurations of DAIDALUS v2.0.4
    hold the same 65)."""
    text = resources.files("losca.wellclear").joinpath("data", BUILTIN["DO_365B_no_SUM"]).read_text(encoding="utf-8")
    values = parse_values(text.splitlines(), "DO_365B_no_SUM")
    return frozenset(key for key in values if not any(key.startswith(f"{a}_") for a in _alerter_names(values)))


def parse_configuration(text: str, name: str = "<configuration>") -> Configuration:
    """Parse a DAIDALUS configuration file's text.

    Parameters
    ----------
    text : str
        The file's content.
    name : str
        Its name, for messages.

    Returns
    -------
    Configuration
    """
    values = parse_values(text.splitlines(), name)
    names = _alerter_names(values)
    if not names:
        raise WellClearError(f"{name}: 'alerters' names no alerter")
    unknown = [key for key in values if key not in daidalus_keys() and not any(key.startswith(f"{a}_") for a in names)]
    if unknown:
        raise WellClearError(
            f"{name}: unknown key {unknown[0]!r}: neither a DAIDALUS v2 parameter nor one of an alerter that 'alerters' "
            f"names ({', '.join(names)}); check its spelling"
        )
    alerters = []
    for alerter in names:
        levels = []
        k = 1
        while f"{alerter}_alert_{k}_detector" in values:
            detector_id = str(values[f"{alerter}_alert_{k}_detector"])
            prefix = f"{alerter}_{detector_id}_"
            loader = str(values.get(f"{alerter}_load_core_detection_{detector_id}", ""))
            kind = loader.rsplit(".", 1)[-1]
            if kind not in DETECTORS:
                raise WellClearError(
                    f"{name}: {alerter} level {k}: detector {loader or '(none)'} is not a well-clear detector losca evaluates ({', '.join(DETECTORS)})"
                )
            detector = Detector(
                kind, *(_number(values, prefix + f"WCV_{p}", name) for p in ("DTHR", "ZTHR", "TTHR", "TCOA"))
            )
            levels.append(
                Level(
                    _region(values, f"{alerter}_alert_{k}_region", "NONE", name),
                    _number(values, f"{alerter}_alert_{k}_alerting_time", name),
                    _number(values, f"{alerter}_alert_{k}_early_alerting_time", name),
                    detector,
                )
            )
            k += 1
        if not levels:
            raise WellClearError(f"{name}: alerter {alerter} has no levels ({alerter}_alert_1_detector missing)")
        alerters.append(Alerter(alerter, tuple(levels)))
    m = _number(values, "alerting_m", name)
    n = _number(values, "alerting_n", name)
    if m != int(m) or n != int(n) or not 1 <= m <= n:
        raise WellClearError(f"{name}: losca evaluates the M-of-N filter with integers 1 <= alerting_m <= alerting_n (got {m:g}, {n:g})")
    return Configuration(
        lookahead_time=_number(values, "lookahead_time", name),
        hysteresis_time=_number(values, "hysteresis_time", name),
        persistence_time=_number(values, "persistence_time", name),
        alerting_m=int(m),
        alerting_n=int(n),
        corrective_region=_region(values, "corrective_region", "MID", name),
        alerters=tuple(alerters),
        horizontal_nmac=_number(values, "horizontal_nmac", name, default=500 * 0.3048),
        vertical_nmac=_number(values, "vertical_nmac", name, default=100 * 0.3048),
        values=values,
    )


def load_configuration(name: str | Path) -> Configuration:
    """A bundled configuration by name (``DO_365B_no_SUM``, ``DO_365B_SUM``) or a ``.conf`` file by path."""
    if isinstance(name, str) and name in BUILTIN:
        text = resources.files("losca.wellclear").joinpath("data", BUILTIN[name]).read_text(encoding="utf-8")
        return parse_configuration(text, name)
    path = Path(check_path("configuration", name, WellClearError))
    if not path.is_file():
        raise WellClearError(f"configuration {str(name)!r} is neither bundled ({', '.join(builtin_configurations())}) nor a file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise WellClearError(f"configuration {path}: cannot read it ({type(exc).__name__})") from None
    return parse_configuration(text, path.name)
