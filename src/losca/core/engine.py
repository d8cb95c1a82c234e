"""The simulation kernels: nominal commands at one instant, one zero-order-hold step, a run, a batch.

One physics: every run is a row of :func:`simulate_batch` (a single run is a one-row batch), the
continuous reference (``losca.flight.reference``) evaluates the same :func:`commands`, and the 6-DOF
loop the same :func:`guidance_step` and :func:`~losca.core.sensors.sense`.

The hot functions take and return scalars and tuples; the few arrays the step loop touches (the
sensor's latency queue, a turn schedule, a track, the further intruders' state) are views without a
reference count (:func:`~losca.core.views.borrowed`): numba counts references to every array a function
receives or slices, an atomic operation each time, which took 40 % of a step. Every row group is a
tuple whose layout is declared once below (or in the module that owns it) and indexed by name.
"""

import math

import numpy as np
from numba import njit, types
from numba.extending import overload
from numba.np.unsafe.ndarray import to_fixed_tuple

from .dispatch import FIRST_ENGAGED, SUM, CommandNaNError, law_command, law_memory, law_memory_from_row, law_memory_to_row, law_parameters
from .geometry import cross_track, distance, eta_angle, los_angle, wrap_angle
from .kinematics import propagate_arc_dir
from .laws import attacker_speed, attacker_turn_rate, saturate, track_bearing, tracking_speed, tracking_turn_rate
from .layout import layout
from .random import jumped
from .sensors import SENSOR, SENSOR_MEMORY, is_ideal, queue_depth, sense
from .separation import chord_closest, chord_inside, may_come_within, wcv_horizontal, wcv_vertical
from .switching import DETECTION, NEVER, SWITCH, THREAT_MEMORY, TIME, threat_test, update_switch
from .views import borrowed

STATE = layout("State", "x_r y_r psi_r x_o y_o psi_o x_vt y_vt psi_vt")
"""UAV, obstacle and virtual-target positions [m] and headings [rad]."""

TASK_STRAIGHT = 0.0  # constant speed, constant turn rate (usually 0)
TASK_VIRTUAL_TARGET = 1.0  # tracking laws (14), (15)

UAV = layout("Uav", "task speed speed_min speed_max turn_rate_max turn_rate vt_speed vt_turn_rate eta_v eta_omega m vt_turn_rate_max altitude")
"""task code; speed, speed_min, speed_max [m/s]; turn_rate_max b of Eq. (13) [rad/s]; turn_rate of the
straight task [rad/s]; the virtual target's speed [m/s] and turn rate [rad/s]; eta_v, eta_omega, m and
b_tr [rad/s] of Eqs. (14)-(15); the (level) flight altitude [m]."""

OBSTACLE_STATIC = 0.0
OBSTACLE_STRAIGHT = 1.0
OBSTACLE_TURN_SCHEDULE = 2.0  # piecewise-constant turn rate at constant speed
OBSTACLE_ATTACKER = 3.0  # pursuit laws of Section 4.2
OBSTACLE_TRACK = 4.0  # a sampled 3-D track: positions every track_dt, straight between samples

OBSTACLE = layout("Obstacle", "kind speed speed_min speed_max turn_rate_max eta_v eta_omega altitude track_dt")
"""kind code; speed (static/straight/schedule), speed_min, speed_max (attacker) [m/s]; the attacker's
turn-rate bound [rad/s] and gains; the altitude of a level obstacle [m]; a track's sample period [s]."""

INTRUDER = layout("Intruder", "x y psi speed altitude")
"""A further intruder: initial position [m] and heading [rad], its constant speed [m/s] (straight flight)
and level altitude [m]. A row with a NaN ``x`` pads a batch whose encounters have fewer intruders."""

MAX_INTRUDERS = 8
"""The most intruders an encounter may have (the obstacle and seven further ones)."""

RUN = layout(
    "Run",
    "dt coast stop_range stop_after stop_distance path_x path_y path_ux path_uy path_radius"
    " nmac_radius nmac_height wc_dthr wc_zthr wc_tthr wc_tcoa",
)
"""control period [s]; coast (1: cover quiet stretches by one exact hold); early stop once the range
opens beyond stop_range [m] from stop_after [s] on, or falls below stop_distance [m]; the nominal path
of the cross-track deviation: a point of the line or the circle's centre [m], the line's unit
direction, the circle's radius [m] (0: a line); the NMAC cylinder's radius and half height [m] (radius
0: not evaluated); the well-clear thresholds DTHR, ZTHR [m], TTHR, TCOA [s] (DTHR 0: not evaluated)."""

RECORD = layout(
    "Record",
    "t x_r y_r psi_r v_r x_o y_o psi_o v_o x_vt y_vt psi_vt lam eta d omega_tr omega_ca omega_r omega_o switch bearing bearing_stamp",
)
RECORD_COLUMNS = tuple("lambda" if name == "lam" else name for name in RECORD._fields)
"""Columns of a recorded time series: states [m, rad], speeds [m/s], the LOS angle, eta [rad], the
distance [m], the commands [rad/s], the switch, the delivered bearing [rad] and its capture time [s]."""

SUMMARY = layout(
    "Summary",
    "min_distance time_of_min_distance steps_on steps max_deviation path_length first_on holds extra_path nmac lowc vertical_separation"
    " first_nmac_intruder",
)
"""minimum (horizontal) distance [m] and its time [s]; control steps with avoidance on; steps flown (fewer
after an early stop); maximum cross-track deviation [m]; path length [m]; first switch-on time [s] (inf:
never); holds integrated one by one; path flown less the progress along a straight nominal path [m]
(NaN: curved); 1 if the NMAC cylinder was entered, 1 if well clear was lost (0 where not evaluated);
the vertical separation at the minimum distance [m]; the intruder whose NMAC cylinder was entered first
(0: the obstacle, j: further intruder j; -1: none or not evaluated; within one hold the lowest number)."""

U_VR = 0  # the commands tuple of `commands`: V_r, omega_tr, omega_ca, omega_r, V_o, omega_o
U_OMEGA_TR = 1
U_OMEGA_CA = 2
U_OMEGA_R = 3
U_VO = 4
U_OMEGA_O = 5

MOTION_ARC = 0  # how hold_step moves the obstacle
MOTION_SCHEDULE = 1
MOTION_PLACED = 2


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
def obstacle_hold(xo, yo, psio, co, so, v_o, omega_o, t, span, schedule_t, schedule_w):
    """A turn-schedule obstacle over [t, t + span] [s] at speed ``v_o``: turning at ``omega_o`` up to the
    schedule's next change, then at each scheduled rate from its exact time on (the hold split there).

    Returns ``(x, y, psi, cos psi, sin psi)`` (psi not wrapped), as :func:`propagate_arc_dir`.
    """
    end = t + span
    now = t
    rate = omega_o
    for k in range(schedule_t.shape[0]):
        tk = schedule_t[k]
        if tk >= end:
            break
        if tk > now:
            xo, yo, psio, co, so = propagate_arc_dir(xo, yo, psio, co, so, v_o, rate, tk - now)
            now = tk
            rate = schedule_w[k]
    return propagate_arc_dir(xo, yo, psio, co, so, v_o, rate, end - now)


