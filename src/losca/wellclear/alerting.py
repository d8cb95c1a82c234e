"""Well-clear detection intervals and DAIDALUS-style alerting, and the alerting table's rows.

Detection (relative state s = own - traffic, v its rate; horizontal h, vertical z): the time interval
within [0, T] in which the state, flown straight, violates WCV_TAUMOD (or WCV_TCPA) horizontally and
TCOA vertically. The vertical interval comes from the TCOA volume; the horizontal one from the tau_mod
condition (a quadratic in time) and the DTHR circle, computed from the state advanced to the vertical
interval's start. A conflict exists when the interval's ends are not almost equal.

Alerting per traffic aircraft at each time: the raw level is the highest level whose detector
finds a conflict that starts before its alerting time (the early alerting time when the previous
output was that level); the output is the M-of-N filter of the raw levels (reset after a gap longer
than the hysteresis time), held while falling within the persistence time of its last rise.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

from ..errors import check_flag
from .config import Configuration, Detector, WellClearError
from .daa import Step

__all__ = ["COLUMNS", "UNITS_ROW", "AlertRow", "alerting_rows", "conflict_interval", "format_csv"]

COLUMNS = (
    "Time", "Ownship", "Traffic", "Alerter", "Alert Level", "Time to Volume of Alert(1)", "Time to Volume of Alert(2)",
    "Time to Volume of Alert(3)", "Horizontal Separation", "Vertical Separation", "Horizontal Closure Rate",
    "Vertical Closure Rate", "Projected HMD", "Projected VMD", "Projected TCPA", "Projected DCPA", "Projected TCOA",
    "Projected TAUMOD (WCV*)",
)  # fmt: skip
UNITS_ROW = ("[s]", "", "", "", "", "[s]", "[s]", "[s]", "[nmi]", "[ft]", "[knot]", "[fpm]", "[nmi]", "[ft]", "[s]", "[nmi]", "[s]", "[s]")

NMI, FT, KNOT, FPM = 1852.0, 0.3048, 1852.0 / 3600.0, 0.3048 / 60.0
_EPS = 1e-13


def _almost_equal(a: float, b: float) -> bool:
    if a == b:
        return True
    if not (math.isfinite(a) and math.isfinite(b)):
        return False
    return abs(a - b) <= _EPS * max(1.0, abs(a), abs(b))


def _almost_zero(a: float) -> bool:
    return abs(a) <= _EPS


def _theta(sx, sy, vx, vy, d, eps):
    vv = vx * vx + vy * vy
    sv = sx * vx + sy * vy
    disc = sv * sv - vv * (sx * sx + sy * sy - d * d)
    return (-sv + eps * math.sqrt(max(disc, 0.0))) / vv


def _horizontal_interval(sx, sy, vx, vy, horizon, det: Detector) -> tuple[float, float] | None:
    d, tthr = det.dthr, det.tthr
    vv = vx * vx + vy * vy
    ss = sx * sx + sy * sy
    sv = sx * vx + sy * vy
    inside = ss <= d * d
    if _almost_zero(vv):
        return (0.0, horizon) if inside else None
    if inside:
        return 0.0, min(horizon, _theta(sx, sy, vx, vy, d, 1.0))
    delta = d * d * vv - (sx * vy - sy * vx) ** 2
    if det.kind == "WCV_TCPA":
        tcpa = -sv / vv
        if sv > 0.0 or math.hypot(sx + tcpa * vx, sy + tcpa * vy) > d:
            return None
        if delta < 0.0:
            if tcpa - tthr > horizon:
                return None
            return max(0.0, tcpa - tthr), min(horizon, tcpa)
        t_min = min(_theta(sx, sy, vx, vy, d, -1.0), tcpa - tthr)
        if t_min > horizon:
            return None
        return max(0.0, t_min), min(horizon, _theta(sx, sy, vx, vy, d, 1.0))
    if sv >= 0.0:
        return None
    a = vv
    b = 2.0 * sv + tthr * vv
    c = ss + tthr * sv - d * d
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return None
    t_in = (-b - math.sqrt(disc)) / (2.0 * a)
    if delta >= 0.0 and t_in <= horizon:
        return max(0.0, t_in), min(horizon, _theta(sx, sy, vx, vy, d, 1.0))
    return None


def conflict_interval(s, v, horizon: float, det: Detector) -> tuple[float, float]:
    """(t_in, t_out) [s] of the well-clear violation of the relative state (``s`` [m], ``v`` [m/s],
    3-vectors) flown straight over [0, ``horizon``]; (inf, -inf) when there is none."""
    none = (math.inf, -math.inf)
    sz, vz = s[2], v[2]
    if _almost_zero(vz):
        if abs(sz) > det.zthr:
            return none
        lo, up = 0.0, horizon
    else:
        sign = 1.0 if vz >= 0.0 else -1.0
        h_star = max(det.zthr, abs(vz) * det.tcoa)
        entry = (-sign * h_star - sz) / vz
        exit_ = (sign * det.zthr - sz) / vz
        if horizon < entry or exit_ < 0.0:
            return none
        lo, up = max(0.0, entry), min(horizon, exit_)
    if _almost_equal(lo, up):
        return none
    sx, sy, vx, vy = s[0], s[1], v[0], v[1]
    interval = _horizontal_interval(sx + lo * vx, sy + lo * vy, vx, vy, up - lo, det)
    if interval is None:
        return none
    t_in, t_out = interval[0] + lo, interval[1] + lo
    if t_in < t_out and not _almost_equal(t_in, t_out):
        return t_in, t_out
    return none


@dataclass
class _Filter:
    window: list = field(default_factory=list)
    last_time: float = -math.inf
    output: int = 0
    raised_at: float = -math.inf
    started: bool = False


@dataclass(frozen=True)
class AlertRow:
    """One row of the alerting table: the ownship and one traffic aircraft at one time (SI, None: not
    applicable)."""

    time: float
    ownship: str
    traffic: str
    alerter: int
    alert_level: int
    time_to_volume: tuple[float, ...]
    horizontal_separation: float
    vertical_separation: float
    horizontal_closure_rate: float
    vertical_closure_rate: float
    projected_hmd: float
    projected_vmd: float
    projected_tcpa: float
    projected_dcpa: float
    projected_tcoa: float | None
    projected_taumod: float | None


def _state_columns(s, v, horizon: float, dthr: float) -> dict:
    sx, sy, sz = s
    vx, vy, vz = v
    vv = vx * vx + vy * vy
    sv = sx * vx + sy * vy
    tcpa = -sv / vv if vv > 0.0 else 0.0
    t_hmd = min(tcpa, horizon) if sv < 0.0 else 0.0
    if sz * vz < 0.0:
        vmd = 0.0 if -sz / vz <= horizon else abs(sz + horizon * vz)
    else:
        vmd = abs(sz)
    tcoa = None
    if vz != 0.0:
        t = -sz / vz if sz != 0.0 else 0.0
        tcoa = t if t >= 0.0 else None
    ss = sx * sx + sy * sy
    taumod = (dthr * dthr - ss) / sv if ss > dthr * dthr and sv < 0.0 else None
    return {
        "horizontal_separation": math.sqrt(ss),
        "vertical_separation": abs(sz),
        "horizontal_closure_rate": math.sqrt(vv),
        "vertical_closure_rate": abs(vz),
        "projected_hmd": math.hypot(sx + t_hmd * vx, sy + t_hmd * vy),
        "projected_vmd": vmd,
        "projected_tcpa": max(0.0, tcpa),
        "projected_dcpa": math.sqrt(ss) if tcpa <= 0.0 else math.hypot(sx + tcpa * vx, sy + tcpa * vy),
        "projected_tcoa": tcoa,
        "projected_taumod": taumod,
    }


def alerting_rows(steps: Iterable[Step], config: Configuration, ignore_sum: bool = False) -> list[AlertRow]:
    """The alerting table of a scenario: one row per time per traffic aircraft.

    Parameters
    ----------
    steps : iterable of Step
        The scenario (:func:`losca.wellclear.daa.parse_scenario`).
    config : Configuration
        The detectors and the alerting logic.
    ignore_sum : bool
        Evaluate ``_SUM`` (sensor-uncertainty) detectors as their state-only counterparts; without it
        a SUM configuration is refused (losca does not model the uncertainty volumes).

    Returns
    -------
    list of AlertRow
    """
    ignore_sum = check_flag("ignore_sum", ignore_sum, WellClearError)
    if config.uses_sum() and not ignore_sum:
        raise WellClearError(
            "the configuration uses WCV_TAUMOD_SUM detectors (sensor uncertainty mitigation), which losca does not evaluate;"
            " pass --ignore-sum to evaluate them as WCV_TAUMOD (the state columns stay exact, alert levels and times to volume may differ)"
        )
    filters: dict[str, _Filter] = {}
    rows = []
    m, n = config.alerting_m, config.alerting_n
    horizon = config.lookahead_time
    for step in steps:
        own = step.aircraft[0]
        for k in range(1, len(step.aircraft)):
            traffic = step.aircraft[k]
            alerter_index = traffic.alerter
            if not 1 <= alerter_index <= len(config.alerters):
                raise WellClearError(f"aircraft {traffic.name} at t = {step.time:g} s: alerter {alerter_index} is not in 1..{len(config.alerters)}")
            alerter = config.alerters[alerter_index - 1]
            s, v = step.relative(k)
            state = filters.setdefault(traffic.name, _Filter())
            intervals = [conflict_interval(s, v, horizon, level.detector) for level in alerter.levels]
            raw = 0
            for number in range(len(alerter.levels), 0, -1):
                level = alerter.levels[number - 1]
                limit = level.early_alerting_time if state.started and state.output == number else level.alerting_time
                t_in, t_out = intervals[number - 1]
                if t_in < t_out and t_in < limit:
                    raw = number
                    break
            t = step.time
            if not state.started or t <= state.last_time or t - state.last_time > config.hysteresis_time:
                state.window = [-1] * (n - m) + [raw] * m
                state.output = 0
                state.raised_at = -math.inf
            else:
                state.window = state.window[1:] + [raw]
            mofn = sorted(state.window, reverse=True)[m - 1]
            if state.output > 0 and mofn < state.output and t - state.raised_at < config.persistence_time:
                output = state.output
            else:
                output = max(0, mofn)
                if output > state.output:
                    state.raised_at = t
            state.output = output
            state.last_time = t
            state.started = True
            times = tuple((t_in if t_in < t_out else math.inf) for t_in, t_out in intervals)
            rows.append(
                AlertRow(
                    time=t, ownship=own.name, traffic=traffic.name, alerter=alerter_index, alert_level=output,
                    time_to_volume=times, **_state_columns(s, v, horizon, config.corrective_detector(alerter_index).dthr),
                )  # fmt: skip
            )
    return rows


def _number(value: float | None, scale: float = 1.0) -> str:
    if value is None:
        return ""
    if value == math.inf:
        return "infty"
    text = f"{value / scale:.6f}".rstrip("0")
    text = text + "0" if text.endswith(".") else text
    return "0.0" if text in ("-0.0",) else text


def format_csv(rows: list[AlertRow]) -> str:
    """The table in DAIDALUS's alerting CSV layout: header, units, rows (ft, nmi, knot, fpm, s; at
    most 6 decimals, ``infty`` for none, empty where not applicable)."""
    lines = [" " + ", ".join(COLUMNS), ",".join(f" {u}" if u else "" for u in UNITS_ROW).lstrip()]
    for r in rows:
        fields = [
            _number(r.time), r.ownship, r.traffic, str(r.alerter), str(r.alert_level), *(_number(t) for t in r.time_to_volume),
            _number(r.horizontal_separation, NMI), _number(r.vertical_separation, FT), _number(r.horizontal_closure_rate, KNOT),
            _number(r.vertical_closure_rate, FPM), _number(r.projected_hmd, NMI), _number(r.projected_vmd, FT),
            _number(r.projected_tcpa), _number(r.projected_dcpa, NMI), _number(r.projected_tcoa), _number(r.projected_taumod),
        ]  # fmt: skip
        lines.append(", ".join(fields))
    return "\n".join(lines) + "\n"


def row_dict(row: AlertRow) -> dict:
    """One row as a JSON object keyed by the CSV's column names (SI converted to the CSV's units; None:
    not applicable, inf written as the string ``infty``)."""

    def value(v, scale=1.0):
        if v is None:
            return None
        return "infty" if v == math.inf else v / scale

    fields = (
        row.time, row.ownship, row.traffic, row.alerter, row.alert_level, *(value(t) for t in row.time_to_volume),
        value(row.horizontal_separation, NMI), value(row.vertical_separation, FT), value(row.horizontal_closure_rate, KNOT),
        value(row.vertical_closure_rate, FPM), value(row.projected_hmd, NMI), value(row.projected_vmd, FT),
        value(row.projected_tcpa), value(row.projected_dcpa, NMI), value(row.projected_tcoa), value(row.projected_taumod),
    )  # fmt: skip
    return dict(zip(COLUMNS, fields))
