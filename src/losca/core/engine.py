"""The simulation kernels: commands at one instant, one zero-order-hold step, a run, a batch.

One physics: the single run (``losca.sim``), the continuous reference (``losca.reference``) and the
batch loop below all evaluate :func:`commands` and propagate with :func:`hold_step`.
"""

import math

import numpy as np
from numba import njit, prange

from .geometry import distance, eta_angle, los_angle, wrap_angle
from .kinematics import propagate_arc
from .switching import update_switch
from .laws import (
    attacker_speed,
    attacker_turn_rate,
    los_law,
    saturate,
    tracking_speed,
    tracking_turn_rate,
)
from .layout import (
    NR,
    OBSTACLE_ATTACKER,
    OBSTACLE_STATIC,
    OBSTACLE_TURN_SCHEDULE,
    P_BO,
    P_BTR,
    P_DT,
    P_ETA_OMEGA,
    P_ETA_V,
    P_ETA_VO,
    P_ETA_WO,
    P_M_GAIN,
    P_OBSTACLE,
    P_OMEGA_MAX,
    P_OMEGA_TR,
    P_TASK,
    P_VO,
    P_VO_MAX,
    P_VO_MIN,
    P_VR,
    P_VR_MAX,
    P_VR_MIN,
    P_VT_RATE,
    P_VT_SPEED,
    S_MIN_D,
    S_STEPS,
    S_STEPS_ON,
    S_T_MIN_D,
    TASK_VIRTUAL_TARGET,
    X_PSIO,
    X_PSIR,
    X_PSIVT,
    X_XO,
    X_XR,
    X_XVT,
    X_YO,
    X_YR,
    X_YVT,
)

# commands vector u (returned by `commands`)
U_VR = 0
U_OMEGA_TR = 1
U_OMEGA_CA = 2
U_OMEGA_R = 3
U_VO = 4
U_OMEGA_O = 5
U_LAMBDA = 6
NU = 7


@njit(cache=True)
def scheduled_rate(t, schedule_t, schedule_w):
    """Piecewise-constant turn rate: ``schedule_w[i]`` from ``schedule_t[i]`` on, 0 before the first."""
    rate = 0.0
    for i in range(schedule_t.shape[0]):
        if t >= schedule_t[i]:
            rate = schedule_w[i]
        else:
            break
    return rate


@njit(cache=True)
def commands(t, x, switch_on, p, schedule_t, schedule_w, u):
    """Evaluate every law at time ``t`` for state ``x`` and write the commands into ``u``.

    The avoidance law receives (t, psi_r, lambda) only. Total UAV turn rate saturated, Eq. (13).
    """
    x_r = x[X_XR]
    y_r = x[X_YR]
    psi_r = x[X_PSIR]
    if int(p[P_TASK]) == TASK_VIRTUAL_TARGET:
        v_r = tracking_speed(
            x_r, y_r, psi_r, x[X_XVT], x[X_YVT], x[X_PSIVT], p[P_VT_SPEED], p[P_ETA_V], p[P_VR_MIN], p[P_VR_MAX]
        )
        omega_tr = tracking_turn_rate(
            x_r, y_r, psi_r, x[X_XVT], x[X_YVT], x[X_PSIVT], p[P_VT_RATE], p[P_ETA_OMEGA], p[P_M_GAIN], p[P_BTR]
        )
    else:
        v_r = p[P_VR]
        omega_tr = p[P_OMEGA_TR]
    lam = los_angle(x_r, y_r, x[X_XO], x[X_YO])
    omega_ca = los_law(t, psi_r, lam, p) if switch_on != 0.0 else 0.0
    b = p[P_OMEGA_MAX]
    omega_r = saturate(omega_tr + omega_ca, -b, b)

    kind = int(p[P_OBSTACLE])
    if kind == OBSTACLE_STATIC:
        v_o = 0.0
        omega_o = 0.0
    elif kind == OBSTACLE_ATTACKER:
        v_o = attacker_speed(x[X_XO], x[X_YO], x[X_PSIO], x_r, y_r, p[P_ETA_VO], p[P_VO_MIN], p[P_VO_MAX])
        omega_o = attacker_turn_rate(x[X_XO], x[X_YO], x[X_PSIO], x_r, y_r, p[P_ETA_WO], p[P_BO])
    elif kind == OBSTACLE_TURN_SCHEDULE:
        v_o = p[P_VO]
        omega_o = scheduled_rate(t, schedule_t, schedule_w)
    else:
        v_o = p[P_VO]
        omega_o = 0.0
    u[U_VR] = v_r
    u[U_OMEGA_TR] = omega_tr
    u[U_OMEGA_CA] = omega_ca
    u[U_OMEGA_R] = omega_r
    u[U_VO] = v_o
    u[U_OMEGA_O] = omega_o
    u[U_LAMBDA] = lam