@njit(cache=True)
def task_command(x, uav):
    """The nominal task's (V_r [m/s], omega_tr [rad/s]) for the state tuple ``x``: Eqs. (14)-(15) or constant."""
    if uav[UAV.task] == TASK_VIRTUAL_TARGET:
        s = STATE
        v_r = tracking_speed(
            x[s.x_r], x[s.y_r], x[s.psi_r], x[s.x_vt], x[s.y_vt], x[s.psi_vt],
            uav[UAV.vt_speed], uav[UAV.eta_v], uav[UAV.speed_min], uav[UAV.speed_max],
        )  # fmt: skip
        omega_tr = tracking_turn_rate(
            x[s.x_r], x[s.y_r], x[s.psi_r], x[s.x_vt], x[s.y_vt], x[s.psi_vt],
            uav[UAV.vt_turn_rate], uav[UAV.eta_omega], uav[UAV.m], uav[UAV.vt_turn_rate_max],
        )  # fmt: skip
        return v_r, omega_tr
    return uav[UAV.speed], uav[UAV.turn_rate]


@njit(cache=True)
def obstacle_command(x, obstacle, scheduled_turn_rate):
    """The obstacle's (V_o [m/s], omega_o [rad/s]) for its kind."""
    kind = obstacle[OBSTACLE.kind]
    if kind == OBSTACLE_STATIC:
        return 0.0, 0.0
    if kind == OBSTACLE_ATTACKER:
        s = STATE
        v_o = attacker_speed(
            x[s.x_o], x[s.y_o], x[s.psi_o], x[s.x_r], x[s.y_r],
            obstacle[OBSTACLE.eta_v], obstacle[OBSTACLE.speed_min], obstacle[OBSTACLE.speed_max],
        )  # fmt: skip
        omega_o = attacker_turn_rate(
            x[s.x_o], x[s.y_o], x[s.psi_o], x[s.x_r], x[s.y_r], obstacle[OBSTACLE.eta_omega], obstacle[OBSTACLE.turn_rate_max]
        )
        return v_o, omega_o
    if kind == OBSTACLE_TURN_SCHEDULE:
        return obstacle[OBSTACLE.speed], scheduled_turn_rate
    return obstacle[OBSTACLE.speed], 0.0


@njit(cache=True)
def commands(t, x, omega_ca, uav, obstacle, scheduled_turn_rate):
    """The task, obstacle and total turn-rate commands at time ``t`` for the state tuple ``x``, given the
    avoidance command ``omega_ca``. Total UAV turn rate saturated, Eq. (13).

    Returns
    -------
    tuple
        (V_r [m/s], omega_tr, omega_ca, omega_r [rad/s], V_o [m/s], omega_o [rad/s]), indices U_*.
    """
    v_r, omega_tr = task_command(x, uav)
    v_o, omega_o = obstacle_command(x, obstacle, scheduled_turn_rate)
    b = uav[UAV.turn_rate_max]
    return (v_r, omega_tr, omega_ca, saturate(omega_tr + omega_ca, -b, b), v_o, omega_o)


@njit(cache=True)
def heading_directions(x):
    """(cos, sin) of the UAV, obstacle and virtual-target headings of ``x``: the companion of :func:`hold_step`."""
    s = STATE
    return (
        math.cos(x[s.psi_r]), math.sin(x[s.psi_r]),
        math.cos(x[s.psi_o]), math.sin(x[s.psi_o]),
        math.cos(x[s.psi_vt]), math.sin(x[s.psi_vt]),
    )  # fmt: skip


@njit(cache=True, inline="always")
def hold_step(x, dirs, u, uav, t, dt, obstacle_motion, schedule_t, schedule_w):
    """Propagate every vehicle exactly over the hold [t, t + dt] [s] with the commands ``u``.

    ``dirs`` carries (cos, sin) of the three headings (see :func:`propagate_arc_dir`). The obstacle
    moves by ``obstacle_motion``: MOTION_ARC (one arc at its commands), MOTION_SCHEDULE (its turn
    schedule, the hold split at the schedule's instants: :func:`obstacle_hold`) or MOTION_PLACED (left
    where it is: the caller places a tracked obstacle). Returns the new state tuple (headings wrapped to
    (-pi, pi]) and the new ``dirs``.
    """
    s = STATE
    xr, yr, psir, cr, sr = propagate_arc_dir(x[s.x_r], x[s.y_r], x[s.psi_r], dirs[0], dirs[1], u[U_VR], u[U_OMEGA_R], dt)
    xo, yo, psio, co, so = x[s.x_o], x[s.y_o], x[s.psi_o], dirs[2], dirs[3]
    if obstacle_motion == MOTION_ARC:
        xo, yo, psio, co, so = propagate_arc_dir(xo, yo, psio, co, so, u[U_VO], u[U_OMEGA_O], dt)
    elif obstacle_motion == MOTION_SCHEDULE:
        xo, yo, psio, co, so = obstacle_hold(xo, yo, psio, co, so, u[U_VO], u[U_OMEGA_O], t, dt, schedule_t, schedule_w)
    xv, yv, psiv, cv, sv = x[s.x_vt], x[s.y_vt], x[s.psi_vt], dirs[4], dirs[5]
    if uav[UAV.task] == TASK_VIRTUAL_TARGET:
        xv, yv, psiv, cv, sv = propagate_arc_dir(xv, yv, psiv, cv, sv, uav[UAV.vt_speed], uav[UAV.vt_turn_rate], dt)
    state = (xr, yr, wrap_angle(psir), xo, yo, wrap_angle(psio), xv, yv, wrap_angle(psiv))
    return state, (cr, sr, co, so, cv, sv)


@njit(cache=True, inline="always")
def guidance_step(law, t, x, v_r, v_o, bearing, stamp, on, memory, threat, params, sw, omega_max):
    """One control step of guidance on the latest bearing (``stamp``: its capture time, -inf: none).

    The bearing is valid while at most SWITCH.coast_time old; the switch sees whether a valid (and,
    with the threat test, near-constant) bearing exists; the law ``law`` (a literal key or its step's
    address: :mod:`losca.core.dispatch`) takes in the bearing and commands, and its command applies only
    while the switch is on (a NaN there raises :class:`~losca.core.dispatch.CommandNaNError`).
    Returns (switch state, law memory, threat-filter state, omega_ca [rad/s]).
    """
    valid = 1.0 if t - stamp <= sw[SWITCH.coast_time] else 0.0
    threat, confirmed = threat_test(bearing, stamp, threat, sw)
    on = update_switch(t, valid if confirmed else 0.0, on, sw)
    s = STATE
    omega_ca, memory = law_command(
        law, t, x[s.x_r], x[s.y_r], x[s.psi_r], x[s.x_o], x[s.y_o], x[s.psi_o], v_r, v_o,
        bearing, stamp, valid, on, omega_max, params, memory,
    )  # fmt: skip
    if on == 0.0:
        return on, memory, threat, 0.0
    if omega_ca != omega_ca:
        raise CommandNaNError("commanded a turn rate of NaN while switched on; its command must return a number [rad/s]")
    return on, memory, threat, omega_ca


@njit(cache=True)
def guidance(law, t, x, v_r, v_o, bearing, stamp, on, memory, threat, params, sw, omega_max):
    """:func:`guidance_step` callable from Python (the 6-DOF loop: the law's step address, its parameter and memory rows)."""
    return guidance_step(law, t, x, v_r, v_o, bearing, stamp, on, memory, threat, params, sw, omega_max)


