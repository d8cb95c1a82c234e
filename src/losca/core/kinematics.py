"""Dubins/unicycle kinematics, Eqs. (1)-(2), and their exact solution over a zero-order hold."""

import math

from numba import njit

_SMALL_ANGLE = 1e-4


@njit(cache=True)
def half_angle_sinc(h):
    """sin(h)/h, by its series for small |h| so that a straight hold never divides by ~0."""
    if abs(h) < _SMALL_ANGLE:
        return 1.0 - h * h / 6.0
    return math.sin(h) / h


@njit(cache=True)
def propagate_arc(x, y, psi, speed, turn_rate, dt):
    """Propagate a unicycle exactly over a hold of constant speed and turn rate.

    The closed-form circular arc: the chord has length ``V dt sinc(omega dt / 2)`` and points along
    ``psi + omega dt / 2``. Reduces smoothly to the straight line as omega -> 0.

    Returns ``(x, y, psi)`` after ``dt`` [m, m, rad]; the heading is not wrapped.
    """
    half = 0.5 * turn_rate * dt
    chord = speed * dt * half_angle_sinc(half)
    mid = psi + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), psi + 2.0 * half


@njit(cache=True)
def unicycle_rate(psi, speed, turn_rate):
    """Right-hand side of Eq. (1)/(2): ``(x_dot, y_dot, psi_dot)``."""
    return speed * math.cos(psi), speed * math.sin(psi), turn_rate
