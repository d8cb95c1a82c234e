"""DAIDALUS ``.daa`` / ``.xyz`` scenario files: aircraft states per time step, as relative states.

Line 1 names the columns (comma and/or space separated, case-insensitive), line 2 gives their units
in brackets; then one row per aircraft per time, the first aircraft of each time being the ownship.
Positions are ``lat, lon, alt`` (projected orthographically on the plane tangent to a spherical Earth
at the ownship) or Euclidean ``sx, sy, sz`` (east, north, up); velocities ``vx, vy, vz`` (east, north,
up) or ``trk, gs, vs``. A geodetic velocity is projected by moving the aircraft 10 s along its great
circle and differencing the projected points.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import check_path
from ..spec import MAX_COORDINATE, MAX_SPEED
from .config import UNITS, WellClearError, parse_values

__all__ = ["EARTH_RADIUS", "Aircraft", "Step", "load_scenario", "parse_scenario"]

EARTH_RADIUS = 1852.0 * 10800.0 / math.pi
"""Radius of the spherical Earth [m] (one nautical mile per arc minute)."""

_ALIASES = {"aircraft": "name", "id": "name"}
_DEFAULT_UNITS = {
    "lat": "deg", "lon": "deg", "alt": "ft", "sx": "nmi", "sy": "nmi", "sz": "ft",
    "vx": "knot", "vy": "knot", "vz": "fpm", "trk": "deg", "gs": "knot", "vs": "fpm", "time": "s",
}  # fmt: skip


@dataclass(frozen=True)
class Aircraft:
    """One aircraft at one time: name, alerter (1-based), position (lat, lon [rad] or east, north [m]),
    altitude [m], velocity east, north, up [m/s] (geodetic: the course and ground speed converted)."""

    name: str
    alerter: int
    geodetic: bool
    p0: float
    p1: float
    alt: float
    ve: float
    vn: float
    vz: float


@dataclass(frozen=True)
class Step:
    """All aircraft at one time [s]; the first is the ownship."""

    time: float
    aircraft: tuple[Aircraft, ...]

    def relative(self, k: int) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Relative position and velocity of ownship to aircraft ``k`` (s = own - traffic) [m], [m/s],
        on the plane tangent at the ownship."""
        own, traffic = self.aircraft[0], self.aircraft[k]
        so, vo = _local(own, own)
        st, vt = _local(traffic, own)
        return tuple(a - b for a, b in zip(so, st)), tuple(a - b for a, b in zip(vo, vt))


def _project(lat: float, lon: float, lat0: float, lon0: float) -> tuple[float, float]:
    e = EARTH_RADIUS * math.cos(lat) * math.sin(lon - lon0)
    n = EARTH_RADIUS * (math.sin(lat) * math.cos(lat0) - math.cos(lat) * math.sin(lat0) * math.cos(lon - lon0))
    return e, n


def _local(a: Aircraft, own: Aircraft) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    if not a.geodetic:
        return (a.p0, a.p1, a.alt), (a.ve, a.vn, a.vz)
    e, n = _project(a.p0, a.p1, own.p0, own.p1)
    track = math.atan2(a.ve, a.vn)
    d = math.hypot(a.ve, a.vn) * 10.0 / EARTH_RADIUS
    lat2 = math.asin(max(-1.0, min(1.0, math.sin(a.p0) * math.cos(d) + math.cos(a.p0) * math.sin(d) * math.cos(track))))
    lon2 = a.p1 + math.atan2(math.sin(track) * math.sin(d) * math.cos(a.p0), math.cos(d) - math.sin(a.p0) * math.sin(lat2))
    e2, n2 = _project(lat2, lon2, own.p0, own.p1)
    return (e, n, a.alt), ((e2 - e) / 10.0, (n2 - n) / 10.0, a.vz)


def _split(line: str) -> list[str]:
    return [f for f in re.split(r"[,\s]+", line.strip()) if f]