@njit(cache=True)
def track_state(track, track_dt, t):
    """A sampled track at time ``t`` [s]: (x, y, h [m], heading [rad], horizontal speed, vertical rate
    [m/s]), exact for motion that is straight between samples (row k of ``track`` holds x, y, h at
    k track_dt); the last segment continues beyond the end."""
    k = min(max(int(math.floor(t / track_dt)), 0), track.shape[0] - 2)
    ex = track[k + 1, 0] - track[k, 0]
    ey = track[k + 1, 1] - track[k, 1]
    ez = track[k + 1, 2] - track[k, 2]
    f = (t - k * track_dt) / track_dt
    return (
        track[k, 0] + f * ex, track[k, 1] + f * ey, track[k, 2] + f * ez,
        math.atan2(ey, ex), math.sqrt(ex * ex + ey * ey) / track_dt, ez / track_dt,
    )  # fmt: skip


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


@njit(cache=True, inline="always")
def _reach_time(d, radius, speed):
    """A lower bound of the time [s] before a range ``d`` [m] that changes at most at ``speed`` [m/s]
    can come down to ``radius`` (inf if ``radius`` <= 0)."""
    if radius <= 0.0 or speed <= 0.0:
        return math.inf
    return max(0.0, (d - radius) / speed)


@njit(cache=True)
def _relative_after(x, dirs, u, uav, t, span, motion, schedule_t, schedule_w):
    """The obstacle's position relative to the UAV [m] after a hold of ``span`` [s] from ``x``."""
    s = STATE
    y, _ = hold_step(x, dirs, u, uav, t, span, motion, schedule_t, schedule_w)
    return y[s.x_o] - y[s.x_r], y[s.y_o] - y[s.y_r]


@njit(cache=True)
def _holds_minimum(x, dirs, u, uav, i, a, b, dt, motion, schedule_t, schedule_w, best, t_best):
    """Holds ``a`` to ``b`` - 1 of a stretch from step ``i`` (state ``x``), one chord each, as the
    hold-by-hold loop tests them: the smallest chord minimum below ``best`` and its time [s]."""
    t = i * dt
    ax, ay = _relative_after(x, dirs, u, uav, t, a * dt, motion, schedule_t, schedule_w)
    for k in range(a, b):
        bx, by = _relative_after(x, dirs, u, uav, t, (k + 1) * dt, motion, schedule_t, schedule_w)
        closest_sq, frac = chord_closest(ax, ay, bx - ax, by - ay)
        if may_come_within(closest_sq, best, ax * ax + ay * ay + bx * bx + by * by):
            seg_d = math.sqrt(closest_sq)
            if seg_d < best:
                best = seg_d
                t_best = (i + k) * dt + frac * dt
        ax, ay = bx, by
    return best, t_best


@njit(cache=True)
def _holds_enter(x, dirs, u, uav, i, a, b, dt, motion, schedule_t, schedule_w, dz, radius, half_height):
    """Whether the chord of one of holds ``a`` to ``b`` - 1 enters the cylinder (as :func:`chord_inside`)."""
    t = i * dt
    ax, ay = _relative_after(x, dirs, u, uav, t, a * dt, motion, schedule_t, schedule_w)
    for k in range(a, b):
        bx, by = _relative_after(x, dirs, u, uav, t, (k + 1) * dt, motion, schedule_t, schedule_w)
        ex, ey = bx - ax, by - ay
        closest_sq, _ = chord_closest(ax, ay, ex, ey)
        if may_come_within(closest_sq, radius, ax * ax + ay * ay + bx * bx + by * by):
            if chord_inside(ax, ay, ex, ey, dz, 0.0, radius, half_height):
                return True
        ax, ay = bx, by
    return False


STRETCH_MARGIN = 1e-6
"""[m] added to a block's lower bound before it is passed over: far above the rounding of the positions
(about 1e-10 m), so that no hold the loop would have taken is passed over."""


@njit(cache=True)
def turning_stretch_minimum(x, dirs, u, uav, i, span, dt, motion, schedule_t, schedule_w, best, t_best, dz, radius, half_height):
    """The minimum distance, its time and whether a chord enters the NMAC cylinder (``radius`` > 0) over a
    coasted stretch of ``span`` holds from step ``i`` in which the UAV or the obstacle turns at a constant
    rate: what the hold-by-hold loop finds, chord by chord, but testing only the holds a bound leaves.

    The stretch is cut into blocks of ``size`` >= sqrt(span) holds (the last may be shorter), their ends
    placed exactly. Every point of a block's chords lies within V (size + 1) dt / 2 of one of its ends
    (V = V_r + V_o bounds the relative speed), so a block whose nearer end is farther than that (plus
    STRETCH_MARGIN) above ``best`` holds no smaller chord minimum and is passed over. The block with the
    nearest ends is tested first, to lower ``best``, then every other block the bound does not rule out
    (two chords of a turning obstacle with the very same minimum aside, the loop's choice: it keeps the
    earliest). With ``radius`` > 0, the blocks that may reach the NMAC cylinder are tested for an entry
    the same way.
    """
    t = i * dt
    size = 1
    while size * size < span:
        size += 1
    blocks = (span + size - 1) // size
    ends = np.empty(blocks + 1)
    for j in range(blocks + 1):
        rx, ry = _relative_after(x, dirs, u, uav, t, min(j * size, span) * dt, motion, schedule_t, schedule_w)
        ends[j] = math.sqrt(rx * rx + ry * ry)
    reach = (abs(u[U_VR]) + abs(u[U_VO])) * (size + 1) * dt / 2.0 + STRETCH_MARGIN  # the last block may be shorter
    first = 0
    for j in range(1, blocks):
        if min(ends[j], ends[j + 1]) < min(ends[first], ends[first + 1]):
            first = j
    if min(ends[first], ends[first + 1]) - reach < best:
        a, b = first * size, min((first + 1) * size, span)
        best, t_best = _holds_minimum(x, dirs, u, uav, i, a, b, dt, motion, schedule_t, schedule_w, best, t_best)
    for j in range(blocks):
        if j != first and min(ends[j], ends[j + 1]) - reach < best:
            a, b = j * size, min((j + 1) * size, span)
            best, t_best = _holds_minimum(x, dirs, u, uav, i, a, b, dt, motion, schedule_t, schedule_w, best, t_best)
    entered = False
    if radius > 0.0 and abs(dz) <= half_height:
        for j in range(blocks):
            if min(ends[j], ends[j + 1]) - reach < radius * (1.0 + 1e-6):
                a, b = j * size, min((j + 1) * size, span)
                entered = _holds_enter(x, dirs, u, uav, i, a, b, dt, motion, schedule_t, schedule_w, dz, radius, half_height)
                if entered:
                    break
    return best, t_best, entered


