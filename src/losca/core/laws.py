"""Guidance laws on floats: the LOS avoidance law, tracking laws (14)-(15), the attacker, saturation.

The avoidance law sees only what a gimbal camera and the autopilot give: time, heading and the LOS
angle. Its signature has no range and no obstacle velocity, by construction.
"""

import math

from numba import njit

from .geometry import HALF_PI, wrap_angle
from .layout import (
    LAW_ADAPT_GAIN,
    LAW_ADAPT_RATE,
    LAW_ADAPTIVE,
    LAW_BETA,
    LAW_BIASED,
    LAW_CODE,
    LAW_COAST_TIME,
    LAW_K,
    LAW_RATE_TAU,
    LAW_SIDE,
    LAW_SIDE_POLICY,
    LAW_THREAT_RATE,
    LS_ACTIVE,
    LS_BEARING,
    LS_COUNT,
    LS_RATE,
    LS_SIDE,
    LS_STAMP,
    P_ADAPT_GAIN,
    P_ADAPT_RATE,
    P_BETA,
    P_COAST_TIME,
    P_K,
    P_LAW,
    P_RATE_TAU,
    P_SIDE,
    P_SIDE_POLICY,
    P_THREAT_RATE,
    SIDE_PASS_BEHIND,
    SIDE_SHORTEST,
)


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
def law_params(p):
    """The law's parameter tuple (indices LAW_*) from the parameter vector: parameters only."""
    return (
        p[P_LAW], p[P_K], p[P_SIDE], p[P_SIDE_POLICY], p[P_BETA], p[P_ADAPT_GAIN], p[P_ADAPT_RATE],
        p[P_COAST_TIME], p[P_RATE_TAU], p[P_THREAT_RATE],
    )  # fmt: skip


@njit(cache=True)
def initial_law_state(law):
    """Memory of an LOS-only law before its first bearing (indices LS_*)."""
    return (law[LAW_SIDE], 0.0, -math.inf, 0.0, 0.0, 0.0)


@njit(cache=True)
def observe(bearing, stamp, state, law):
    """Take in a bearing measured at time ``stamp`` (NaN: none); filter the bearing rate."""
    if not (stamp > state[LS_STAMP]) or bearing != bearing:
        return state
    rate = state[LS_RATE]
    count = state[LS_COUNT]
    if count > 0.0:
        gap = stamp - state[LS_STAMP]
        raw = wrap_angle(bearing - state[LS_BEARING]) / gap
        rate = raw if count == 1.0 else rate + gap / (law[LAW_RATE_TAU] + gap) * (raw - rate)
    return (state[LS_SIDE], state[LS_ACTIVE], stamp, bearing, rate, count + 1.0)


@njit(cache=True)
def _bias(law, rate):
    code = int(law[LAW_CODE])
    if code == LAW_BIASED:
        return law[LAW_BETA]
    if code == LAW_ADAPTIVE:
        return law[LAW_BETA] * (1.0 + law[LAW_ADAPT_GAIN] * math.exp(-abs(rate) / law[LAW_ADAPT_RATE]))
    return 0.0


@njit(cache=True)
def los_command(t, psi_r, switch_on, state, law):
    """LOS-only turn-rate command: (omega_ca [rad/s], new state).

    Inputs are time, heading and the law's own memory of measured bearings (see :func:`observe`);
    nothing else. The bearing is dead-reckoned from the last measurement with the filtered rate for at
    most LAW_COAST_TIME; past that, or before any bearing, the command is 0 (hold heading). The side
    is chosen when the switch turns on (fixed, shortest turn, or pass-behind from the sign of the
    filtered bearing rate, which waits for a second bearing) and kept until it turns off.
    """
    if switch_on == 0.0:
        return 0.0, (state[LS_SIDE], 0.0, state[LS_STAMP], state[LS_BEARING], state[LS_RATE], state[LS_COUNT])
    age = t - state[LS_STAMP]
    if state[LS_COUNT] == 0.0 or age > law[LAW_COAST_TIME]:
        return 0.0, state
    rate = state[LS_RATE]
    lam = state[LS_BEARING]
    if age > 0.0 and math.isfinite(lam + rate * age):
        lam = wrap_angle(lam + rate * age)
    beta = _bias(law, rate)
    side = state[LS_SIDE]
    if state[LS_ACTIVE] == 0.0:
        policy = int(law[LAW_SIDE_POLICY])
        if policy == SIDE_PASS_BEHIND:
            if state[LS_COUNT] < 2.0:
                return 0.0, state  # wait for a second bearing: the side needs the bearing rate
            side = 1.0 if rate >= 0.0 else -1.0
        elif policy == SIDE_SHORTEST:
            left = abs(wrap_angle(psi_r - (lam - HALF_PI)) + beta)
            right = abs(wrap_angle(psi_r - (lam + HALF_PI)) - beta)
            side = 1.0 if left <= right else -1.0
    omega = paper_law(psi_r, lam, law[LAW_K], side) - law[LAW_K] * side * beta
    return omega, (side, 1.0, state[LS_STAMP], state[LS_BEARING], rate, state[LS_COUNT])


@njit(cache=True)
def threat_confirmed(state, law):
    """Bearing-rate threat test: True while the filtered |lambda_dot| is at most LAW_THREAT_RATE (a
    constant bearing means a collision course), after three bearings; always True when the test is off."""
    limit = law[LAW_THREAT_RATE]
    if limit <= 0.0:
        return True
    return state[LS_COUNT] >= 3.0 and abs(state[LS_RATE]) <= limit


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
