"""Planar geometry of the encounter: wrapping, LOS angle, distance, eta and their rates."""

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi


@njit(cache=True)
def wrap_angle(a):
    """Wrap an angle to (-pi, pi] [rad]; NaN stays NaN."""
    if -math.pi < a <= math.pi or a != a:
        return a
    w = np.fmod(a + math.pi, TWO_PI)  # exact for any finite a
    if w <= 0.0:
        w += TWO_PI
    w -= math.pi
    return w if w > -math.pi else math.pi


@njit(cache=True)
def los_angle(x_r, y_r, x_o, y_o):
    """Inertial LOS angle lambda = atan2(y_o - y_r, x_o - x_r) [rad]."""
    return math.atan2(y_o - y_r, x_o - x_r)


@njit(cache=True)
def distance(x_r, y_r, x_o, y_o):
    """UAV-obstacle distance d [m]."""
    dx = x_o - x_r
    dy = y_o - y_r
    return math.sqrt(dx * dx + dy * dy)


@njit(cache=True)
def eta_angle(psi_r, lam):
    """Collision-avoidance angle eta = psi_r - (lambda - pi/2), Eq. (3), wrapped [rad]."""
    return wrap_angle(psi_r - (lam - HALF_PI))


@njit(cache=True)
def eta_mirrored(psi_r, lam):
    """Mirrored angle eta' = psi_r - (lambda + pi/2), obstacle kept on the right, wrapped [rad]."""
    return wrap_angle(psi_r - (lam + HALF_PI))


@njit(cache=True)
def los_rate(eta, d, v_r, psi_r, v_o, psi_o):
    """LOS rate lambda_dot, Eq. (18) [rad/s]."""
    return (v_r * math.cos(eta) - v_o * math.cos(psi_o - (psi_r - eta))) / d


@njit(cache=True)
def eta_rate(eta, d, v_r, psi_r, v_o, psi_o, omega_r):
    """eta_dot = -lambda_dot + omega_r (derivative of Eq. (3)) [rad/s]."""
    return -los_rate(eta, d, v_r, psi_r, v_o, psi_o) + omega_r


@njit(cache=True)
def range_rate(eta, v_r, psi_r, v_o, psi_o):
    """d_dot = -V_r sin(eta) + V_o sin(psi_o - (psi_r - eta)) [m/s]."""
    return -v_r * math.sin(eta) + v_o * math.sin(psi_o - (psi_r - eta))


@njit(cache=True)
def avoidance_state_rate(x1, x2, d_d, v_r, psi_r, v_o, psi_o, omega_r):
    """Rate of the collision-avoidance state x = [eta/d_d, 1/d], Eq. (19).

    Returns ``(x1_dot, x2_dot)`` in [1/(m s)].
    """
    eta = x1 * d_d
    rel = eta - psi_r + psi_o
    x1_dot = (-v_r * math.cos(eta) * x2 + omega_r + v_o * math.cos(rel) * x2) / d_d
    x2_dot = x2 * x2 * v_r * math.sin(eta) - x2 * x2 * v_o * math.sin(rel)
    return x1_dot, x2_dot


@njit(cache=True)
def cross_track(x, y, px, py, ux, uy, radius):
    """Distance of (x, y) from a straight line (point p, unit direction u) or, for radius > 0, from the
    circle of that radius centred at p [m]."""
    dx = x - px
    dy = y - py
    if radius > 0.0:
        return abs(math.sqrt(dx * dx + dy * dy) - radius)
    return abs(ux * dy - uy * dx)