@njit(cache=True)
def coast_holds(
    i, n_steps, dt, x, u, on, sw, r_acq, stop_range, stop_after, stop_distance, next_change, further_limit, further_opening, may_turn
):
    """How many holds from step ``i`` can be covered by one exact hold because nothing can change.

    Applies while the switch is off and both vehicles fly straight with constant commands (the
    caller checks the task and the obstacle kind): the relative motion is then linear, so the next
    sample at which the detector could acquire (by the horizontal range: a slant range or a vertical
    field of view can only acquire later), the time switch turn on, the early stop fire or the
    obstacle's next schedule change or track sample (``next_change``) is known in closed form; further
    intruders add the earliest of their acquisitions and entries below the stop distance
    (``further_limit``, from t [s]) and the latest of their openings beyond the stop range
    (``further_opening``: the early stop waits for every one; :func:`further_coast_times`). Stops
    two samples short of it; the regular steps take over there. Returns 0 when coasting does not apply.

    With ``may_turn`` a UAV or an obstacle turning at a constant rate up to ``next_change`` coasts too
    (the caller then finds the stretch's minimum among its holds' chords: :func:`turning_stretch_minimum`).
    The relative motion is not linear then, so acquisition, the stop distance and the opening beyond the
    stop range are each bounded by the fastest the range can change, V_r + V_o (:func:`_reach_time`).
    """
    turning = u[U_OMEGA_R] != 0.0 or u[U_OMEGA_O] != 0.0
    if on != 0.0 or (turning and not may_turn):
        return 0
    s = STATE
    t = i * dt
    rx = x[s.x_o] - x[s.x_r]
    ry = x[s.y_o] - x[s.y_r]
    opening = math.inf
    if not turning:
        vx = u[U_VO] * math.cos(x[s.psi_o]) - u[U_VR] * math.cos(x[s.psi_r])
        vy = u[U_VO] * math.sin(x[s.psi_o]) - u[U_VR] * math.sin(x[s.psi_r])
        acquire, closing = _entry_time(rx, ry, vx, vy, r_acq), _entry_time(rx, ry, vx, vy, stop_distance)
        if stop_range < math.inf:
            opening = _opening_beyond_time(rx, ry, vx, vy, stop_range)
    else:
        d = math.sqrt(rx * rx + ry * ry)
        speed = abs(u[U_VR]) + abs(u[U_VO])
        acquire, closing = _reach_time(d, r_acq, speed), _reach_time(d, stop_distance, speed)
        if stop_range < math.inf:
            opening = 0.0 if d >= stop_range or speed <= 0.0 else (stop_range - d) / speed
    limit = n_steps * dt - t
    mode = sw[SWITCH.mode]
    if mode == TIME:
        if t < sw[SWITCH.t_on]:
            limit = min(limit, sw[SWITCH.t_on] - t)
        elif t < sw[SWITCH.t_off]:
            return 0
    elif mode == DETECTION:
        limit = min(limit, acquire)
    limit = min(limit, closing, further_limit)
    if stop_range < math.inf:
        limit = min(limit, max(stop_after - t, max(opening, further_opening)))
    limit = min(limit, next_change - t)
    holds = int(math.floor(limit / dt)) - 2
    return max(0, min(holds, n_steps - i))


@njit(cache=True)
def further_coast_times(x, u, further, sw, r_acq, stop_range, stop_distance, nmac_radius):
    """For :func:`coast_holds`, the further intruders' events under linear relative motion (they fly
    straight; the UAV too while it coasts): (the earliest time [s] from now at which one could be
    acquired or come within ``stop_distance``, the latest at which one opens beyond ``stop_range``).
    With ``nmac_radius`` > 0 the earliest also counts any vehicle's, the obstacle's included, entry into
    that circle, so that the first NMAC intruder is found by the regular steps."""
    s = STATE
    c_r, s_r = math.cos(x[s.psi_r]), math.sin(x[s.psi_r])
    earliest, latest = math.inf, -math.inf
    if nmac_radius > 0.0:
        vx = u[U_VO] * math.cos(x[s.psi_o]) - u[U_VR] * c_r
        vy = u[U_VO] * math.sin(x[s.psi_o]) - u[U_VR] * s_r
        earliest = _entry_time(x[s.x_o] - x[s.x_r], x[s.y_o] - x[s.y_r], vx, vy, nmac_radius)
    for j in range(further.shape[0]):
        row = further[j]
        rx, ry = row[FURTHER.x] - x[s.x_r], row[FURTHER.y] - x[s.y_r]
        vx = row[FURTHER.speed] * row[FURTHER.cos] - u[U_VR] * c_r
        vy = row[FURTHER.speed] * row[FURTHER.sin] - u[U_VR] * s_r
        if sw[SWITCH.mode] == DETECTION:
            earliest = min(earliest, _entry_time(rx, ry, vx, vy, r_acq))
        earliest = min(earliest, _entry_time(rx, ry, vx, vy, stop_distance), _entry_time(rx, ry, vx, vy, nmac_radius))
        if stop_range < math.inf:
            latest = max(latest, _opening_beyond_time(rx, ry, vx, vy, stop_range))
    return earliest, latest


RANK_MEMORY = (0.0, 0.0, 0.0, 0.0, 0.0, -math.inf, 0.0)
"""The intruder ranking's bearing filter (:func:`~losca.core.laws.track_bearing`): bearing, rate, covariance, stamp, count."""
RANK_WALK = 1e-5
"""Spectral density of the bearing acceleration in the ranking filter [rad^2/s^3]."""
RANK_PRIOR = 0.2
"""The ranking filter's rate uncertainty before a second bearing [rad/s]."""
RANK_NOISE_FLOOR = 1e-4
"""The ranking filter's measurement noise when the sensor has none [rad]."""


def store(row, values):
    """Write a tuple of floats into an array row (the per-intruder memories between steps)."""


@overload(store, inline="always")
def _store(row, values):
    if isinstance(values, types.BaseTuple) and len(values) == 0:
        return lambda row, values: None

    def impl(row, values):
        for k in range(len(values)):
            row[k] = values[k]

    return impl


@njit(cache=True, inline="always")
def _load4(row):
    return (row[0], row[1], row[2], row[3])


@njit(cache=True, inline="always")
def _load7(row):
    return (row[0], row[1], row[2], row[3], row[4], row[5], row[6])


@njit(cache=True, inline="always")
def _store_sensing(row, state):
    tracked, gimbal, bad, next_frame, head, length, bearing, stamp = state
    row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7] = tracked, gimbal, bad, next_frame, head, length, bearing, stamp


@njit(cache=True, inline="always")
def _load_sensing(row):
    """A sensor memory stored as floats, back in the layout of :data:`~losca.core.sensors.SENSOR_MEMORY`."""
    return (row[0], row[1], row[2], row[3], int(row[4]), int(row[5]), row[6], row[7])


FURTHER = layout("Further", "x y psi cos sin speed altitude ax ay dist min t_min on engaged")
"""A further intruder's state between steps: position [m], heading [rad] with its (cos, sin), speed [m/s],
altitude [m], relative position to the UAV [m] and range [m] at the last step, the minimum distance [m]
and its time [s], its switch and the time [s] it last switched on (inf while off); then its threat
filter, ranking filter, sensor memory and law memory."""
_THREAT = len(FURTHER)
_RANK = _THREAT + len(THREAT_MEMORY)
_SENSING = _RANK + len(RANK_MEMORY)
_MEMORY = _SENSING + len(SENSOR_MEMORY)


@njit(cache=True)
def further_start(intruders, x_r, y_r, seed, switch0, memory, depth):
    """The further intruders' state rows at t = 0 (layout :data:`FURTHER`, then the filters and memories),
    their noise streams, latency queues (J, 3, depth) and the obstacle's instance: its ranking filter, then
    the time [s] it last switched on."""
    extra = intruders.shape[0]
    further = np.empty((extra, _MEMORY + len(memory)))
    rngs = np.empty(extra, dtype=np.uint64)
    for j in range(extra):
        row = further[j]
        row[FURTHER.x], row[FURTHER.y], row[FURTHER.psi] = intruders[j, INTRUDER.x], intruders[j, INTRUDER.y], intruders[j, INTRUDER.psi]
        row[FURTHER.cos], row[FURTHER.sin] = math.cos(row[FURTHER.psi]), math.sin(row[FURTHER.psi])
        row[FURTHER.speed], row[FURTHER.altitude] = intruders[j, INTRUDER.speed], intruders[j, INTRUDER.altitude]
        row[FURTHER.ax], row[FURTHER.ay] = row[FURTHER.x] - x_r, row[FURTHER.y] - y_r
        row[FURTHER.dist] = math.sqrt(row[FURTHER.ax] ** 2 + row[FURTHER.ay] ** 2)
        row[FURTHER.min], row[FURTHER.t_min], row[FURTHER.on] = row[FURTHER.dist], 0.0, switch0
        row[FURTHER.engaged] = math.inf
        store(row[_THREAT:_RANK], THREAT_MEMORY)
        store(row[_RANK:_SENSING], RANK_MEMORY)
        _store_sensing(row[_SENSING:_MEMORY], SENSOR_MEMORY)
        store(row[_MEMORY:], memory)
        rngs[j] = jumped(seed, j + 1)
    primary = np.empty(len(RANK_MEMORY) + 1)
    store(primary[:-1], RANK_MEMORY)
    primary[-1] = math.inf
    return further, rngs, np.empty((extra, 3, depth)), primary


