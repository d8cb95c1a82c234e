"""FULL-INFORMATION baselines: these, and only these, read the true relative position and velocity.

They exist to compare the LOS-only laws against what knowing everything buys; every interface that
lists laws labels them ``full-info``.
"""

import math

from numba import njit

from .geometry import wrap_angle
from .layout import LAW_MVP, LAW_VELOCITY_OBSTACLE
from .laws import saturate

_CANDIDATES = 180


@njit(cache=True)
def _heading_command(psi_r, heading, gain, omega_max):
    return saturate(gain * wrap_angle(heading - psi_r), -omega_max, omega_max)


@njit(cache=True)
def full_info_command(code, rx, ry, vox, voy, psi_r, v_r, protect, gain, omega_max):
    """Turn-rate command [rad/s] of a full-information baseline.

    Parameters
    ----------
    rx, ry : float
        TRUE obstacle position relative to the UAV [m].
    vox, voy : float
        TRUE obstacle velocity [m/s].
    protect : float
        Protected radius [m]; no action while the straight-line CPA keeps it.
    """
    vx = vox - v_r * math.cos(psi_r)
    vy = voy - v_r * math.sin(psi_r)
    vv = vx * vx + vy * vy
    if vv == 0.0:
        return 0.0
    t_cpa = -(rx * vx + ry * vy) / vv
    if t_cpa <= 0.0:
        return 0.0
    mx = rx + vx * t_cpa
    my = ry + vy * t_cpa
    miss = math.sqrt(mx * mx + my * my)
    if miss >= protect:
        return 0.0
    if code == LAW_MVP:
        # BlueSky's MVP: push the UAV's velocity by the displacement missing at CPA over the time to CPA.
        if miss > 1e-9:
            ux, uy = mx / miss, my / miss
        else:
            d = math.sqrt(rx * rx + ry * ry)
            ux, uy = ry / d, -rx / d
        push = (protect - miss) / t_cpa
        nx = v_r * math.cos(psi_r) - push * ux
        ny = v_r * math.sin(psi_r) - push * uy
        return _heading_command(psi_r, math.atan2(ny, nx), gain, omega_max)
    if code == LAW_VELOCITY_OBSTACLE:
        # Collision cone: the heading nearest the current one whose relative velocity misses the disc.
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
        return _heading_command(psi_r, best, gain, omega_max)
    return 0.0