@njit(cache=True)
def hold_step(x, u, p, dt):
    """Propagate every vehicle exactly over one hold of length ``dt`` with the commands ``u``."""
    xr, yr, psir = propagate_arc(x[X_XR], x[X_YR], x[X_PSIR], u[U_VR], u[U_OMEGA_R], dt)
    x[X_XR] = xr
    x[X_YR] = yr
    x[X_PSIR] = wrap_angle(psir)
    xo, yo, psio = propagate_arc(x[X_XO], x[X_YO], x[X_PSIO], u[U_VO], u[U_OMEGA_O], dt)
    x[X_XO] = xo
    x[X_YO] = yo
    x[X_PSIO] = wrap_angle(psio)
    if int(p[P_TASK]) == TASK_VIRTUAL_TARGET:
        xv, yv, psiv = propagate_arc(x[X_XVT], x[X_YVT], x[X_PSIVT], p[P_VT_SPEED], p[P_VT_RATE], dt)
        x[X_XVT] = xv
        x[X_YVT] = yv
        x[X_PSIVT] = wrap_angle(psiv)


@njit(cache=True)
def _segment_closest(ax, ay, bx, by):
    """Closest approach to the origin of the segment from relative position a to b: (dist, fraction)."""
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    s = 0.0
    if ee > 0.0:
        s = min(1.0, max(0.0, -(ax * ex + ay * ey) / ee))
    return math.hypot(ax + s * ex, ay + s * ey), s


@njit(cache=True)
def _record_row(out, i, t, x, u, switch_on):
    out[i, 0] = t
    out[i, 1] = x[X_XR]
    out[i, 2] = x[X_YR]
    out[i, 3] = x[X_PSIR]
    out[i, 4] = u[U_VR]
    out[i, 5] = x[X_XO]
    out[i, 6] = x[X_YO]
    out[i, 7] = x[X_PSIO]
    out[i, 8] = u[U_VO]
    out[i, 9] = x[X_XVT]
    out[i, 10] = x[X_YVT]
    out[i, 11] = x[X_PSIVT]
    out[i, 12] = u[U_LAMBDA]
    out[i, 13] = eta_angle(x[X_PSIR], u[U_LAMBDA])
    out[i, 14] = distance(x[X_XR], x[X_YR], x[X_XO], x[X_YO])
    out[i, 15] = u[U_OMEGA_TR]
    out[i, 16] = u[U_OMEGA_CA]
    out[i, 17] = u[U_OMEGA_R]
    out[i, 18] = u[U_OMEGA_O]
    out[i, 19] = switch_on


@njit(cache=True)
def simulate_kernel(x0, p, schedule_t, schedule_w, n_steps, switch0, record, summary):
    """Fly ``n_steps`` control periods from ``x0`` under zero-order hold.

    At each step t_i = i dt: update the switch from the detector, evaluate :func:`commands`, record,
    propagate exactly to t_{i+1}. The minimum distance is taken over each hold's relative chord,
    not only at the samples.

    Parameters
    ----------
    x0 : ndarray (NX,)
        Initial state (not modified).
    record : ndarray (n_steps + 1, NR) or (0, NR)
        Time series written here when it has rows; row i holds the state at t_i and the commands
        computed there (the last row's commands are not applied).
    summary : ndarray (NS,)
        Receives the S_* summary.
    """
    dt = p[P_DT]
    x = x0.copy()
    u = np.empty(NU)
    keep = record.shape[0] > 0
    on = switch0
    min_d = distance(x[X_XR], x[X_YR], x[X_XO], x[X_YO])
    t_min = 0.0
    steps_on = 0
    for i in range(n_steps + 1):
        t = i * dt
        d = distance(x[X_XR], x[X_YR], x[X_XO], x[X_YO])
        on = update_switch(t, d, on, p)
        commands(t, x, on, p, schedule_t, schedule_w, u)
        if keep:
            _record_row(record, i, t, x, u, on)
        if i == n_steps:
            break
        if on != 0.0:
            steps_on += 1
        ax = x[X_XO] - x[X_XR]
        ay = x[X_YO] - x[X_YR]
        hold_step(x, u, p, dt)
        seg_d, s = _segment_closest(ax, ay, x[X_XO] - x[X_XR], x[X_YO] - x[X_YR])
        if seg_d < min_d:
            min_d = seg_d
            t_min = t + s * dt
    summary[S_MIN_D] = min_d
    summary[S_T_MIN_D] = t_min
    summary[S_STEPS_ON] = steps_on
    summary[S_STEPS] = n_steps
    return x


@njit(cache=True, parallel=True)
def simulate_batch(x0, p, schedule_t, schedule_w, n_steps, switch0, summaries):
    """Fly every row of ``x0`` / ``p`` with :func:`simulate_kernel`, in parallel over encounters."""
    empty = np.empty((0, NR))
    for j in prange(x0.shape[0]):
        simulate_kernel(x0[j], p[j], schedule_t[j], schedule_w[j], n_steps, switch0[j], empty, summaries[j])