@njit(cache=True, inline="always")
def _engaged(on, since, t):
    if on == 0.0:
        return math.inf
    return t if since == math.inf else since


@njit(cache=True)
def further_guidance(law, rule, t, dt, x, v_r, on, omega_ca, bearing, stamp, further, rngs, queues, primary, params, sw, sen, ideal, uses_bearing,
                     z_r, variance, omega_max):  # fmt: skip
    """One control step of the further intruders' sensing and guidance, and the law's intruders rule.

    ``on``, ``omega_ca``: the obstacle's instance (switch, command). Returns (omega_ca [rad/s], whether
    any instance is switched on, whether every further instance is off with nothing tracked or in flight)."""
    s = STATE
    primary[-1] = _engaged(on, primary[-1], t)
    if rule == FIRST_ENGAGED:
        best = primary[-1] if omega_ca != 0.0 else math.inf
    else:
        rank = track_bearing(bearing, stamp, *_load7(primary[:-1]), variance, RANK_WALK, RANK_PRIOR)
        store(primary[:-1], rank)
        best = abs(rank[1]) if on != 0.0 else math.inf
    chosen = omega_ca if best < math.inf else 0.0
    any_on = on
    quiet = True
    for j in range(further.shape[0]):
        row = further[j]
        xj, yj = row[FURTHER.x], row[FURTHER.y]
        sensing, rngs[j], bearing_j, stamp_j, idle_j = sense(
            t, dt, x[s.x_r], x[s.y_r], x[s.psi_r], xj, yj, row[FURTHER.dist], row[FURTHER.altitude] - z_r, uses_bearing, sen, ideal,
            _load_sensing(row[_SENSING:_MEMORY]), rngs[j], queues[j, 0], queues[j, 1], queues[j, 2],
        )  # fmt: skip
        _store_sensing(row[_SENSING:_MEMORY], sensing)
        state_j = (x[0], x[1], x[2], xj, yj, row[FURTHER.psi], x[6], x[7], x[8])
        on_j, memory_j, threat_j, omega_j = guidance_step(
            law, t, state_j, v_r, row[FURTHER.speed], bearing_j, stamp_j, row[FURTHER.on], law_memory_from_row(law, row[_MEMORY:]),
            _load4(row[_THREAT:_RANK]), params, sw, omega_max,
        )  # fmt: skip
        row[FURTHER.on] = on_j
        row[FURTHER.engaged] = _engaged(on_j, row[FURTHER.engaged], t)
        law_memory_to_row(law, row[_MEMORY:], memory_j)
        store(row[_THREAT:_RANK], threat_j)
        if rule == FIRST_ENGAGED:
            score = row[FURTHER.engaged] if omega_j != 0.0 else math.inf
        else:
            rank = track_bearing(bearing_j, stamp_j, *_load7(row[_RANK:_SENSING]), variance, RANK_WALK, RANK_PRIOR)
            store(row[_RANK:_SENSING], rank)
            score = abs(rank[1]) if on_j != 0.0 else math.inf
        quiet = quiet and idle_j and on_j == 0.0
        if on_j != 0.0:
            any_on = 1.0
            if rule == SUM:
                chosen += omega_j
            elif score < best:
                best = score
                chosen = omega_j
    if chosen != chosen:
        raise CommandNaNError(
            "commanded +inf and -inf against two intruders at once, which sum to NaN under its intruders rule 'sum';"
            " its command must be finite under that rule [rad/s]"
        )
    return chosen, any_on, quiet


@njit(cache=True)
def further_separation(t, span, x_r, y_r, v_r, c_r, s_r, further, z_r, nmac_radius, nmac_height, dthr, zthr, tthr, tcoa, sampled_wcv,
                       stop_range, stop_distance, nmac, lowc, first_nmac, opening, closing_in):  # fmt: skip
    """The further intruders over the hold [t, t + span]: their straight flight, each one's chord minimum,
    NMAC and well clear, and the early stop's conditions. ``x_r``, ``y_r``: the UAV after the hold; ``c_r``,
    ``s_r``: its heading's (cos, sin) before. Returns (nmac, lowc, first_nmac, opening, closing_in)."""
    for j in range(further.shape[0]):
        row = further[j]
        dz = row[FURTHER.altitude] - z_r
        ax, ay = row[FURTHER.ax], row[FURTHER.ay]
        if sampled_wcv and not lowc:
            vx = v_r * c_r - row[FURTHER.speed] * row[FURTHER.cos]
            vy = v_r * s_r - row[FURTHER.speed] * row[FURTHER.sin]
            lowc = wcv_horizontal(-ax, -ay, vx, vy, dthr, tthr) and wcv_vertical(-dz, 0.0, zthr, tcoa)
        xj, yj, psij, cj, sj = propagate_arc_dir(
            row[FURTHER.x], row[FURTHER.y], row[FURTHER.psi], row[FURTHER.cos], row[FURTHER.sin], row[FURTHER.speed], 0.0, span
        )
        row[FURTHER.x], row[FURTHER.y], row[FURTHER.psi], row[FURTHER.cos], row[FURTHER.sin] = xj, yj, psij, cj, sj
        bx, by = xj - x_r, yj - y_r
        ex, ey = bx - ax, by - ay
        closest_sq, frac = chord_closest(ax, ay, ex, ey)
        d_next_sq = bx * bx + by * by
        ends_sq = row[FURTHER.dist] * row[FURTHER.dist] + d_next_sq
        if may_come_within(closest_sq, row[FURTHER.min], ends_sq):
            segment = math.sqrt(closest_sq)
            if segment < row[FURTHER.min]:
                row[FURTHER.min] = segment
                row[FURTHER.t_min] = t + frac * span
        if nmac_radius > 0.0 and may_come_within(closest_sq, nmac_radius, ends_sq):
            if chord_inside(ax, ay, ex, ey, dz, 0.0, nmac_radius, nmac_height):
                nmac = True
                if first_nmac < 0.0:
                    first_nmac = j + 1.0
        if dthr > 0.0 and not lowc and may_come_within(closest_sq, dthr, ends_sq):
            lowc = chord_inside(ax, ay, ex, ey, dz, 0.0, dthr, zthr)
        d_next = math.sqrt(d_next_sq)
        opening = opening and d_next > stop_range and d_next > row[FURTHER.dist]
        closing_in = closing_in or d_next < stop_distance
        row[FURTHER.ax], row[FURTHER.ay], row[FURTHER.dist] = bx, by, d_next
    return nmac, lowc, first_nmac, opening, closing_in


