"""Encounter geometry: the core kernels (re-exported) and straight-line closest-approach helpers."""

from __future__ import annotations

import math

import numpy as np

from .core.geometry import (
    avoidance_state_rate,
    distance,
    eta_angle,
    eta_mirrored,
    eta_rate,
    los_angle,
    los_rate,
    range_rate,
    wrap_angle,
)

__all__ = [
    "avoidance_state_rate",
    "closest_approach",
    "distance",
    "eta_angle",
    "eta_mirrored",
    "eta_rate",
    "los_angle",
    "los_rate",
    "min_miss_heading",
    "range_rate",
    "wrap_angle",
]


def closest_approach(rel_pos: np.ndarray, rel_vel: np.ndarray) -> tuple[float, float]:
    """Closest approach of straight relative motion for t >= 0.

    Parameters
    ----------
    rel_pos, rel_vel : array_like (2,)
        Obstacle position and velocity relative to the UAV [m], [m/s].

    Returns
    -------
    (miss_distance, time_to_cpa) : tuple of float
        [m], [s]; time 0 when the range is already opening.
    """
    r = np.asarray(rel_pos, dtype=float)
    v = np.asarray(rel_vel, dtype=float)
    vv = float(v[0] * v[0] + v[1] * v[1])
    t_cpa = max(0.0, -float(r[0] * v[0] + r[1] * v[1]) / vv) if vv > 0.0 else 0.0
    return float(np.hypot(*(r + t_cpa * v))), t_cpa


def min_miss_heading(bearing: float, rng: float, uav_heading: float, uav_speed: float, speed: float) -> float:
    """Obstacle heading that minimises its closest approach to a UAV flying straight.

    The obstacle is ``rng`` away along ``bearing`` [rad]. Where the speed allows an exact collision
    course (V_o |sin(psi_o - lambda)| = V_r |sin(psi_r - lambda)| with closing range) the head-on branch
    of that course is returned exactly; otherwise the miss distance is minimised numerically.
    A static obstacle (speed 0) gets heading 0.
    """
    from scipy.optimize import minimize_scalar  # only here: import losca stays light

    if speed == 0.0:
        return 0.0
    r = rng * np.array([math.cos(bearing), math.sin(bearing)])
    v_r = uav_speed * np.array([math.cos(uav_heading), math.sin(uav_heading)])
    s = uav_speed * math.sin(uav_heading - bearing) / speed
    if abs(s) <= 1.0:
        for offset in (math.pi - math.asin(s), math.asin(s)):
            heading = wrap_angle(bearing + offset)
            v = speed * np.array([math.cos(heading), math.sin(heading)]) - v_r
            if float(r[0] * v[0] + r[1] * v[1]) < 0.0:
                return heading

    def miss(heading: float) -> float:
        v = speed * np.array([math.cos(heading), math.sin(heading)]) - v_r
        return closest_approach(r, v)[0]

    grid = np.linspace(-math.pi, math.pi, 721)
    best = grid[int(np.argmin([miss(h) for h in grid]))]
    step = grid[1] - grid[0]
    refined = minimize_scalar(miss, bounds=(best - step, best + step), method="bounded", options={"xatol": 1e-12})
    return wrap_angle(float(refined.x))
