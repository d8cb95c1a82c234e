"""Guidance laws on floats: the LOS avoidance law, tracking laws (14)-(15), the attacker, saturation.

The avoidance law sees only what a gimbal camera and the autopilot give: time, heading and the LOS
angle. Its signature has no range and no obstacle velocity, by construction.
"""

import math

from numba import njit

from .geometry import HALF_PI, wrap_angle
from .layout import LAW_CODE, LAW_K, LAW_PAPER, LAW_SIDE, P_K, P_LAW, P_SIDE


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
    """The law's parameter tuple (indices LAW_*) from the parameter vector."""
    return (p[P_LAW], p[P_K], p[P_SIDE])


@njit(cache=True)
def los_law(t, psi_r, lam, law):
    """Dispatch the configured LOS-only avoidance law: (time, heading, bearing, law tuple) -> omega_ca [rad/s]."""
    if int(law[LAW_CODE]) == LAW_PAPER:
        return paper_law(psi_r, lam, law[LAW_K], law[LAW_SIDE])
    return 0.0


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
