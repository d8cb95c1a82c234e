"""Dubins/unicycle kinematics, Eqs. (1)-(2), and their exact solution over a zero-order hold."""

import math

from numba import njit

_SERIES_LIMIT = 0.05  # |h| below which the Taylor series below are exact to double precision


@njit(cache=True)
def half_angle_sin_cos(h):
    """(sin h, cos h, sin(h)/h); by Taylor series for |h| < 0.05, where the truncation error
    (|h|^11/11! relative) lies far below double-precision rounding, so a straight hold never divides by ~0."""
    if h == 0.0:  # what the series gives at 0, without its chain of divisions: a straight hold
        return h, 1.0, 1.0
    if abs(h) < _SERIES_LIMIT:
        h2 = h * h
        sinc = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0 * (1.0 - h2 / 72.0 * (1.0 - h2 / 110.0))))
        cos_h = 1.0 - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0 * (1.0 - h2 / 56.0 * (1.0 - h2 / 90.0))))
        return h * sinc, cos_h, sinc
    s = math.sin(h)
    return s, math.cos(h), s / h


@njit(cache=True)
def propagate_arc_dir(x, y, psi, c, s, speed, turn_rate, dt):
    """Exact circular arc of a unicycle over a hold of constant speed and turn rate.

    The heading is carried both as ``psi`` and as its direction ``(c, s) = (cos psi, sin psi)``, rotated
    exactly each hold, so that a hold costs no trigonometric call. The chord has length
    ``V dt sinc(omega dt / 2)`` and points along ``psi + omega dt / 2``; omega = 0 is the straight line.

    Returns ``(x, y, psi, c, s)`` after ``dt`` [m, m, rad, -, -]; psi is not wrapped.
    """
    half = 0.5 * turn_rate * dt
    sin_h, cos_h, sinc = half_angle_sin_cos(half)
    chord = speed * dt * sinc
    mid_c = c * cos_h - s * sin_h
    mid_s = s * cos_h + c * sin_h
    cos_2h = 1.0 - 2.0 * sin_h * sin_h
    sin_2h = 2.0 * sin_h * cos_h
    return (
        x + chord * mid_c,
        y + chord * mid_s,
        psi + 2.0 * half,
        c * cos_2h - s * sin_2h,
        s * cos_2h + c * sin_2h,
    )


@njit(cache=True)
def propagate_arc(x, y, psi, speed, turn_rate, dt):
    """:func:`propagate_arc_dir` starting from a heading alone. Returns ``(x, y, psi)``."""
    x1, y1, psi1, _, _ = propagate_arc_dir(x, y, psi, math.cos(psi), math.sin(psi), speed, turn_rate, dt)
    return x1, y1, psi1


@njit(cache=True)
def unicycle_rate(psi, speed, turn_rate):
    """Right-hand side of Eq. (1)/(2): ``(x_dot, y_dot, psi_dot)``."""
    return speed * math.cos(psi), speed * math.sin(psi), turn_rate