@njit(cache=True)
def _record_row(out, i, t, x, u, switch_on, bearing, stamp):
    s = STATE
    lam = los_angle(x[s.x_r], x[s.y_r], x[s.x_o], x[s.y_o])
    row = (
        t, x[s.x_r], x[s.y_r], x[s.psi_r], u[U_VR], x[s.x_o], x[s.y_o], x[s.psi_o], u[U_VO],
        x[s.x_vt], x[s.y_vt], x[s.psi_vt], lam, eta_angle(x[s.psi_r], lam),
        distance(x[s.x_r], x[s.y_r], x[s.x_o], x[s.y_o]), u[U_OMEGA_TR], u[U_OMEGA_CA], u[U_OMEGA_R],
        u[U_OMEGA_O], switch_on, bearing, stamp if stamp > -math.inf else math.nan,
    )  # fmt: skip
    for c in range(len(row)):
        out[i, c] = row[c]


@njit(cache=True)
def simulate_kernel(
    law, rule, x0, run, uav, obstacle, sw, sen, params, memory, schedule_t, schedule_w, track, further_state, queue, n_steps, switch0, seed, record,
    summary, final, distances,
):
    """Fly up to ``n_steps`` control periods from ``x0`` under zero-order hold with the law ``law``.

    At each step t_i = i dt: the sensor delivers what it has, guidance updates the switch and the law
    commands, then every vehicle is propagated exactly to t_{i+1} with :func:`hold_step`; a
    turn-schedule obstacle changes its turn rate at the drawn instants, not at the next control step
    (:func:`obstacle_hold` splits the hold there): it is not a digital controller. The minimum
    distance is taken over each hold's relative chord (the relative motion is linear to within
    O(omega dt^2)), not only at the samples. The run stops early once resolved: from RUN.stop_after
    on with the range opening beyond RUN.stop_range, or with the range below RUN.stop_distance.

    With RUN.coast set, stretches where nothing can change (see :func:`coast_holds`) are covered by
    one exact hold; the relative motion is then a straight chord, so the minimum distance, the
    deviation (linear along the chord) and the recorded rows are the same as step by step, up to
    rounding. A stretch ends before the obstacle's next turn-schedule instant or track sample, and none
    is coasted while well clear's TTHR/TCOA parts are sampled and not yet lost.

    A tracked obstacle (OBSTACLE_TRACK) is placed on its sampled track at every step (exact: the track
    is straight between samples, which fall on control steps); its altitude, like a level obstacle's,
    enters the vertical separation, the NMAC and well-clear tests (each hold's relative chord, exact
    for the cylinders; the TTHR/TCOA parts of well clear at the samples) and the sensor's vertical
    field of view. The avoidance law sees the horizontal bearing only.

    Further intruders (``further_state``, straight flight at constant speed, level) each have their own bearing
    stream in the sensor (detection, field of view, noise, dropouts, latency; the noise stream of intruder
    j is the encounter's jumped j x 2^32 draws ahead), their own switch and their own instance of the law
    (memory included). The law's :attr:`~losca.flight.laws.Law.intruders` rule combines the instances'
    commands: the one whose intruder's filtered bearing rate (:func:`~losca.core.laws.track_bearing` on
    the delivered bearings, with the sensor's noise) is smallest in magnitude among those switched on, or
    their sum. The minimum distance, NMAC and well clear are taken over every intruder, each on its own
    chords; the early stop waits for every intruder's range to open; a stretch is coasted only while every
    instance is off with nothing tracked, up to the first event of any intruder.

    Parameters
    ----------
    law : str or int
        The law's key (a literal: a kernel specialised to the law) or its step's address (the kernel
        every law shares): see :mod:`losca.core.dispatch`.
    rule : int
        The law's intruders rule (:data:`~losca.core.dispatch.SUM`, ...).
    x0 : ndarray (len(STATE),)
        Initial state (not modified).
    run, uav, obstacle, sw, sen : tuple
        Row groups, layouts :data:`RUN`, :data:`UAV`, :data:`OBSTACLE`, :data:`SWITCH`, :data:`SENSOR`.
    params, memory : tuple or ndarray
        The law's parameters and initial memory: tuples where ``law`` is a key, rows where it is an
        address (the memory row is then updated).
    schedule_t, schedule_w : ndarray (M,)
        A turn schedule's times [s] and rates [rad/s] (NaN padded).
    track : ndarray (K, 3)
        A tracked obstacle's x, y, h [m] every OBSTACLE.track_dt from t = 0 (K >= 2; empty otherwise).
    further_state : tuple or None
        The further intruders' state at t = 0, as :func:`further_start` returns it (updated in place);
        None compiles a kernel without their code (every single-intruder batch: the smaller compilation).
    queue : ndarray (3, :func:`~losca.core.sensors.queue_depth`)
        Scratch for the obstacle's latency queue.
    seed : uint64
        Seed of the encounter's sensor noise and dropout stream (:mod:`losca.core.random`).
    record : ndarray (n_steps + 1, len(RECORD)) or (0, len(RECORD))
        Time series written here when it has rows; row i holds the state at t_i and the commands
        computed there (the last row's commands are not applied). Rows after an early stop are NaN.
    summary : ndarray (len(SUMMARY),)
        Receives the summary.
    final : ndarray (len(STATE),)
        Receives the state at the last step flown.
    distances : ndarray (1 + J,)
        Receives the minimum distance to the obstacle and to each further intruder [m].
    """
    dt = run[RUN.dt]
    ideal = is_ideal(sen)
    r_acq = sen[SENSOR.acquire_range]
    omega_max = uav[UAV.turn_rate_max]
    uses_bearing = sw[SWITCH.mode] != NEVER
    kind = obstacle[OBSTACLE.kind]
    scheduled = kind == OBSTACLE_TURN_SCHEDULE
    tracked = kind == OBSTACLE_TRACK
    track_dt = obstacle[OBSTACLE.track_dt]
    motion = MOTION_PLACED if tracked else (MOTION_SCHEDULE if scheduled else MOTION_ARC)
    may_coast = (
        run[RUN.coast] != 0.0
        and uav[UAV.task] != TASK_VIRTUAL_TARGET
        and (kind == OBSTACLE_STATIC or kind == OBSTACLE_STRAIGHT or scheduled or tracked)
    )
    nmac_radius, nmac_height = run[RUN.nmac_radius], run[RUN.nmac_height]
    dthr, zthr, tthr, tcoa = run[RUN.wc_dthr], run[RUN.wc_zthr], run[RUN.wc_tthr], run[RUN.wc_tcoa]
    sampled_wcv = dthr > 0.0 and (tthr > 0.0 or tcoa > 0.0)
    z_r = uav[UAV.altitude]
    path_x, path_y, path_ux, path_uy, path_radius = run[RUN.path_x], run[RUN.path_y], run[RUN.path_ux], run[RUN.path_uy], run[RUN.path_radius]
    stop_range, stop_after, stop_distance = run[RUN.stop_range], run[RUN.stop_after], run[RUN.stop_distance]
    s = STATE
    x = (x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], x0[6], x0[7], x0[8])
    z_o = obstacle[OBSTACLE.altitude]
    vz_o = 0.0
    v_track = 0.0
    if tracked:
        px, py, z_o, heading, v_track, vz_o = track_state(track, track_dt, 0.0)
        x = (x[0], x[1], x[2], px, py, heading, x[6], x[7], x[8])
    dirs = heading_directions(x)
    keep = record.shape[0] > 0
    on = switch0
    threat = THREAT_MEMORY
    ax = x[s.x_o] - x[s.x_r]
    ay = x[s.y_o] - x[s.y_r]
    d = math.sqrt(ax * ax + ay * ay)
    min_d = d
    t_min = 0.0
    dz = z_o - z_r
    vertical_at_min = abs(dz)
    nmac = False
    lowc = False
    steps_on = 0
    first_on = math.inf
    max_dev = 0.0
    path = 0.0
    flown = n_steps
    holds = 0
    sensing = SENSOR_MEMORY
    rng = seed
    # The inputs and scratch the loop touches, as views without a reference count (core.views).
    queue_t, queue_b, queue_s = borrowed(queue[0]), borrowed(queue[1]), borrowed(queue[2])
    schedule_t, schedule_w, track = borrowed(schedule_t), borrowed(schedule_w), borrowed(track)
    params, memory = borrowed(params), borrowed(memory)
    extra = 0
    if further_state is not None:
        further, rngs, queues, primary = further_state
        further, rngs, queues, primary = borrowed(further), borrowed(rngs), borrowed(queues), borrowed(primary)
        extra = further.shape[0]
        variance = max(sen[SENSOR.noise], RANK_NOISE_FLOOR) ** 2
    first_nmac = -1.0
    i = np.int64(0)  # not the literal 0: callees would compile once more for Literal[int](0)
    while True:
        t = i * dt
        sensing, rng, bearing, stamp, idle = sense(
            t, dt, x[s.x_r], x[s.y_r], x[s.psi_r], x[s.x_o], x[s.y_o], d, dz, uses_bearing, sen, ideal, sensing, rng, queue_t, queue_b, queue_s
        )
        rate = scheduled_rate(t, schedule_t, schedule_w) if scheduled else 0.0
        v_r, omega_tr = task_command(x, uav)
        v_o, omega_o = obstacle_command(x, obstacle, rate)
        if tracked:
            v_o, omega_o = v_track, 0.0
        on, memory, threat, omega_ca = guidance_step(law, t, x, v_r, v_o, bearing, stamp, on, memory, threat, params, sw, omega_max)
        any_on = on
        quiet = True
        if further_state is not None:
            if extra > 0:
                omega_ca, any_on, quiet = further_guidance(
                    law, rule, t, dt, x, v_r, on, omega_ca, bearing, stamp, further, rngs, queues, primary, params, sw, sen, ideal,
                    uses_bearing, z_r, variance, omega_max,
                )  # fmt: skip
        u = (v_r, omega_tr, omega_ca, saturate(omega_tr + omega_ca, -omega_max, omega_max), v_o, omega_o)
        dev = cross_track(x[s.x_r], x[s.y_r], path_x, path_y, path_ux, path_uy, path_radius)
        if dev > max_dev:
            max_dev = dev
        if keep:
            _record_row(record, i, t, x, u, any_on, bearing, stamp)
        if i == n_steps:
            break
        if any_on != 0.0:
            steps_on += 1
            if first_on == math.inf:
                first_on = t
        span = 1
        if may_coast and idle and quiet and (lowc or not sampled_wcv):
            next_change = math.inf
            if scheduled:
                for k in range(schedule_t.shape[0]):
                    if schedule_t[k] > t:
                        next_change = schedule_t[k]
                        break
            elif tracked:
                sample = int(math.floor(t / track_dt)) + 1
                if sample < track.shape[0] - 1:  # the last segment continues beyond the track's end
                    next_change = sample * track_dt
            further_limit, further_opening = math.inf, -math.inf
            if further_state is not None:
                if extra > 0:
                    further_limit, further_opening = further_coast_times(
                        x, u, further, sw, r_acq, stop_range, stop_distance, nmac_radius if first_nmac < 0.0 else 0.0
                    )
            span = max(1, coast_holds(
                i, n_steps, dt, x, u, on, sw, r_acq, stop_range, stop_after, stop_distance, next_change, further_limit, further_opening,
                extra == 0 and not tracked and (dthr <= 0.0 or lowc) and (u[U_OMEGA_R] == 0.0 or first_on == math.inf),
            ))  # fmt: skip
        start = x
        start_dirs = dirs
        if span > 1:
            if keep:
                for k in range(1, span):
                    mid, _ = hold_step(start, start_dirs, u, uav, t, k * dt, motion, schedule_t, schedule_w)
                    if tracked:
                        px, py, _, heading, _, _ = track_state(track, track_dt, (i + k) * dt)
                        mid = (mid[0], mid[1], mid[2], px, py, heading, mid[6], mid[7], mid[8])
                    _record_row(record, i + k, (i + k) * dt, mid, u, on, bearing, stamp)
        else:
            holds += 1
        if sampled_wcv and not lowc:
            vx = u[U_VR] * dirs[0] - v_o * dirs[2]
            vy = u[U_VR] * dirs[1] - v_o * dirs[3]
            lowc = wcv_horizontal(-ax, -ay, vx, vy, dthr, tthr) and wcv_vertical(-dz, -vz_o, zthr, tcoa)
        dirs_before = dirs
        x, dirs = hold_step(x, dirs, u, uav, t, span * dt, motion, schedule_t, schedule_w)
        dz_next = dz
        if tracked:
            px, py, z_o, heading, v_track, vz_o = track_state(track, track_dt, (i + span) * dt)
            x = (x[0], x[1], x[2], px, py, heading, x[6], x[7], x[8])
            dirs = (dirs[0], dirs[1], math.cos(heading), math.sin(heading), dirs[4], dirs[5])
            dz_next = z_o - z_r
        path += u[U_VR] * span * dt
        bx = x[s.x_o] - x[s.x_r]
        by = x[s.y_o] - x[s.y_r]
        d_next_sq = bx * bx + by * by
        if span > 1 and (u[U_OMEGA_R] != 0.0 or u[U_OMEGA_O] != 0.0):  # a turning stretch: its holds' chords, not one
            before = min_d
            min_d, t_min, entered = turning_stretch_minimum(
                start, start_dirs, u, uav, i, span, dt, motion, schedule_t, schedule_w, min_d, t_min, dz, 0.0 if nmac else nmac_radius, nmac_height
            )  # fmt: skip
            if min_d < before:
                vertical_at_min = abs(dz)
            if entered:
                nmac = True
                first_nmac = 0.0
        else:
            ex = bx - ax
            ey = by - ay
            closest_sq, frac = chord_closest(ax, ay, ex, ey)
            ends_sq = d * d + d_next_sq
            if may_come_within(closest_sq, min_d, ends_sq):
                seg_d = math.sqrt(closest_sq)
                if seg_d < min_d:
                    min_d = seg_d
                    t_min = t + frac * span * dt
                    vertical_at_min = abs(dz + frac * (dz_next - dz))
            if nmac_radius > 0.0 and not nmac and may_come_within(closest_sq, nmac_radius, ends_sq):
                nmac = chord_inside(ax, ay, ex, ey, dz, dz_next - dz, nmac_radius, nmac_height)
                if nmac:
                    first_nmac = 0.0
            if dthr > 0.0 and not lowc and may_come_within(closest_sq, dthr, ends_sq):
                lowc = chord_inside(ax, ay, ex, ey, dz, dz_next - dz, dthr, zthr)
        d_next = math.sqrt(d_next_sq)
        i += span
        opening = d_next > stop_range and d_next > d
        closing_in = d_next < stop_distance
        if further_state is not None:
            if extra > 0:
                nmac, lowc, first_nmac, opening, closing_in = further_separation(
                    t, span * dt, x[s.x_r], x[s.y_r], u[U_VR], dirs_before[0], dirs_before[1], further, z_r, nmac_radius, nmac_height,
                    dthr, zthr, tthr, tcoa, sampled_wcv, stop_range, stop_distance, nmac, lowc, first_nmac, opening, closing_in,
                )  # fmt: skip
        if span == 1 and ((opening and t >= stop_after) or closing_in):
            flown = i
            if keep:
                t_end = flown * dt
                rate = scheduled_rate(t_end, schedule_t, schedule_w) if scheduled else 0.0
                v_r, omega_tr = task_command(x, uav)
                v_o, omega_o = obstacle_command(x, obstacle, rate)
                valid = 1.0 if t_end - stamp <= sw[SWITCH.coast_time] else 0.0
                omega_end, _ = law_command(
                    law, t_end, x[s.x_r], x[s.y_r], x[s.psi_r], x[s.x_o], x[s.y_o], x[s.psi_o], v_r, v_o,
                    bearing, stamp, valid, on, omega_max, params, memory,
                )  # fmt: skip
                omega_end = omega_end if on != 0.0 else 0.0
                u = (v_r, omega_tr, omega_end, saturate(omega_tr + omega_end, -omega_max, omega_max), v_o, omega_o)
                _record_row(record, flown, t_end, x, u, any_on, bearing, stamp)
                record[flown + 1 :, :] = np.nan
            break
        ax = bx
        ay = by
        d = d_next
        dz = dz_next
    distances[0] = min_d
    if further_state is not None:
        for j in range(extra):
            distances[j + 1] = further[j, FURTHER.min]
            if further[j, FURTHER.min] < min_d:
                min_d = further[j, FURTHER.min]
                t_min = further[j, FURTHER.t_min]
                vertical_at_min = abs(further[j, FURTHER.altitude] - z_r)
    summary[SUMMARY.min_distance] = min_d
    summary[SUMMARY.time_of_min_distance] = t_min
    summary[SUMMARY.steps_on] = steps_on
    summary[SUMMARY.steps] = flown
    summary[SUMMARY.max_deviation] = max_dev
    summary[SUMMARY.path_length] = path
    summary[SUMMARY.first_on] = first_on
    summary[SUMMARY.holds] = holds
    summary[SUMMARY.nmac] = 1.0 if nmac else 0.0
    summary[SUMMARY.lowc] = 1.0 if lowc else 0.0
    summary[SUMMARY.vertical_separation] = vertical_at_min
    summary[SUMMARY.first_nmac_intruder] = first_nmac
    if path_radius == 0.0:
        summary[SUMMARY.extra_path] = path - ((x[s.x_r] - x0[s.x_r]) * path_ux + (x[s.y_r] - x0[s.y_r]) * path_uy)
    else:
        summary[SUMMARY.extra_path] = math.nan
    for k in range(len(x)):
        final[k] = x[k]


