"""FULL-INFORMATION baselines: these, and only these, read the true relative position and velocity.

They exist to compare the LOS-only laws against what knowing everything buys; every interface that
lists laws labels them ``full-info``.
"""

import math

from numba import njit

from .geometry import wrap_angle
from .laws import saturate

_CANDIDATES = 180


@njit(cache=True)
def heading_command(psi_r, heading, gain, omega_max):
    """Turn-rate command toward ``heading`` [rad]: gain [1/s] times the heading error, within +-omega_max."""
    return saturate(gain * wrap_angle(heading - psi_r), -omega_max, omega_max)


@njit(cache=True)
def predicted_miss(rx, ry, vox, voy, psi_r, v_r):
    """Straight-line closest approach: (t_cpa [s], miss vector x, y [m]); t_cpa <= 0 when opening.

    Parameters
    ----------
    rx, ry : float
        TRUE obstacle position relative to the UAV [m].
    vox, voy : float
        TRUE obstacle velocity [m/s].
    psi_r, v_r : float
        UAV heading [rad] and speed [m/s].
    """
    vx = vox - v_r * math.cos(psi_r)
    vy = voy - v_r * math.sin(psi_r)
    vv = vx * vx + vy * vy
    if vv == 0.0:
        return 0.0, rx, ry
    t_cpa = -(rx * vx + ry * vy) / vv
    return t_cpa, rx + vx * t_cpa, ry + vy * t_cpa


@njit(cache=True)
def mvp_command(rx, ry, vox, voy, psi_r, v_r, protect, gain, omega_max):
    """BlueSky's modified voltage potential, heading only [rad/s]: push the UAV's velocity by the
    displacement missing at CPA over the time to CPA; no action while the CPA keeps ``protect`` [m]."""
    t_cpa, mx, my = predicted_miss(rx, ry, vox, voy, psi_r, v_r)
    miss = math.sqrt(mx * mx + my * my)
    if t_cpa <= 0.0 or miss >= protect:
        return 0.0
    if miss > 1e-9:
        ux, uy = mx / miss, my / miss
    else:
        d = math.sqrt(rx * rx + ry * ry)
        ux, uy = ry / d, -rx / d
    push = (protect - miss) / t_cpa
    nx = v_r * math.cos(psi_r) - push * ux
    ny = v_r * math.sin(psi_r) - push * uy
    return heading_command(psi_r, math.atan2(ny, nx), gain, omega_max)


@njit(cache=True)
def velocity_obstacle_command(rx, ry, vox, voy, psi_r, v_r, protect, gain, omega_max):
    """Collision cone [rad/s]: steer to the heading nearest the current one whose relative velocity
    misses the disc of radius ``protect`` [m]; no action while the straight-line CPA keeps it."""
    t_cpa, mx, my = predicted_miss(rx, ry, vox, voy, psi_r, v_r)
    if t_cpa <= 0.0 or math.sqrt(mx * mx + my * my) >= protect:
        return 0.0
    d = math.sqrt(rx * rx + ry * ry)
    half = math.asin(min(1.0, protect / d))
    bearing = math.atan2(ry, rx)
    best = psi_r
    best_turn = math.inf
    for i in range(_CANDIDATES):
        heading = psi_r + math.pi * (2.0 * i / _CANDIDATES - 1.0)
        wx = v_r * math.cos(heading) - vox
        wy = v_r * math.sin(heading) - voy
        outside = abs(wrap_angle(math.atan2(wy, wx) - bearing)) > half
        turn = abs(wrap_angle(heading - psi_r))
        if outside and turn < best_turn:
            best_turn = turn
            best = heading
    return heading_command(psi_r, best, gain, omega_max)
