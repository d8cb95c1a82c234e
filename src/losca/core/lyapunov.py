"""Lyapunov-rate kernels for the certificate's numerical falsification, on the exact dynamics (19)."""

import math

from numba import njit

from .geometry import avoidance_state_rate, wrap_angle
from .laws import saturate


@njit(cache=True)
def boundary_rate(theta, phi, v_r, v_o, omega_tr, p11, p12, p22, level, use_ball, d_d, k, omega_max):
    """Rate of the set function on the boundary point at polar angle ``theta``.

    The set is the level set x'Px = level (``use_ball`` False; rate V_dot = 2 x'P x_dot) or the ball
    ||x||^2 = level (rate 2 x'x_dot). x_dot from Eq. (19) with omega_r = sat(omega_tr - k eta, +-omega_max);
    ``phi`` = psi_o - psi_r. Returns (rate, x1, x2).
    """
    c = math.cos(theta)
    s = math.sin(theta)
    if use_ball:
        rho = math.sqrt(level)
    else:
        rho = math.sqrt(level / (p11 * c * c + 2.0 * p12 * c * s + p22 * s * s))
    x1 = rho * c
    x2 = rho * s
    eta = wrap_angle(x1 * d_d)
    omega_r = saturate(omega_tr - k * eta, -omega_max, omega_max)
    x1_dot, x2_dot = avoidance_state_rate(x1, x2, d_d, v_r, 0.0, v_o, phi, omega_r)
    if use_ball:
        return 2.0 * (x1 * x1_dot + x2 * x2_dot), x1, x2
    return 2.0 * ((p11 * x1 + p12 * x2) * x1_dot + (p12 * x1 + p22 * x2) * x2_dot), x1, x2


@njit(cache=True)
def grid_max_rate(thetas, phis, speeds, obstacle_speeds, tracking_rates, p11, p12, p22, level, use_ball, d_d, k, omega_max):
    """Largest boundary rate over the grid and its arguments (theta, phi, v_r, v_o, omega_tr)."""
    best = -math.inf
    arg = (0.0, 0.0, 0.0, 0.0, 0.0)
    for theta in thetas:
        for phi in phis:
            for v_r in speeds:
                for v_o in obstacle_speeds:
                    for w in tracking_rates:
                        rate, _, _ = boundary_rate(theta, phi, v_r, v_o, w, p11, p12, p22, level, use_ball, d_d, k, omega_max)
                        if rate > best:
                            best = rate
                            arg = (theta, phi, v_r, v_o, w)
    return best, arg
