"""The safety envelope over detection radius R x obstacle speed V_o: where each guarantee holds, and
where simulation finds the worst straight-line encounter safe.

Regions on the same grid:
- paper: every condition of Lemma 1 in paper mode (with (8) at eta(t0) and R, (11) at V_o);
- strict: the same in strict mode (level set, worst V_r);
- numerical: the strict level set with (8) at eta(t0) and R, and V_o at most the numerically largest
  invariant obstacle speed (:mod:`losca.falsify`, V_r over its whole range) instead of (11);
- empirical: the smallest minimum distance over ``headings`` relative headings of an exact
  collision-course encounter whose obstacle is first detected at range R (campaign engine,
  ``straight-line-v1`` otherwise), at least d_sf.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .. import defaults as D
from ..core import libm
from ..errors import ParameterError, check_integer, check_number, check_numbers
from ..evaluation.encounters import EncounterDraws, campaign_from_dict, load_campaign_spec, lower
from ..flight.engine import run_batch
from ..flight.laws import LawChoice
from ..reprs import compact_repr
from ..spec import MAX_RANGE, MAX_SPEED
from .certificate import CertificateInputs, certify
from .falsify import falsify

__all__ = ["REGIONS", "Envelope", "compute_envelope", "empirical_speed_limit", "empirical_worst_case"]

REGIONS = ("paper", "strict", "numerical", "empirical")
CHUNK = 2_000
"""Encounters flown between two progress reports."""
LEAD_MAX = 3000.0
"""The latest CPA an encounter is placed at [s]."""
HORIZON = LEAD_MAX + 120.0
"""Every encounter's horizon [s], whatever the grid (the early stop ends most flights long before it). A
horizon taken from the grid (its latest CPA plus 120 s) made a cell's result depend on the other cells
asked for: R = 5000 m, V_o = 4 m/s, the worst of 8 headings came out 3752 m alone and 3513 m beside a
24 m/s cell, whose CPA at LEAD_MAX set the longer horizon (that heading's closest approach comes late).
The default grids reach LEAD_MAX, so their results are the same as before."""


@dataclass(frozen=True)
class Envelope:
    radii: np.ndarray
    speeds: np.ndarray
    regions: dict  # name -> bool array (len(radii), len(speeds))
    worst_min_distance: np.ndarray
    safety_distance: float
    eta0: float
    numerical_obstacle_speed_max: float | None

    __repr__ = compact_repr

    def smallest_radius(self, region: str) -> list[float | None]:
        """For each speed, the smallest grid radius from which the region holds at every larger radius."""
        out = []
        grid = self.regions[region]
        for j in range(len(self.speeds)):
            column = grid[:, j]
            ok = None
            for i in range(len(self.radii) - 1, -1, -1):
                if not column[i]:
                    break
                ok = float(self.radii[i])
            out.append(ok)
        return out

    def to_dict(self) -> dict:
        return {
            "radii": self.radii.tolist(),
            "speeds": self.speeds.tolist(),
            "regions": {k: v.tolist() for k, v in self.regions.items()},
            "worst_min_distance": self.worst_min_distance.tolist(),
            "safety_distance": self.safety_distance,
            "eta0": self.eta0,
            "numerical_obstacle_speed_max": self.numerical_obstacle_speed_max,
            "smallest_radius": {k: self.smallest_radius(k) for k in REGIONS},
        }


def _encounter_spec(horizon: float):
    spec = load_campaign_spec("straight-line-v1")
    data = spec.model_dump(mode="json")
    data["simulation"]["horizon"] = horizon
    data["id"] = "envelope-v1"
    return campaign_from_dict(data)


def empirical_worst_case(radii: np.ndarray, speeds: np.ndarray, headings: int = 72, law=None, sensor=None, progress=None) -> np.ndarray:
    """Smallest minimum distance over relative headings, per (R, V_o), with the LOS law and latched
    detection at R (``law`` / ``sensor``: a :class:`~losca.flight.laws.LawChoice` / sensor overriding the
    paper law and the ideal sensor). The obstacle is on an exact collision course whose CPA lies far enough ahead that
    the detector acquires at range R (as a camera would, not already inside it)."""
    radii, speeds = check_numbers("radii", radii, 1.0, MAX_RANGE), check_numbers("speeds", speeds, 0.0, MAX_SPEED)
    headings = check_integer("headings", headings, 1, 3600)
    if law is not None and not isinstance(law, LawChoice):
        raise ParameterError(f"law must be None (the paper law) or a LawChoice (make_law) (got {type(law).__name__} {law!r})")
    uav_speed = D.UAV_SPEED
    rel = np.linspace(-math.pi, math.pi, headings, endpoint=False)
    rr, vv, hh = np.meshgrid(radii, speeds, rel, indexing="ij")
    closing = np.hypot(vv * libm.cos(hh) - uav_speed, vv * libm.sin(hh))
    lead = np.where(closing > 1e-6, 1.2 * rr / np.maximum(closing, 1e-6) + 20.0, 60.0)
    tcpa = np.minimum(lead, LEAD_MAX)
    spec = _encounter_spec(HORIZON)
    n = rr.size
    draws = EncounterDraws(
        index=np.arange(n, dtype=np.int64),
        time_to_cpa=tcpa.ravel(),
        miss_distance=np.zeros(n),
        relative_heading=hh.ravel(),
        obstacle_speed=vv.ravel(),
        detection_range=rr.ravel(),
        weight=np.ones(n),
        schedule_t=np.zeros((n, 0)),
        schedule_w=np.zeros((n, 0)),
        seeds=np.zeros(n, dtype=np.uint64),
    )
    batch = lower(spec, draws, avoidance=True, law=law, sensor=sensor)
    distances = np.empty(n)
    for first in range(0, n, CHUNK):
        rows = slice(first, min(first + CHUNK, n))
        distances[rows] = run_batch(batch.rows(rows)).min_distance
        if progress:
            progress(rows.stop / n)
    return distances.reshape(rr.shape).min(axis=2)


def compute_envelope(
    inputs: CertificateInputs | None = None,
    radii: np.ndarray | None = None,
    speeds: np.ndarray | None = None,
    eta0: float = D.ETA0,
    headings: int = 72,
    turn_rate_max: float = D.TURN_RATE_MAX,
    law=None,
    sensor=None,
    progress=None,
) -> Envelope:
    base = replace(inputs or CertificateInputs(), eta0=eta0)
    radii = np.geomspace(100.0, 5000.0, 18) if radii is None else check_numbers("radii", radii, 1.0, MAX_RANGE)
    speeds = np.array([0.0, 0.1, 0.2, 0.3, 0.443, 0.6, 1.0, 2.0, 4.0, 8.0, 12.0, 16.0, 20.0, 24.0, 28.0, 32.0]) if speeds is None else check_numbers("speeds", speeds, 0.0, MAX_SPEED)
    numerical = falsify(base, "strict", turn_rate_max=turn_rate_max).numerical_obstacle_speed_max
    regions = {name: np.zeros((len(radii), len(speeds)), bool) for name in REGIONS}
    for i, radius in enumerate(radii):
        for j, speed in enumerate(speeds):
            case = replace(base, detection_radius=float(radius), obstacle_speed=float(speed))
            regions["paper"][i, j] = certify(case, "paper").holds
            strict = certify(case, "strict")
            regions["strict"][i, j] = strict.holds
            others = all(c.holds for name, c in strict.conditions.items() if name != "(11)")
            regions["numerical"][i, j] = others and numerical is not None and speed <= numerical
    worst = empirical_worst_case(radii, speeds, headings, law, sensor, progress)
    regions["empirical"] = worst >= base.dsf
    return Envelope(radii, speeds, regions, worst, base.dsf, eta0, numerical)


def empirical_speed_limit(radius: float, headings: int = 360, tolerance: float = 0.01, top: float = D.UAV_SPEED_MAX, law=None, sensor=None) -> float:
    """Largest V_o (to ``tolerance``) below which every tested speed keeps the worst heading's minimum
    distance at least d_sf, for detection at ``radius``: a 0.5 m/s scan, then bisection."""
    radius, tolerance = check_number("radius", radius, 1.0, MAX_RANGE), check_number("tolerance", tolerance, 1e-6, 10.0)
    top = check_number("top", top, 0.0, MAX_SPEED)
    scan = np.arange(0.0, top + 1e-9, 0.5)
    worst = empirical_worst_case(np.array([radius]), scan, headings, law, sensor)[0]
    unsafe = np.flatnonzero(worst < D.SAFETY_DISTANCE)
    if unsafe.size == 0:
        return top
    if unsafe[0] == 0:
        return 0.0
    lo, hi = scan[unsafe[0] - 1], scan[unsafe[0]]
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if empirical_worst_case(np.array([radius]), np.array([mid]), headings, law, sensor)[0, 0] >= D.SAFETY_DISTANCE:
            lo = mid
        else:
            hi = mid
    return float(lo)
