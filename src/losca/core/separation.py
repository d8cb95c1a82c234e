"""Separation predicates of the field: the DO-365 well-clear tests (WCV_TAUMOD, TCOA) and volume
entry along a hold's relative chord (NMAC, the well-clear cylinder).

Relative state s = ownship - intruder [m], v its rate [m/s]; horizontal parts (x, y), vertical z.
"""

import math

from numba import njit


@njit(cache=True)
def wcv_horizontal(sx, sy, vx, vy, dthr, tthr):
    """Horizontal well-clear violation of WCV_TAUMOD: |s_h| <= DTHR, or d_cpa <= DTHR with
    0 <= tau_mod <= TTHR, tau_mod = (DTHR^2 - |s_h|^2) / (s_h . v_h) while closing (s_h . v_h < 0)."""
    ss = sx * sx + sy * sy
    if ss <= dthr * dthr:
        return True
    sv = sx * vx + sy * vy
    if sv >= 0.0:
        return False
    vv = vx * vx + vy * vy
    tcpa = -sv / vv
    cx = sx + tcpa * vx
    cy = sy + tcpa * vy
    if cx * cx + cy * cy > dthr * dthr:
        return False
    tau = (dthr * dthr - ss) / sv
    return 0.0 <= tau <= tthr


@njit(cache=True)
def wcv_vertical(sz, vz, zthr, tcoa):
    """Vertical well-clear violation (WCV_TCOA): |s_z| <= ZTHR, or closing (s_z v_z <= 0, v_z != 0)
    with the time to co-altitude -s_z / v_z at most TCOA."""
    if abs(sz) <= zthr:
        return True
    return vz != 0.0 and sz * vz <= 0.0 and -sz / vz <= tcoa


@njit(cache=True)
def chord_inside(ax, ay, ex, ey, az, ez, radius, half_height):
    """Whether the relative chord r(s) = a + s e, s in [0, 1], enters the cylinder |r_h| <= radius,
    |r_z| <= half_height [m] (``e``: the chord's change over the hold)."""
    lo, hi = 0.0, 1.0
    if ez == 0.0:
        if abs(az) > half_height:
            return False
    else:
        s1 = (-half_height - az) / ez
        s2 = (half_height - az) / ez
        lo = max(lo, min(s1, s2))
        hi = min(hi, max(s1, s2))
        if lo > hi:
            return False
    ee = ex * ex + ey * ey
    ae = ax * ex + ay * ey
    c = ax * ax + ay * ay - radius * radius
    if ee <= 1e-200:  # a chord shorter than 1e-100 m is its start: below, ee * c underflows and disc reads 0
        return c <= 0.0
    disc = ae * ae - ee * c
    if disc < 0.0:
        return False
    root = math.sqrt(disc)
    return max(lo, (-ae - root) / ee) <= min(hi, (-ae + root) / ee)


@njit(cache=True, inline="always")
def chord_closest(ax, ay, ex, ey):
    """Closest approach to the origin along the chord from (ax, ay) to (ax + ex, ay + ey): (its squared
    distance [m^2], the fraction of the chord at which it falls)."""
    ee = ex * ex + ey * ey
    frac = 0.0
    if ee > 0.0:
        frac = min(1.0, max(0.0, -(ax * ex + ay * ey) / ee))
    cx = ax + frac * ex
    cy = ay + frac * ey
    return cx * cx + cy * cy, frac


@njit(cache=True, inline="always")
def may_come_within(closest_sq, radius, ends_sq):
    """False only where a chord certainly stays farther than ``radius`` [m] from the origin: its squared
    closest distance ``closest_sq`` [m^2] (:func:`chord_closest`) exceeds radius^2 by more than rounding can
    explain. ``ends_sq``: the sum of its two ends' squared distances [m^2], which bounds every operand's
    square (a squared distance along a chord is largest at one end); the margin, 1e-6 of radius^2 plus 1e-9
    of ``ends_sq``, is six orders above the rounding of the closest distance and of :func:`chord_inside`.
    The step takes the square root and calls that test only where this is True, so their answers are those
    they would give everywhere: the minimum distance (sqrt is monotone) and every NMAC and well-clear
    verdict, bit for bit."""
    return closest_sq <= radius * radius * (1.0 + 1e-6) + 1e-9 * ends_sq
