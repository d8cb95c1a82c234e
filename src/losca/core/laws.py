"""Guidance laws on floats: the tangent-flight family of LOS laws, tracking laws (14)-(15), the attacker, saturation.

The LOS-only laws (``losca.laws``) are built from these pieces; they see only what a gimbal camera
and the autopilot give: time, heading, speed and measured bearings. No signature here has a range or
an obstacle velocity.
"""

import math

from numba import njit

from .geometry import HALF_PI, wrap_angle


@njit(cache=True)
def saturate(a, lo, hi):
    """sat(a, lo, hi) of Section 4.2: clip ``a`` to [lo, hi]."""
    if a < lo:
        return lo
    if a > hi:
        return hi
    return a


@njit(cache=True)
def paper_law(psi_r, lam, k, side):
    """omega_ca = -k eta, Eq. (7), with eta of Eq. (3) (side +1) or the mirrored eta' (side -1).

    Parameters
    ----------
    psi_r : float
        UAV heading [rad].
    lam : float
        Measured inertial LOS angle [rad].
    k : float
        Gain [1/s].
    side : float
        +1 keeps the obstacle on the left (the paper); -1 on the right.
    """
    eta = wrap_angle(psi_r - (lam - side * HALF_PI))
    return -k * eta


@njit(cache=True)
def biased_tangent(psi_r, lam, k, side, beta):
    """omega_ca = -k (eta_s + s beta): the paper law on side s (:func:`paper_law`) with eta_s driven to
    -s beta [rad], so that the range opens (``sided``, ``escape``)."""
    return paper_law(psi_r, lam, k, side) - k * side * beta


@njit(cache=True)
def predicted_bearing(t, lam, rate, last):
    """A filtered bearing (``lam`` [rad] at ``last`` [s], drifting at ``rate`` [rad/s]) dead-reckoned to ``t`` [s]."""
    return wrap_angle(lam + rate * (t - last))


SIDE_FIXED = 0.0  # the law's configured side
SIDE_SHORTEST = 1.0  # at activation, the side that needs the smaller turn
SIDE_PASS_BEHIND = 2.0  # at activation, the side that passes behind the obstacle (sign of lambda_dot)

# memory of the tangent family: side in use, 1 once a side is chosen for this activation, then the
# bearing filter's state (see filter_bearing)
TANGENT_MEMORY = (0.0, 0.0, -math.inf, 0.0, 0.0, 0.0)


@njit(cache=True)
def filter_bearing(bearing, stamp, last_stamp, last_bearing, rate, count, tau):
    """Take in a bearing measured at time ``stamp`` (NaN or an old stamp: nothing new).

    The bearing rate is a first-order filter (time constant ``tau`` [s]) of the finite differences.

    Returns
    -------
    tuple
        (stamp [s], bearing [rad], filtered bearing rate [rad/s], bearings received).
    """
    if not (stamp > last_stamp) or bearing != bearing:
        return last_stamp, last_bearing, rate, count
    if count > 0.0:
        gap = stamp - last_stamp
        raw = wrap_angle(bearing - last_bearing) / gap
        if math.isfinite(raw) and math.isfinite(gap):
            rate = raw if count == 1.0 else rate + gap / (tau + gap) * (raw - rate)
    return stamp, bearing, rate, count + 1.0


@njit(cache=True)
def drift_decided(t, first, count, rate, p11, confidence, wait):
    """(drifting, decided): whether the filtered bearing rate is ``confidence`` standard deviations from
    zero (sqrt(p11) [rad/s], after a second bearing), and whether a side may be decided at ``t`` [s]: it
    drifts, or ``wait`` [s] have passed since ``first`` [s] (the first valid bearing after the switch-on)."""
    drifting = count >= 2.0 and abs(rate) >= confidence * math.sqrt(p11)
    return drifting, drifting or t - first >= wait


@njit(cache=True)
def track_bearing(bearing, stamp, lam, rate, p00, p01, p11, last_stamp, count, variance, intensity, rate_prior):
    """Kalman filter of the bearing and its rate (a random walk in the rate) on irregular measurements.

    Parameters
    ----------
    bearing, stamp : float
        The latest delivered bearing [rad] and its capture time [s] (NaN or an old stamp: nothing new).
    lam, rate, p00, p01, p11 : float
        The estimate: bearing [rad], bearing rate [rad/s] and their covariance.
    last_stamp, count : float
        Capture time of the last measurement taken in [s] and how many were taken in.
    variance : float
        Measurement variance [rad^2].
    intensity : float
        Spectral density of the bearing acceleration [rad^2/s^3]: the filter's bandwidth is about
        (intensity / (variance x rate of measurements))^(1/4).
    rate_prior : float
        Standard deviation of the rate before the second measurement [rad/s].

    Returns
    -------
    tuple
        (lam, rate, p00, p01, p11, last_stamp, count), updated.
    """
    if not (stamp > last_stamp) or bearing != bearing:
        return lam, rate, p00, p01, p11, last_stamp, count
    if count == 0.0:
        return bearing, 0.0, variance, 0.0, rate_prior * rate_prior, stamp, 1.0
    h = stamp - last_stamp
    lam = wrap_angle(lam + rate * h)
    p00 += h * (2.0 * p01 + h * p11) + intensity * h * h * h / 3.0
    p01 += h * p11 + intensity * h * h / 2.0
    p11 += intensity * h
    innovation = wrap_angle(bearing - lam)
    s = p00 + variance
    k0 = p00 / s
    k1 = p01 / s
    lam = wrap_angle(lam + k0 * innovation)
    rate += k1 * innovation
    p11 -= k1 * p01
    p00 *= 1.0 - k0
    p01 *= 1.0 - k0
    return lam, rate, p00, p01, p11, stamp, count + 1.0