_N_RUN, _N_UAV, _N_OBSTACLE, _N_SWITCH, _N_SENSOR = len(RUN), len(UAV), len(OBSTACLE), len(SWITCH), len(SENSOR)


@njit(cache=True, inline="always")
def _fly_row(law, rule, memory0, j, x0, run, uav, obstacle, sw, sen, params, schedule_t, schedule_w, track, intruders, n_steps, switch0,
             seeds, records, summaries, finals, distances):  # fmt: skip
    """Row ``j`` of a batch through :func:`simulate_kernel` (arguments as :func:`simulate_batch`'s), with the
    scratch it borrows: the latency queue, the further intruders' state and (through a law's step) the
    law's memory row, owned here for the call."""
    run_j, uav_j, obstacle_j = to_fixed_tuple(run[j], _N_RUN), to_fixed_tuple(uav[j], _N_UAV), to_fixed_tuple(obstacle[j], _N_OBSTACLE)
    sw_j, sen_j, params_j = to_fixed_tuple(sw[j], _N_SWITCH), to_fixed_tuple(sen[j], _N_SENSOR), law_parameters(law, params[j])
    memory = law_memory(law, memory0)
    depth = queue_depth(sen_j, run_j[RUN.dt])
    queue = np.empty((3, depth))
    further_state, distances_j = further_row(intruders, j, x0, seeds, switch0, memory, depth, distances)
    simulate_kernel(
        law, rule, x0[j], run_j, uav_j, obstacle_j, sw_j, sen_j, params_j, memory, schedule_t[j], schedule_w[j], track[j], further_state,
        queue, n_steps, switch0[j], seeds[j], records[j], summaries[j], finals[j], distances_j,
    )  # fmt: skip


