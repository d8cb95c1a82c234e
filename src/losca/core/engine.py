"""The simulation kernels: commands at one instant, one zero-order-hold step, a run, a batch.

One physics: the single run (``losca.sim``), the continuous reference (``losca.reference``) and the
batch loop below all evaluate :func:`commands`; the runs propagate with :func:`hold_step`.

The hot functions take and return scalars and tuples only: numba reference-counts every array
argument on every call (about 14 ns each), which would dominate a step.
"""

import math

import numpy as np
from numba import njit, prange

from .geometry import cross_track, distance, eta_angle, los_angle, wrap_angle
from .kinematics import propagate_arc_dir
from .baselines import full_info_command
from .laws import (
    attacker_speed,
    attacker_turn_rate,
    initial_law_state,
    law_params,
    los_command,
    observe,
    saturate,
    threat_confirmed,
    tracking_speed,
    tracking_turn_rate,
)
from .sensors import frame, is_ideal, sensor_params, slew, track
from .layout import (
    LAW_CODE,
    LAW_COAST_TIME,
    LAW_FULL_INFO,
    LAW_NONE,
    NR,
    P_HEADING_GAIN,
    P_PROTECT_RADIUS,
    SEN_FRAME_DT,
    SEN_LATENCY,
    SEN_R_ACQ,
    OBSTACLE_STRAIGHT,
    P_COAST,
    S_EXTRA_PATH,
    S_HOLDS,
    SW_MODE,
    SW_T_OFF,
    SW_T_ON,
    SWITCH_DETECTION,
    SWITCH_TIME,
    OBS_ETA_OMEGA,
    OBS_ETA_V,
    OBS_KIND,
    OBS_OMEGA_MAX,
    OBS_SPEED,
    OBS_SPEED_MAX,
    OBS_SPEED_MIN,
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
    P_PATH_RADIUS,
    P_PATH_UX,
    P_PATH_UY,
    P_PATH_X,
    P_PATH_Y,
    P_STOP_AFTER,
    P_STOP_DISTANCE,
    P_STOP_RANGE,
    P_TASK,
    P_VO,
    P_VO_MAX,
    P_VO_MIN,
    P_VR,
    P_VR_MAX,
    P_VR_MIN,
    P_VT_RATE,
    P_VT_SPEED,
    S_FIRST_ON,
    S_MAX_DEVIATION,
    S_MIN_D,
    S_PATH_LENGTH,
    S_STEPS,
    S_STEPS_ON,
    S_T_MIN_D,
    TASK_VIRTUAL_TARGET,
    UAV_BTR,
    UAV_ETA_OMEGA,
    UAV_ETA_V,
    UAV_M_GAIN,
    UAV_OMEGA_MAX,
    UAV_OMEGA_TR,
    UAV_SPEED,
    UAV_SPEED_MAX,
    UAV_SPEED_MIN,
    UAV_TASK,
    UAV_VT_RATE,
    UAV_VT_SPEED,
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
from .switching import switch_params, update_switch

# commands tuple returned by `commands`
U_VR = 0
U_OMEGA_TR = 1
U_OMEGA_CA = 2
U_OMEGA_R = 3
U_VO = 4
U_OMEGA_O = 5


@njit(cache=True)
def uav_params(p):
    """The UAV's parameter tuple (indices UAV_*) from the parameter vector."""
    return (
        p[P_TASK], p[P_VR], p[P_VR_MIN], p[P_VR_MAX], p[P_OMEGA_MAX], p[P_OMEGA_TR],
        p[P_VT_SPEED], p[P_VT_RATE], p[P_ETA_V], p[P_ETA_OMEGA], p[P_M_GAIN], p[P_BTR],
    )  # fmt: skip


@njit(cache=True)
def obstacle_params(p):
    """The obstacle's parameter tuple (indices OBS_*) from the parameter vector."""
    return (p[P_OBSTACLE], p[P_VO], p[P_VO_MIN], p[P_VO_MAX], p[P_BO], p[P_ETA_VO], p[P_ETA_WO])


@njit(cache=True)
def scheduled_rate(t, schedule_t, schedule_w):
    """Piecewise-constant turn rate: ``schedule_w[i]`` from ``schedule_t[i]`` on, 0 before the first.

    NaN times pad a schedule and are never reached.
    """
    rate = 0.0
    for i in range(schedule_t.shape[0]):
        if t >= schedule_t[i]:
            rate = schedule_w[i]
        else:
            break
    return rate


@njit(cache=True)
def commands(t, x, omega_ca, uav, obstacle, scheduled_turn_rate):
    """The task, obstacle and total turn-rate commands at time ``t`` for the state tuple ``x``, given the
    avoidance command ``omega_ca`` (computed by the caller: :func:`avoidance_command`). Total UAV turn
    rate saturated, Eq. (13).

    Returns
    -------
    tuple
        (V_r [m/s], omega_tr, omega_ca, omega_r [rad/s], V_o [m/s], omega_o [rad/s]), indices U_*.
    """
    x_r = x[X_XR]
    y_r = x[X_YR]
    psi_r = x[X_PSIR]
    if int(uav[UAV_TASK]) == TASK_VIRTUAL_TARGET:
        v_r = tracking_speed(
            x_r, y_r, psi_r, x[X_XVT], x[X_YVT], x[X_PSIVT],
            uav[UAV_VT_SPEED], uav[UAV_ETA_V], uav[UAV_SPEED_MIN], uav[UAV_SPEED_MAX],
        )  # fmt: skip
        omega_tr = tracking_turn_rate(
            x_r, y_r, psi_r, x[X_XVT], x[X_YVT], x[X_PSIVT],
            uav[UAV_VT_RATE], uav[UAV_ETA_OMEGA], uav[UAV_M_GAIN], uav[UAV_BTR],
        )  # fmt: skip
    else:
        v_r = uav[UAV_SPEED]
        omega_tr = uav[UAV_OMEGA_TR]
    b = uav[UAV_OMEGA_MAX]
    omega_r = saturate(omega_tr + omega_ca, -b, b)

    kind = int(obstacle[OBS_KIND])
    if kind == OBSTACLE_STATIC:
        v_o = 0.0
        omega_o = 0.0
    elif kind == OBSTACLE_ATTACKER:
        v_o = attacker_speed(
            x[X_XO], x[X_YO], x[X_PSIO], x_r, y_r, obstacle[OBS_ETA_V], obstacle[OBS_SPEED_MIN], obstacle[OBS_SPEED_MAX]
        )
        omega_o = attacker_turn_rate(x[X_XO], x[X_YO], x[X_PSIO], x_r, y_r, obstacle[OBS_ETA_OMEGA], obstacle[OBS_OMEGA_MAX])
    elif kind == OBSTACLE_TURN_SCHEDULE:
        v_o = obstacle[OBS_SPEED]
        omega_o = scheduled_turn_rate
    else:
        v_o = obstacle[OBS_SPEED]
        omega_o = 0.0
    return (v_r, omega_tr, omega_ca, omega_r, v_o, omega_o)


@njit(cache=True)
def heading_directions(x):
    """(cos, sin) of the UAV, obstacle and virtual-target headings of ``x``: the companion of :func:`hold_step`."""
    return (
        math.cos(x[X_PSIR]), math.sin(x[X_PSIR]),
        math.cos(x[X_PSIO]), math.sin(x[X_PSIO]),
        math.cos(x[X_PSIVT]), math.sin(x[X_PSIVT]),
    )  # fmt: skip


@njit(cache=True)
def hold_step(x, dirs, u, uav, dt):
    """Propagate every vehicle exactly over one hold of length ``dt`` with the commands ``u``.

    ``dirs`` carries (cos, sin) of the three headings (see :func:`propagate_arc_dir`). Returns the new
    state tuple (headings wrapped to (-pi, pi]) and the new ``dirs``.
    """
    xr, yr, psir, cr, sr = propagate_arc_dir(x[X_XR], x[X_YR], x[X_PSIR], dirs[0], dirs[1], u[U_VR], u[U_OMEGA_R], dt)
    xo, yo, psio, co, so = propagate_arc_dir(x[X_XO], x[X_YO], x[X_PSIO], dirs[2], dirs[3], u[U_VO], u[U_OMEGA_O], dt)
    xv, yv, psiv, cv, sv = x[X_XVT], x[X_YVT], x[X_PSIVT], dirs[4], dirs[5]
    if int(uav[UAV_TASK]) == TASK_VIRTUAL_TARGET:
        xv, yv, psiv, cv, sv = propagate_arc_dir(xv, yv, psiv, cv, sv, uav[UAV_VT_SPEED], uav[UAV_VT_RATE], dt)
    state = (xr, yr, wrap_angle(psir), xo, yo, wrap_angle(psio), xv, yv, wrap_angle(psiv))
    return state, (cr, sr, co, so, cv, sv)


@njit(cache=True)
def avoidance_command(t, x, switch_on, law, law_state, uav, obstacle, scheduled_turn_rate, full_info):
    """omega_ca from the configured law: (omega_ca, new law state).

    An LOS-only law sees (t, psi_r) and its own memory of measured bearings only. A full-information
    baseline (``full_info``: (protected radius, heading gain)) reads the TRUE relative state.
    """
    code = int(law[LAW_CODE])
    if code == LAW_NONE:
        return 0.0, law_state
    if code >= LAW_FULL_INFO:
        if switch_on == 0.0:
            return 0.0, law_state
        u = commands(t, x, 0.0, uav, obstacle, scheduled_turn_rate)
        omega = full_info_command(
            code, x[X_XO] - x[X_XR], x[X_YO] - x[X_YR], u[U_VO] * math.cos(x[X_PSIO]), u[U_VO] * math.sin(x[X_PSIO]),
            x[X_PSIR], u[U_VR], full_info[0], full_info[1], uav[UAV_OMEGA_MAX],
        )  # fmt: skip
        return omega, law_state
    return los_command(t, x[X_PSIR], switch_on, law_state, law)


@njit(cache=True, inline="always")
def guidance_step(t, x, bearing, stamp, on, law_state, law, sw, uav, obstacle, scheduled_turn_rate, full_info):
    """One control step of guidance on the latest bearing (``stamp``: its capture time, -inf: none).

    The law takes in the bearing, the switch sees whether a recent (and, with the threat test, a
    near-constant) bearing exists, and the law commands. Returns (switch state, law state, omega_ca).
    Inlined into its callers: returned as a nested tuple from a call, it costs the kernel about 10 %.
    """
    law_state = observe(bearing, stamp, law_state, law)
    seen = 1.0 if (t - stamp <= law[LAW_COAST_TIME] and threat_confirmed(law_state, law)) else 0.0
    on = update_switch(t, seen, on, sw)
    omega_ca, law_state = avoidance_command(t, x, on, law, law_state, uav, obstacle, scheduled_turn_rate, full_info)
    return on, law_state, omega_ca


@njit(cache=True)
def _entry_time(rx, ry, vx, vy, radius):
    """First s >= 0 with |r + v s| <= radius for linear relative motion (inf if never; 0 if inside)."""
    if radius <= 0.0:
        return math.inf
    rr = rx * rx + ry * ry
    if rr <= radius * radius:
        return 0.0
    vv = vx * vx + vy * vy
    rv = rx * vx + ry * vy
    if vv == 0.0 or rv >= 0.0:
        return math.inf
    disc = rv * rv - vv * (rr - radius * radius)
    if disc < 0.0:
        return math.inf
    return (-rv - math.sqrt(disc)) / vv


@njit(cache=True)
def _opening_beyond_time(rx, ry, vx, vy, radius):
    """First s >= 0 at which the range both opens and exceeds ``radius`` (inf if never)."""
    vv = vx * vx + vy * vy
    if vv == 0.0:
        return math.inf
    rv = rx * vx + ry * vy
    s_cpa = max(0.0, -rv / vv)
    rr = rx * rx + ry * ry
    disc = rv * rv - vv * (rr - radius * radius)
    if disc <= 0.0:
        return s_cpa  # never inside the radius
    return max(s_cpa, (-rv + math.sqrt(disc)) / vv)


@njit(cache=True)
def coast_holds(i, n_steps, dt, x, u, on, sw, r_acq, stop_range, stop_after, stop_distance, next_change):
    """How many holds from step ``i`` can be covered by one exact hold because nothing can change.

    Applies while the switch is off and both vehicles fly straight with constant commands (the
    caller checks the task and the obstacle kind): the relative motion is then linear, so the next
    sample at which the detector could acquire, the time switch turn on, the early stop fire or the
    obstacle's schedule change is known in closed form. Stops two samples short of it; the regular
    steps take over there. Returns 0 when coasting does not apply.
    """
    if on != 0.0 or u[U_OMEGA_R] != 0.0 or u[U_OMEGA_O] != 0.0:
        return 0
    t = i * dt
    rx = x[X_XO] - x[X_XR]
    ry = x[X_YO] - x[X_YR]
    vx = u[U_VO] * math.cos(x[X_PSIO]) - u[U_VR] * math.cos(x[X_PSIR])
    vy = u[U_VO] * math.sin(x[X_PSIO]) - u[U_VR] * math.sin(x[X_PSIR])
    limit = n_steps * dt - t
    mode = int(sw[SW_MODE])
    if mode == SWITCH_TIME:
        if t < sw[SW_T_ON]:
            limit = min(limit, sw[SW_T_ON] - t)
        elif t < sw[SW_T_OFF]:
            return 0
    elif mode == SWITCH_DETECTION:
        limit = min(limit, _entry_time(rx, ry, vx, vy, r_acq))
    limit = min(limit, _entry_time(rx, ry, vx, vy, stop_distance))
    if stop_range < math.inf:
        limit = min(limit, max(stop_after - t, _opening_beyond_time(rx, ry, vx, vy, stop_range)))
    limit = min(limit, next_change - t)
    holds = int(math.floor(limit / dt)) - 2
    return max(0, min(holds, n_steps - i))


@njit(cache=True)
def _record_row(out, i, t, x, u, switch_on, bearing, stamp):
    lam = los_angle(x[X_XR], x[X_YR], x[X_XO], x[X_YO])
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
    out[i, 12] = lam
    out[i, 13] = eta_angle(x[X_PSIR], lam)
    out[i, 14] = distance(x[X_XR], x[X_YR], x[X_XO], x[X_YO])
    out[i, 15] = u[U_OMEGA_TR]
    out[i, 16] = u[U_OMEGA_CA]
    out[i, 17] = u[U_OMEGA_R]
    out[i, 18] = u[U_OMEGA_O]
    out[i, 19] = switch_on
    out[i, 20] = bearing
    out[i, 21] = stamp if stamp > -math.inf else math.nan


@njit(cache=True)
def simulate_kernel(x0, p, schedule_t, schedule_w, n_steps, switch0, seed, record, summary):
    """Fly up to ``n_steps`` control periods from ``x0`` under zero-order hold.

    At each step t_i = i dt: update the switch from the detector, evaluate :func:`commands`, record,
    propagate exactly to t_{i+1} with :func:`hold_step`. The minimum distance is taken over each
    hold's relative chord (the relative motion is linear to within O(omega dt^2)), not only at the
    samples. The run stops early once resolved: from t = p[P_STOP_AFTER] on, with the range opening
    beyond p[P_STOP_RANGE], or with the range below p[P_STOP_DISTANCE].

    With p[P_COAST] set, stretches where nothing can change (see :func:`coast_holds`) are covered by
    one exact hold; the relative motion is then a straight chord, so the minimum distance, the
    deviation (linear along the chord) and the recorded rows are the same as step by step, up to
    rounding.

    Parameters
    ----------
    x0 : ndarray (NX,)
        Initial state (not modified).
    seed : uint64
        Seed of the encounter's sensor noise and dropout stream (:mod:`losca.core.random`).
    record : ndarray (n_steps + 1, NR) or (0, NR)
        Time series written here when it has rows; row i holds the state at t_i and the commands
        computed there (the last row's commands are not applied). Rows after an early stop are NaN.
    summary : ndarray (NS,)
        Receives the S_* summary.

    Returns
    -------
    ndarray (NX,)
        The state at the last step flown.
    """
    dt = p[P_DT]
    uav = uav_params(p)
    law = law_params(p)
    obstacle = obstacle_params(p)
    sw = switch_params(p)
    sen = sensor_params(p)
    ideal = is_ideal(sen)
    r_acq = sen[SEN_R_ACQ]
    full_info = (p[P_PROTECT_RADIUS], p[P_HEADING_GAIN])
    uses_bearing = int(law[LAW_CODE]) != LAW_NONE or int(sw[SW_MODE]) == SWITCH_DETECTION
    law_state = initial_law_state(law)
    kind = int(obstacle[OBS_KIND])
    scheduled = kind == OBSTACLE_TURN_SCHEDULE
    may_coast = (
        p[P_COAST] != 0.0
        and int(uav[UAV_TASK]) != TASK_VIRTUAL_TARGET
        and (kind == OBSTACLE_STATIC or kind == OBSTACLE_STRAIGHT or scheduled)
    )
    path_x, path_y, path_ux, path_uy, path_radius = p[P_PATH_X], p[P_PATH_Y], p[P_PATH_UX], p[P_PATH_UY], p[P_PATH_RADIUS]
    stop_range, stop_after, stop_distance = p[P_STOP_RANGE], p[P_STOP_AFTER], p[P_STOP_DISTANCE]
    x = (x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], x0[6], x0[7], x0[8])
    dirs = heading_directions(x)
    keep = record.shape[0] > 0
    on = switch0
    ax = x[X_XO] - x[X_XR]
    ay = x[X_YO] - x[X_YR]
    d = math.sqrt(ax * ax + ay * ay)
    min_d = d
    t_min = 0.0
    steps_on = 0
    first_on = math.inf
    max_dev = 0.0
    path = 0.0
    flown = n_steps
    holds = 0
    # sensor state: track flag, gimbal pan, dropout chain, frame clock, noise stream, latency queue
    tracked = 0.0
    gimbal = 0.0
    bad = 0.0
    rng = seed
    next_frame = 0.0
    frame_dt = sen[SEN_FRAME_DT]
    depth = 1 if ideal else int(math.ceil(sen[SEN_LATENCY] / max(frame_dt, dt))) + 2
    queue_t = np.empty(depth)
    queue_b = np.empty(depth)
    queue_s = np.empty(depth)
    queue_head = 0
    queue_len = 0
    bearing = math.nan
    stamp = -math.inf
    i = 0
    while True:
        t = i * dt
        if uses_bearing and (tracked != 0.0 or d <= r_acq):
            lam = los_angle(x[X_XR], x[X_YR], x[X_XO], x[X_YO])
            azimuth = wrap_angle(lam - x[X_PSIR])
            tracked, gimbal = track(tracked, gimbal, azimuth, d, sen)
            if tracked != 0.0:
                if ideal:
                    bearing, stamp = lam, t
                else:
                    gimbal = slew(gimbal, azimuth, sen, dt)
                    if t >= next_frame:
                        next_frame = max(next_frame + frame_dt, t - frame_dt) if frame_dt > 0.0 else t
                        rng, bad, measured = frame(rng, bad, lam, x[X_PSIR], gimbal, sen)
                        if measured == measured and queue_len < depth:
                            slot = (queue_head + queue_len) % depth
                            queue_t[slot] = t + sen[SEN_LATENCY]
                            queue_b[slot] = measured
                            queue_s[slot] = t
                            queue_len += 1
        while queue_len > 0 and queue_t[queue_head] <= t:
            bearing, stamp = queue_b[queue_head], queue_s[queue_head]
            queue_head = (queue_head + 1) % depth
            queue_len -= 1
        rate = scheduled_rate(t, schedule_t, schedule_w) if scheduled else 0.0
        on, law_state, omega_ca = guidance_step(t, x, bearing, stamp, on, law_state, law, sw, uav, obstacle, rate, full_info)
        u = commands(t, x, omega_ca, uav, obstacle, rate)
        dev = cross_track(x[X_XR], x[X_YR], path_x, path_y, path_ux, path_uy, path_radius)
        if dev > max_dev:
            max_dev = dev
        if keep:
            _record_row(record, i, t, x, u, on, bearing, stamp)
        if i == n_steps:
            break
        if on != 0.0:
            steps_on += 1
            if first_on == math.inf:
                first_on = t
        span = 1
        if may_coast:
            next_change = math.inf
            if scheduled:
                for k in range(schedule_t.shape[0]):
                    if schedule_t[k] > t:
                        next_change = schedule_t[k]
                        break
            if tracked == 0.0 and queue_len == 0:
                span = max(1, coast_holds(i, n_steps, dt, x, u, on, sw, r_acq, stop_range, stop_after, stop_distance, next_change))
        if span > 1:
            start = x
            start_dirs = dirs
            if keep:
                for k in range(1, span):
                    mid, _ = hold_step(start, start_dirs, u, uav, k * dt)
                    _record_row(record, i + k, (i + k) * dt, mid, u, on, bearing, stamp)
        else:
            holds += 1
        x, dirs = hold_step(x, dirs, u, uav, span * dt)
        path += u[U_VR] * span * dt
        bx = x[X_XO] - x[X_XR]
        by = x[X_YO] - x[X_YR]
        ex = bx - ax
        ey = by - ay
        ee = ex * ex + ey * ey
        frac = 0.0
        if ee > 0.0:
            frac = min(1.0, max(0.0, -(ax * ex + ay * ey) / ee))
        cx = ax + frac * ex
        cy = ay + frac * ey
        seg_d = math.sqrt(cx * cx + cy * cy)
        if seg_d < min_d:
            min_d = seg_d
            t_min = t + frac * span * dt
        d_next = math.sqrt(bx * bx + by * by)
        i += span
        if span == 1 and ((d_next > stop_range and d_next > d and t >= stop_after) or d_next < stop_distance):
            flown = i
            if keep:
                t_end = flown * dt
                rate = scheduled_rate(t_end, schedule_t, schedule_w) if scheduled else 0.0
                omega_end, _ = avoidance_command(t_end, x, on, law, law_state, uav, obstacle, rate, full_info)
                _record_row(record, flown, t_end, x, commands(t_end, x, omega_end, uav, obstacle, rate), on, bearing, stamp)
                record[flown + 1 :, :] = np.nan
            break
        ax = bx
        ay = by
        d = d_next
    summary[S_MIN_D] = min_d
    summary[S_T_MIN_D] = t_min
    summary[S_STEPS_ON] = steps_on
    summary[S_STEPS] = flown
    summary[S_MAX_DEVIATION] = max_dev
    summary[S_PATH_LENGTH] = path
    summary[S_FIRST_ON] = first_on
    summary[S_HOLDS] = holds
    if path_radius == 0.0:
        summary[S_EXTRA_PATH] = path - ((x[X_XR] - x0[X_XR]) * path_ux + (x[X_YR] - x0[X_YR]) * path_uy)
    else:
        summary[S_EXTRA_PATH] = math.nan
    out = np.empty(len(x0))
    for k in range(len(x0)):
        out[k] = x[k]
    return out


@njit(cache=True, parallel=True)
def simulate_batch(x0, p, schedule_t, schedule_w, n_steps, switch0, seeds, summaries):
    """Fly every row of ``x0`` / ``p`` with :func:`simulate_kernel`, in parallel over encounters.

    ``schedule_t`` / ``schedule_w`` are (N, M) arrays; a row's schedule is its entries up to the first
    NaN time (pad with NaN).
    """
    empty = np.empty((0, NR))
    for j in prange(x0.shape[0]):
        simulate_kernel(x0[j], p[j], schedule_t[j], schedule_w[j], n_steps, switch0[j], seeds[j], empty, summaries[j])