@njit(cache=True, inline="always")
def tangent_step(t, psi_r, bearing, stamp, valid, active, memory, k, beta, boost, boost_rate, policy, side, tau):
    """The tangent-flight family: omega_ca = -k (eta_s + s beta_eff), Eq. (7) for beta = 0.

    The bearing is dead-reckoned from the last measurement with the filtered rate; with no valid
    bearing the command is 0 (hold heading). The side s is chosen when ``active`` turns on (fixed:
    ``side``; shortest turn; or pass-behind from the sign of the bearing rate, which waits for a
    second bearing) and kept while it stays on. beta_eff = beta (1 + boost exp(-|lambda_dot| /
    boost_rate)) raises the outward tilt on a near-constant bearing (boost = 0: beta).

    Returns
    -------
    tuple
        (omega_ca [rad/s], new memory; layout :data:`TANGENT_MEMORY`).
    """
    side_in_use, engaged, last_stamp, last_bearing, rate, count = memory
    last_stamp, last_bearing, rate, count = filter_bearing(bearing, stamp, last_stamp, last_bearing, rate, count, tau)
    if active == 0.0:
        return 0.0, (side_in_use, 0.0, last_stamp, last_bearing, rate, count)
    if count == 0.0 or valid == 0.0:
        return 0.0, (side_in_use, engaged, last_stamp, last_bearing, rate, count)
    age = t - last_stamp
    lam = last_bearing
    if age > 0.0 and math.isfinite(lam + rate * age):
        lam = wrap_angle(lam + rate * age)
    tilt = beta if boost == 0.0 else beta * (1.0 + boost * math.exp(-abs(rate) / boost_rate))
    if engaged == 0.0:
        if policy == SIDE_PASS_BEHIND:
            if count < 2.0:
                return 0.0, (side_in_use, engaged, last_stamp, last_bearing, rate, count)
            side_in_use = 1.0 if rate >= 0.0 else -1.0
        elif policy == SIDE_SHORTEST:
            left = abs(wrap_angle(psi_r - (lam - HALF_PI)) + tilt)
            right = abs(wrap_angle(psi_r - (lam + HALF_PI)) - tilt)
            side_in_use = 1.0 if left <= right else -1.0
        else:
            side_in_use = side
    omega = paper_law(psi_r, lam, k, side_in_use) - k * side_in_use * tilt
    return omega, (side_in_use, 1.0, last_stamp, last_bearing, rate, count)


@njit(cache=True)
def tracking_speed(x_r, y_r, psi_r, x_vt, y_vt, psi_vt, v_vt, eta_v, v_min, v_max):
    """Virtual-target speed law, Eq. (14) [m/s]."""
    along = math.cos(psi_r) * (x_vt - x_r) + math.sin(psi_r) * (y_vt - y_r)
    return saturate(v_vt * math.cos(psi_vt - psi_r) + eta_v * along, v_min, v_max)


@njit(cache=True)
def tracking_turn_rate(x_r, y_r, psi_r, x_vt, y_vt, psi_vt, omega_vt, eta_omega, m, b_tr):
    """Virtual-target turn-rate law, Eq. (15) as read in the notes [rad/s]."""
    dx = x_vt - x_r
    dy = y_vt - y_r
    cross = math.cos(psi_r) * dy - math.sin(psi_r) * dx
    shaped = cross / math.sqrt(dx * dx + dy * dy + 1.0)
    return saturate(omega_vt + eta_omega * (m * wrap_angle(psi_vt - psi_r) + shaped), -b_tr, b_tr)


@njit(cache=True)
def attacker_speed(x_o, y_o, psi_o, x_r, y_r, eta_vo, v_min, v_max):
    """Attacker speed law of Section 4.2 [m/s]."""
    along = math.cos(psi_o) * (x_r - x_o) + math.sin(psi_o) * (y_r - y_o)
    return saturate(eta_vo * along, v_min, v_max)


@njit(cache=True)
def attacker_turn_rate(x_o, y_o, psi_o, x_r, y_r, eta_wo, b_o):
    """Attacker turn-rate law of Section 4.2 ("+1" outside the root) [rad/s]."""
    dx = x_r - x_o
    dy = y_r - y_o
    cross = math.cos(psi_o) * dy - math.sin(psi_o) * dx
    return saturate(eta_wo * cross / (math.sqrt(dx * dx + dy * dy) + 1.0), -b_o, b_o)