def parse_scenario(text: str, name: str = "<scenario>") -> tuple[list[Step], dict]:
    """Parse a scenario file's text into time steps (and the ``key = value`` overrides before its header).

    Returns
    -------
    (list of Step, dict)
    """
    lines = [(i, raw) for i, raw in enumerate(text.splitlines(), 1) if raw.strip() and not raw.lstrip().startswith("#")]
    overrides_lines = []
    while lines and "=" in lines[0][1]:
        overrides_lines.append(lines.pop(0)[1])
    overrides = parse_values(overrides_lines, name)
    if len(lines) < 2:
        raise WellClearError(f"{name}: needs a header line, a units line and at least one aircraft row")
    header = [_ALIASES.get(c.lower(), c.lower()) for c in _split(lines[0][1])]
    units_line = lines[1][1]
    units = [u.strip("[] ").strip() for u in re.split(r",", units_line)] if "," in units_line else _split(units_line)
    units = [u.strip("[]") for u in units]
    if len(units) != len(header):
        raise WellClearError(f"{name}: {len(header)} columns but {len(units)} units on line 2")
    col = {c: k for k, c in enumerate(header)}
    geodetic = {"lat", "lon", "alt"} <= col.keys()
    if not geodetic and not {"sx", "sy", "sz"} <= col.keys():
        raise WellClearError(f"{name}: needs position columns lat, lon, alt or sx, sy, sz")
    polar = {"trk", "gs", "vs"} <= col.keys()
    if not polar and not {"vx", "vy", "vz"} <= col.keys():
        raise WellClearError(f"{name}: needs velocity columns vx, vy, vz or trk, gs, vs")
    if "name" not in col or "time" not in col:
        raise WellClearError(f"{name}: needs columns NAME and time")

    def factor(column: str) -> float:
        unit = units[col[column]] or _DEFAULT_UNITS.get(column, "")
        if unit in ("unitless", "none"):
            unit = _DEFAULT_UNITS.get(column, "")
        if unit not in UNITS:
            raise WellClearError(f"{name}: column {column}: unknown unit [{unit}]")
        return UNITS[unit]

    positions = ("lat", "lon", "alt") if geodetic else ("sx", "sy", "sz")
    velocities = ("trk", "gs", "vs") if polar else ("vx", "vy", "vz")
    factors = {c: factor(c) for c in (*positions, *velocities, "time")}
    steps: list[Step] = []
    for number, raw in lines[2:]:
        fields = [f.strip() for f in raw.split(",")] if "," in raw else _split(raw)
        if len(fields) < len(header):
            raise WellClearError(f"{name}:{number}: {len(fields)} fields, the header has {len(header)}")
        try:
            value = {c: float(fields[col[c]]) * factors[c] for c in factors}
            alerter = int(float(fields[col["alerter"]])) if "alerter" in col else 1
        except ValueError as exc:
            raise WellClearError(f"{name}:{number}: {exc}") from None
        not_finite = next((c for c, v in value.items() if not math.isfinite(v)), None)
        if not_finite is not None:
            raise WellClearError(f"{name}:{number}: {not_finite} must be a finite number (got {fields[col[not_finite]]!r})")
        if geodetic and not -math.pi / 2 <= value["lat"] <= math.pi / 2:
            raise WellClearError(f"{name}:{number}: lat must be in [-90, 90] deg (got {fields[col['lat']]!r} [{units[col['lat']] or 'deg'}])")
        if polar:
            trk, gs = value["trk"], value["gs"]
            ve, vn, vz = gs * math.sin(trk), gs * math.cos(trk), value["vs"]
        else:
            ve, vn, vz = value["vx"], value["vy"], value["vz"]
        speed = max(math.hypot(ve, vn), abs(vz))
        if speed > MAX_SPEED:
            raise WellClearError(f"{name}:{number}: a speed of {speed:.6g} m/s is beyond {MAX_SPEED:g} m/s (check the velocity columns' units)")
        far = next((c for c in positions if c not in ("lat", "lon") and abs(value[c]) > MAX_COORDINATE), None)
        if far is not None:
            raise WellClearError(f"{name}:{number}: {far} must be within +-{MAX_COORDINATE:g} m (got {fields[col[far]]!r})")
        aircraft = Aircraft(fields[col["name"]], alerter, geodetic, value[positions[0]], value[positions[1]], value[positions[2]], ve, vn, vz)
        t = value["time"]
        if steps and steps[-1].time == t:
            steps[-1] = Step(t, (*steps[-1].aircraft, aircraft))
        else:
            if steps and t < steps[-1].time:
                raise WellClearError(f"{name}:{number}: time {t:g} s goes back (previous {steps[-1].time:g} s)")
            steps.append(Step(t, (aircraft,)))
    return steps, overrides


BUILTIN = {"H1": "H1.daa", "H1_SUM": "H1_SUM.daa"}
"""Bundled DAIDALUS v2.0.4 example scenarios (NASA Open Source Agreement v1.3): a head-on encounter,
200 kt north against 600 kt south at 17000 ft, without and with sensor-uncertainty columns."""


def load_scenario(path: str | Path) -> tuple[list[Step], dict]:
    """Read a bundled scenario by name (``H1``, ``H1_SUM``) or a ``.daa`` / ``.xyz`` file by path (see
    :func:`parse_scenario`)."""
    if isinstance(path, str) and path in BUILTIN:
        from importlib import resources

        return parse_scenario(resources.files("losca.wellclear").joinpath("data", BUILTIN[path]).read_text(encoding="utf-8"), BUILTIN[path])
    path = Path(check_path("scenario", path, WellClearError))
    if not path.is_file():  # a device such as /dev/zero would be read without end, a FIFO wait for a writer
        raise WellClearError(f"scenario {str(path)!r} is neither bundled ({', '.join(BUILTIN)}) nor a file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise WellClearError(f"scenario {path}: cannot read it ({type(exc).__name__})") from None
    return parse_scenario(text, path.name)