def further_row(intruders, j, x0, seeds, switch0, memory, depth, distances):
    """Row ``j``'s further intruders' state (:func:`further_start`; None without further intruders) and its
    row of ``distances`` (the obstacle's and its intruders', NaN written past its count)."""


@overload(further_row, inline="always")
def _further_row(intruders, j, x0, seeds, switch0, memory, depth, distances):
    # Chosen by the type of ``intruders``, so that one call of simulate_kernel is typed: numba prunes an
    # ``intruders is None`` branch only where intruders is None, and the several-intruder kernel compiled
    # simulate_kernel for one intruder too (4 s of its 14-16).
    if isinstance(intruders, types.NoneType):
        return lambda intruders, j, x0, seeds, switch0, memory, depth, distances: (None, distances[j])

    def among(intruders, j, x0, seeds, switch0, memory, depth, distances):
        count = 0
        while count < intruders.shape[1] and intruders[j, count, INTRUDER.x] == intruders[j, count, INTRUDER.x]:
            count += 1
        distances[j, count + 1 :] = np.nan
        return further_start(intruders[j, :count], x0[j, STATE.x_r], x0[j, STATE.y_r], seeds[j], switch0[j], memory, depth), distances[j, : count + 1]

    return among


@njit(cache=True, nogil=True)
def simulate_batch(
    law, rule, memory, x0, run, uav, obstacle, sw, sen, params, schedule_t, schedule_w, track, intruders, n_steps, switch0, seeds, records,
    summaries, finals, distances,
):
    """Fly every row with :func:`simulate_kernel`, in this thread and without the GIL: the one entry point.

    ``law`` is the law's key, compiled as a literal (a kernel specialised to the law, its command
    inlined), or the address of the law's step (one kernel for every law); ``rule`` its intruders rule
    and ``memory`` its initial memory row (:func:`losca.flight.engine.law_arguments`). Every group
    argument is a 2-D array with one row per encounter (layouts as in :func:`simulate_kernel`;
    ``params`` in the law's declaration order). ``schedule_t`` / ``schedule_w`` are (N, M) arrays; a
    row's schedule is its entries up to the first NaN time. ``track`` is (N, K, 3): tracked obstacles'
    samples (K = 0 when no row is tracked). ``intruders`` is (N, J, len(INTRUDER)): further intruders, a
    row's up to the first NaN ``x``, or None for none (a kernel compiled without their code).
    ``records`` is (N, n_steps + 1, len(RECORD)) to record, (N, 0, len(RECORD)) not to. ``distances``
    (N, 1 + J) receives the minimum distance to each intruder (NaN past a row's count). Rows are
    independent: ``losca.flight.engine.fly`` runs slices of one batch on several threads, and a single
    run is a one-row batch.
    """
    for j in range(x0.shape[0]):
        _fly_row(law, rule, memory, j, x0, run, uav, obstacle, sw, sen, params, schedule_t, schedule_w, track, intruders, n_steps, switch0,
                 seeds, records, summaries, finals, distances)  # fmt: skip
