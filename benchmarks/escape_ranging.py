"""What knowing the intruder's range would be worth to the `escape` law, and what ranging from its own turn gives (a design tool, never a test).

    python benchmarks/escape_ranging.py [--n 5000] [--seed 2] [--sensor ideal] [--spec SPEC] [--laws a,b,...]

A LOS-only law cannot know the range from one bearing, but its own turn makes the range observable: the
bearing's response to the UAV's change of velocity scales with 1 / range. How much would it help? On
draws of the design spec ``fast-traffic-design-v1`` (or ``--spec``) this flies, beside `escape` (or
``--laws``, as `losca compare` takes them, these among them):

- ``plan-after-escape`` (FULL-INFORMATION): `escape` on the exact bearing for ``delay`` s after the
  switch-on, then the best plan on the exact state: a full-rate turn to either side for 0 s or one of the
  hindsight bound's durations, then the heading reached held, scored by the predicted minimum distance
  (capped at ``clearance``) over ``horizon`` s of straight intruder flight, re-planned every ``every`` s
  and changed only where another plan predicts 10 m more. What knowing the state would add to `escape`
  once the range could be known.
- ``plan-after-turn`` (FULL-INFORMATION): `escape`'s early turn (``losca.laws.escape.COMMITTED``, begun
  at the first bearing) for ``delay`` s, then the same plans on the exact state.
- ``ranging`` (LOS-only): the same early turn, and from ``delay`` s on the same plans on an estimate from
  the bearings alone: the pseudo-linear least-squares fit of a straight intruder (position and velocity
  at the first bearing) to every bearing since, with the UAV's own track dead-reckoned from its heading
  and speed (exact arcs between control steps). It uses no range and no obstacle velocity.
- ``ranging-filtered`` (LOS-only): `escape` as it is until an extended Kalman filter of the bearings in
  modified polar coordinates (bearing, its rate, range rate / range, 1 / range: the bearings-only
  tracker that stays stable while the range cannot be seen; prior range ``range_prior``, intruder
  acceleration noise ``accel``) knows the range to ``rho`` (relative, 1 sigma), then the same plans on
  its estimate.
- ``ranging-gated`` (LOS-only): `escape` as it is until the pseudo-linear fit, by its own residuals,
  knows the range to ``rho``; then the plans on the fit, and `escape` again from the first bearing
  that strays from the fit by more than ``outlier`` times the bearings' scatter about it (at least
  ``FLOOR``): the intruder is not flying straight.

Prints the comparison table (docs/laws.md, "What knowing the range would be worth").
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from numba import njit

from losca import Law, Param
from losca.core.geometry import wrap_angle
from losca.core.kinematics import propagate_arc
from losca.core.separation import chord_closest
from losca.evaluation.compare import compare_laws, compare_markdown
from losca.evaluation.encounters import load_campaign_spec
from losca.evaluation.hindsight import DURATIONS
from losca.flight.laws import FULL_INFO, make_law, parse_laws, register_law
from losca.flight.sensors import sensor_profile
from losca.laws.escape import COMMITTED, bearing_bin
from losca.laws.escape import LAW as ESCAPE
from losca.laws.escape import command as escape_command
from losca.laws.turn import FULL_RATE

SPEC = "fast-traffic-design-v1"
PLAN_DURATIONS = np.array((0.0,) + DURATIONS)
"""Turn durations of the plans [s]: holding the heading now, or the hindsight bound's."""
TURNING = 2.0
"""``direction`` while no plan is flown: `escape` (or its early turn) commands."""
SAMPLE = 0.25
"""Time step of a plan's predicted minimum distance [s]."""
STRAYED = 3.0
"""``direction`` once a bearing has strayed from the fit: `escape` commands from then on."""
FLOOR = 1e-4
"""Least scatter of the bearings about the fit [rad] (exact bearings scatter by their rounding)."""
GATE = 0.1
"""Time between the questions whether the fit knows the range [s], until it does."""
ESCAPE_PARAMS = tuple(0.0 if isinstance(p.default, str) else float(p.default) for p in ESCAPE.params.values())  # early = turn: index 0
ESCAPE_MEMORY = tuple(float(v) for v in ESCAPE.memory.values())


@njit(cache=True)
def predicted_minimum(rel_x, rel_y, vx, vy, psi, v, direction, duration, omega, horizon):
    """Minimum distance [m] over ``horizon`` s between a straight intruder (relative position [m],
    velocity [m/s]) and the UAV turning at ``direction`` x ``omega`` for ``duration`` s, then straight:
    the turn sampled every SAMPLE s, the straight flight after it in closed form (the engine's chord)."""
    turning = 0.0 if direction == 0.0 or duration <= 0.0 else min(duration, horizon)
    best, x, y, h = math.inf, 0.0, 0.0, psi
    if turning > 0.0:
        w = direction * omega
        samples = int(turning / SAMPLE)
        for i in range(samples + 2):
            s = min(i * SAMPLE, turning)
            h = psi + w * s
            x, y = v / w * (math.sin(h) - math.sin(psi)), -v / w * (math.cos(h) - math.cos(psi))
            best = min(best, math.hypot(rel_x + vx * s - x, rel_y + vy * s - y))
    straight = horizon - turning
    closest_sq, _ = chord_closest(rel_x + vx * turning - x, rel_y + vy * turning - y, (vx - v * math.cos(h)) * straight, (vy - v * math.sin(h)) * straight)
    return min(best, math.sqrt(closest_sq))


@njit(cache=True)
def replan(t, psi_r, v_r, rel_x, rel_y, vx, vy, direction, until, hold, clearance, omega, horizon):
    """(direction, until, hold): the plan flown from ``t`` [s] on, kept unless another predicts at least
    10 m more of the capped minimum distance. ``direction``: +1 left, -1 right, 0 holding ``hold`` [rad],
    TURNING before the first plan; ``until``: the end of the turn [s]."""
    if direction == TURNING:
        current = -1.0
    elif direction == 0.0:
        current = predicted_minimum(rel_x, rel_y, vx, vy, hold, v_r, 0.0, 0.0, omega, horizon)
    else:
        current = predicted_minimum(rel_x, rel_y, vx, vy, psi_r, v_r, direction, until - t, omega, horizon)
    if current >= clearance:
        return direction, until, hold
    best, best_direction, best_duration = -1.0, 0.0, 0.0
    for side in (1.0, -1.0):
        for duration in PLAN_DURATIONS:
            score = min(predicted_minimum(rel_x, rel_y, vx, vy, psi_r, v_r, side, duration, omega, horizon), clearance)
            if score > best:
                best, best_direction, best_duration = score, side, duration
    if best <= current + 10.0:
        return direction, until, hold
    if best_duration == 0.0:
        return 0.0, t, psi_r
    return best_direction, t + best_duration, math.nan


@njit(cache=True)
def fly_plan(t, psi_r, direction, until, hold, k):
    """(omega_ca, hold): the plan's command at ``t``: its turn, then the heading reached held with gain ``k``."""
    if math.isnan(hold) and t >= until:
        hold = psi_r
    if math.isnan(hold):
        return direction * FULL_RATE, hold
    return k * wrap_angle(hold - psi_r), hold


@njit(cache=True)
def plan_after_escape(t, psi_r, v_r, turn_rate_max, rel_x, rel_y, obstacle_vx, obstacle_vy, active, params, memory):
    """`escape` on the exact bearing for ``delay`` s after the switch-on, then the plans on the exact state."""
    delay, every, clearance, horizon, k = params
    first, direction, until, hold, due = memory[:5]
    omega, escape_memory = escape_command(t, psi_r, v_r, math.atan2(rel_y, rel_x), t, 1.0, active, ESCAPE_PARAMS, memory[5:])
    if active == 0.0:
        return 0.0, (-math.inf, TURNING, 0.0, math.nan, 0.0) + escape_memory
    if first == -math.inf:
        first, due = t, t + delay
    if t >= due:
        direction, until, hold = replan(t, psi_r, v_r, rel_x, rel_y, obstacle_vx, obstacle_vy, direction, until, hold, clearance, turn_rate_max, horizon)
        due = t + every
    if direction != TURNING:
        omega, hold = fly_plan(t, psi_r, direction, until, hold, k)
    return omega, (first, direction, until, hold, due) + escape_memory


@njit(cache=True)
def plan_after_turn(t, psi_r, v_r, turn_rate_max, rel_x, rel_y, obstacle_vx, obstacle_vy, active, params, memory):
    """`escape`'s early turn for ``delay`` s from the switch-on, then the plans on the exact state."""
    delay, every, clearance, horizon, k = params
    first, early, direction, until, hold, due = memory
    if active == 0.0:
        return 0.0, (-math.inf, 0.0, TURNING, 0.0, math.nan, 0.0)
    if first == -math.inf:
        first, due = t, t + delay
        early = COMMITTED[bearing_bin(wrap_angle(math.atan2(rel_y, rel_x) - psi_r))]
    if t >= due:
        direction, until, hold = replan(t, psi_r, v_r, rel_x, rel_y, obstacle_vx, obstacle_vy, direction, until, hold, clearance, turn_rate_max, horizon)
        due = t + every
    if direction == TURNING:
        return early * FULL_RATE, (first, early, direction, until, hold, due)
    omega, hold = fly_plan(t, psi_r, direction, until, hold, k)
    return omega, (first, early, direction, until, hold, due)


@njit(cache=True)
def symmetric(upper):
    """The symmetric 4 x 4 matrix of an upper triangle given row by row (10 values)."""
    a = np.empty((4, 4))
    m = 0
    for i in range(4):
        for j in range(i, 4):
            a[i, j] = a[j, i] = upper[m]
            m += 1
    return a


@njit(cache=True)
def fitted_intruder(normal, rhs, first, t, own_x, own_y):
    """The straight intruder that the bearings' pseudo-linear least squares fit: its position relative to
    the UAV [m] and its velocity [m/s] at ``t``. ``normal`` (the 10 entries of the 4 x 4 normal matrix's
    upper triangle) and ``rhs`` (4) are the sums taken in by :func:`take_in_bearing`."""
    fit = np.linalg.lstsq(symmetric(normal), np.array(rhs), 1e-13)[0]
    return fit[0] + fit[2] * (t - first) - own_x, fit[1] + fit[3] * (t - first) - own_y, fit[2], fit[3]


@njit(cache=True)
def take_in_bearing(normal, rhs, bearing, elapsed, own_x, own_y):
    """Add one bearing [rad], taken ``elapsed`` s after the first from the own position [m], to the sums:
    the intruder (x0 + vx elapsed, y0 + vy elapsed) lies on the bearing's line from the UAV, which is
    linear in (x0, y0, vx, vy)."""
    s, c = math.sin(bearing), -math.cos(bearing)
    row = (s, c, s * elapsed, c * elapsed)
    value = s * own_x + c * own_y
    out, m = [], 0
    for i in range(4):
        for j in range(i, 4):
            out.append(normal[m] + row[i] * row[j])
            m += 1
    return (out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7], out[8], out[9]), (
        rhs[0] + row[0] * value, rhs[1] + row[1] * value, rhs[2] + row[2] * value, rhs[3] + row[3] * value)


@njit(cache=True)
def dead_reckoned(t, psi_r, v_r, clock, heading, own_x, own_y):
    """The UAV's own position [m] at ``t`` [s], from that at ``clock`` [s] (heading ``heading`` [rad]): the
    engine's exact arc (:func:`losca.core.kinematics.propagate_arc`) of the constant turn rate that reaches
    the heading ``psi_r`` [rad] at the speed ``v_r`` [m/s]."""
    if clock == -math.inf or t == clock:
        return own_x, own_y
    x, y, _ = propagate_arc(own_x, own_y, heading, v_r, wrap_angle(psi_r - heading) / (t - clock), t - clock)
    return x, y


@njit(cache=True)
def ranging(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """`escape`'s early turn; from ``delay`` s after the first bearing, the plans on the bearings' fit."""
    delay, every, clearance, horizon, k, omega = params
    first, early, direction, until, hold, due, clock, heading, own_x, own_y, last, count = memory[:12]
    normal, rhs = memory[12:22], memory[22:26]
    if active == 0.0:
        return 0.0, RANGING_MEMORY
    own_x, own_y = dead_reckoned(t, psi_r, v_r, clock, heading, own_x, own_y)
    clock, heading = t, psi_r
    if stamp > last and bearing == bearing:
        if first == -math.inf:
            first, due = stamp, stamp + delay
            early = COMMITTED[bearing_bin(wrap_angle(bearing - psi_r))]
        back = v_r * (t - stamp)  # the UAV's position at the capture time, back along its heading
        normal, rhs = take_in_bearing(normal, rhs, bearing, stamp - first, own_x - back * math.cos(psi_r), own_y - back * math.sin(psi_r))
        last, count = stamp, count + 1.0
    if first > -math.inf and t >= due and count >= 4.0:
        rel_x, rel_y, vx, vy = fitted_intruder(normal, rhs, first, t, own_x, own_y)
        direction, until, hold = replan(t, psi_r, v_r, rel_x, rel_y, vx, vy, direction, until, hold, clearance, omega, horizon)
        due = t + every
    if direction == TURNING:
        command = early * FULL_RATE if first > -math.inf else 0.0
    else:
        command, hold = fly_plan(t, psi_r, direction, until, hold, k)
    return command, (first, early, direction, until, hold, due, clock, heading, own_x, own_y, last, count) + normal + rhs


@njit(cache=True)
def polar_step(y, dt, own_v0x, own_v0y, own_v1x, own_v1y, moved_x, moved_y):
    """Modified polar coordinates (bearing [rad], bearing rate [rad/s], range rate / range [1/s],
    1 / range [1/m]) of a straight intruder ``dt`` s later, the UAV's velocity going from ``own_v0`` to
    ``own_v1`` [m/s] while it moved by ``moved`` [m]: exact, and the range scales out."""
    ux, uy = math.cos(y[0]), math.sin(y[0])
    vx, vy = y[2] * ux - y[1] * uy, y[2] * uy + y[1] * ux
    sx = ux + vx * dt + y[3] * (own_v0x * dt - moved_x)
    sy = uy + vy * dt + y[3] * (own_v0y * dt - moved_y)
    wx, wy = vx + y[3] * (own_v0x - own_v1x), vy + y[3] * (own_v0y - own_v1y)
    q = sx * sx + sy * sy
    return np.array((math.atan2(sy, sx), (sx * wy - sy * wx) / q, (sx * wx + sy * wy) / q, y[3] / math.sqrt(q)))


@njit(cache=True)
def polar_filter(y, p, bearing, dt, own_v0x, own_v0y, own_v1x, own_v1y, moved_x, moved_y, variance, accel):
    """One extended Kalman filter step in modified polar coordinates (the bearings-only tracker that
    stays stable while the range is unobservable): predict with :func:`polar_step` (its Jacobian by
    central differences; intruder acceleration noise ``accel`` [m/s^2], 1 sigma), then take in the
    bearing [rad] of variance ``variance`` [rad^2]."""
    predicted = polar_step(y, dt, own_v0x, own_v0y, own_v1x, own_v1y, moved_x, moved_y)
    jacobian = np.empty((4, 4))
    for j in range(4):
        h = 1e-6 * max(abs(y[j]), 1e-4)
        up, down = y.copy(), y.copy()
        up[j] += h
        down[j] -= h
        difference = polar_step(up, dt, own_v0x, own_v0y, own_v1x, own_v1y, moved_x, moved_y) - polar_step(down, dt, own_v0x, own_v0y, own_v1x, own_v1y, moved_x, moved_y)
        difference[0] = wrap_angle(difference[0])
        jacobian[:, j] = difference / (2.0 * h)
    p = jacobian @ p @ jacobian.T
    noise = (accel * predicted[3]) ** 2 * dt
    p[1, 1] += noise
    p[2, 2] += noise
    innovation = wrap_angle(bearing - predicted[0])
    gain = p[:, 0] / (p[0, 0] + variance)
    y = predicted + gain * innovation
    y[0] = wrap_angle(y[0])
    p = p - np.outer(gain, p[0, :])
    return y, 0.5 * (p + p.T)


@njit(cache=True)
def ranging_filtered(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """`escape` until the filter's range is known to ``rho`` (relative, 1 sigma); then the plans on its estimate."""
    every, clearance, horizon, k, omega, sigma, accel, rho, range_prior = params
    direction, until, hold, due, clock, heading, own_x, own_y, last, last_x, last_y, last_vx, last_vy = memory[:13]
    y = np.array(memory[13:17])
    p = symmetric(memory[17:27])
    omega_ca, escape_memory = escape_command(t, psi_r, v_r, bearing, stamp, valid, active, ESCAPE_PARAMS, memory[27:])
    if active == 0.0:
        return 0.0, FILTERED_MEMORY
    own_x, own_y = dead_reckoned(t, psi_r, v_r, clock, heading, own_x, own_y)
    rate = wrap_angle(psi_r - heading) / (t - clock) if clock > -math.inf and t > clock else 0.0
    clock, heading = t, psi_r
    if stamp > last and bearing == bearing:
        back = t - stamp  # the UAV at the capture time, back along its arc
        at_heading = psi_r - rate * back
        at_x, at_y = own_x - v_r * back * math.cos(psi_r), own_y - v_r * back * math.sin(psi_r)
        at_vx, at_vy = v_r * math.cos(at_heading), v_r * math.sin(at_heading)
        if last == -math.inf:
            y = np.array((bearing, 0.0, 0.0, 1.0 / range_prior))
            p[:, :] = 0.0
            p[0, 0], p[1, 1], p[2, 2], p[3, 3] = sigma * sigma, 0.2 ** 2, 0.1 ** 2, (1.0 / range_prior) ** 2
            due = stamp
        else:
            y, p = polar_filter(y, p, bearing, stamp - last, last_vx, last_vy, at_vx, at_vy, at_x - last_x, at_y - last_y, sigma * sigma, accel)
        last, last_x, last_y, last_vx, last_vy = stamp, at_x, at_y, at_vx, at_vy
    if last > -math.inf and t >= due and y[3] > 0.0 and math.sqrt(max(p[3, 3], 0.0)) < rho * y[3]:
        r = 1.0 / y[3]
        ahead = t - last
        ux, uy = math.cos(y[0]), math.sin(y[0])
        vx, vy = r * (y[2] * ux - y[1] * uy) + last_vx, r * (y[2] * uy + y[1] * ux) + last_vy
        rel_x = r * ux + vx * ahead - (own_x - last_x)
        rel_y = r * uy + vy * ahead - (own_y - last_y)
        direction, until, hold = replan(t, psi_r, v_r, rel_x, rel_y, vx, vy, direction, until, hold, clearance, omega, horizon)
        due = t + every
    if direction != TURNING:
        omega_ca, hold = fly_plan(t, psi_r, direction, until, hold, k)
    upper = (p[0, 0], p[0, 1], p[0, 2], p[0, 3], p[1, 1], p[1, 2], p[1, 3], p[2, 2], p[2, 3], p[3, 3])
    return omega_ca, (direction, until, hold, due, clock, heading, own_x, own_y, last, last_x, last_y, last_vx, last_vy,
                      y[0], y[1], y[2], y[3]) + upper + escape_memory


@njit(cache=True)
def bearing_fit(normal, rhs, square, count, first, t, own_x, own_y):
    """The bearings' pseudo-linear least squares fit (the intruder's position at ``first`` [m] in the
    dead-reckoned frame and its velocity [m/s]), with the standard deviation of its range at ``t`` from
    ``own`` [m] and the bearings' scatter about it [rad], both from its residuals (their sum of squares
    ``square`` - fit . rhs, over ``count`` - 4): the fit's covariance is the residuals' variance times
    the inverse normal matrix."""
    a, b = symmetric(normal), np.array(rhs)
    fit = np.linalg.lstsq(a, b, 1e-13)[0]
    elapsed = t - first
    dx, dy = fit[0] + fit[2] * elapsed - own_x, fit[1] + fit[3] * elapsed - own_y
    r = math.hypot(dx, dy)
    values, vectors = np.linalg.eigh(a)
    if count <= 4.0 or not r > 0.0 or not values[0] > 1e-15 * values[-1]:
        return fit[0], fit[1], fit[2], fit[3], math.inf, math.inf  # not yet observable: the UAV has not turned enough
    variance = max(square - fit @ b, 0.0) / (count - 4.0)
    projected = vectors.T @ np.array((dx / r, dy / r, dx / r * elapsed, dy / r * elapsed))
    return fit[0], fit[1], fit[2], fit[3], math.sqrt(variance * np.sum(projected * projected / values)), math.sqrt(variance) / r


@njit(cache=True)
def ranging_gated(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """`escape` until the bearings' fit knows the range to ``rho`` (relative, 1 sigma, from its own
    residuals; asked every GATE s); then the plans on the fit, until a bearing strays more than
    ``outlier`` times the fit's own scatter from the last fit planned on (the intruder is not
    straight): `escape` again from there on."""
    every, clearance, horizon, k, omega, rho, outlier = params
    direction, until, hold, due, clock, heading, own_x, own_y, last, first, count, square = memory[:12]
    fit_x, fit_y, fit_vx, fit_vy, scatter = memory[12:17]
    normal, rhs = memory[17:27], memory[27:31]
    omega_ca, escape_memory = escape_command(t, psi_r, v_r, bearing, stamp, valid, active, ESCAPE_PARAMS, memory[31:])
    if active == 0.0:
        return 0.0, GATED_MEMORY
    own_x, own_y = dead_reckoned(t, psi_r, v_r, clock, heading, own_x, own_y)
    clock, heading = t, psi_r
    planned = direction != TURNING and direction != STRAYED
    if stamp > last and bearing == bearing:
        if first == -math.inf:
            first, due = stamp, stamp
        back = v_r * (t - stamp)
        at_x, at_y = own_x - back * math.cos(psi_r), own_y - back * math.sin(psi_r)
        elapsed = stamp - first
        if planned and abs(wrap_angle(bearing - math.atan2(fit_y + fit_vy * elapsed - at_y, fit_x + fit_vx * elapsed - at_x))) > outlier * max(scatter, FLOOR):
            direction, planned = STRAYED, False
        normal, rhs = take_in_bearing(normal, rhs, bearing, elapsed, at_x, at_y)
        value = math.sin(bearing) * at_x - math.cos(bearing) * at_y
        last, count, square = stamp, count + 1.0, square + value * value
    if direction != STRAYED and first > -math.inf and t >= due and count > 4.0:
        x, y, vx, vy, spread, spread_angle = bearing_fit(normal, rhs, square, count, first, t, own_x, own_y)
        rel_x, rel_y = x + vx * (t - first) - own_x, y + vy * (t - first) - own_y
        due = t + GATE
        if spread < rho * math.hypot(rel_x, rel_y):
            fit_x, fit_y, fit_vx, fit_vy, scatter = x, y, vx, vy, spread_angle
            direction, until, hold = replan(t, psi_r, v_r, rel_x, rel_y, vx, vy, direction, until, hold, clearance, omega, horizon)
            planned = direction != TURNING
            due = t + every
    if planned:
        omega_ca, hold = fly_plan(t, psi_r, direction, until, hold, k)
    return omega_ca, ((direction, until, hold, due, clock, heading, own_x, own_y, last, first, count, square, fit_x, fit_y, fit_vx, fit_vy, scatter)
                      + normal + rhs + escape_memory)


GATED_MEMORY = (TURNING, 0.0, math.nan, math.inf, -math.inf, 0.0, 0.0, 0.0, -math.inf, -math.inf, 0.0, 0.0) + (0.0,) * 19 + ESCAPE_MEMORY
FILTERED_MEMORY = (TURNING, 0.0, math.nan, math.inf, -math.inf, 0.0, 0.0, 0.0, -math.inf, 0.0, 0.0, 0.0, 0.0) + (0.0,) * 14 + ESCAPE_MEMORY

RANGING_MEMORY = (-math.inf, 0.0, TURNING, 0.0, math.nan, 0.0, -math.inf, 0.0, 0.0, 0.0, -math.inf, 0.0) + (0.0,) * 14

PLAN_PARAMS = {
    "delay": Param(0.0, 0.0, 60.0, "s", "time from the switch-on to the first plan"),
    "every": Param(1.0, 0.02, 60.0, "s", "time between plans"),
    "clearance": Param(250.0, 0.0, 1e4, "m", "predicted minimum distance that is enough"),
    "horizon": Param(300.0, 1.0, 1e4, "s", "how far ahead a plan is scored"),
    "k": Param(10.0, 1e-3, 1e3, "1/s", "gain that holds a plan's heading"),
}
PLAN_AFTER_ESCAPE = Law(
    "plan-after-escape", plan_after_escape, FULL_INFO, "escape on the exact bearing for `delay` s, then the best plan on the exact state",
    params=PLAN_PARAMS,
    memory={"first": -math.inf, "direction": TURNING, "until": 0.0, "hold": math.nan, "due": 0.0,
            **{f"escape_{name}": value for name, value in zip(ESCAPE.memory, ESCAPE_MEMORY)}},
)  # fmt: skip
PLAN_AFTER_TURN = Law(
    "plan-after-turn", plan_after_turn, FULL_INFO, "escape's early turn for `delay` s, then the best plan on the exact state",
    params=PLAN_PARAMS,
    memory={"first": -math.inf, "early": 0.0, "direction": TURNING, "until": 0.0, "hold": math.nan, "due": 0.0},
)  # fmt: skip
ASSUMED_TURN = {"omega": Param(0.2, 1e-3, 10.0, "rad/s", "turn rate the plans assume")}
ESTIMATE_PLAN_PARAMS = {name: PLAN_PARAMS[name] for name in ("every", "clearance", "horizon", "k")} | ASSUMED_TURN
"""The plans' parameters of a law that begins them when its estimate allows, not after a delay."""
RANGING = Law(
    "ranging", ranging, description="escape's early turn, then the best plan on a straight intruder fitted to the bearings",
    params=PLAN_PARAMS | ASSUMED_TURN,
    memory=dict(zip(("first", "early", "direction", "until", "hold", "due", "clock", "heading", "own_x", "own_y", "last", "count")
                    + tuple(f"normal_{i}" for i in range(10)) + tuple(f"rhs_{i}" for i in range(4)), RANGING_MEMORY)),
)  # fmt: skip


RANGING_FILTERED = Law(
    "ranging-filtered", ranging_filtered,
    description="escape until a modified-polar Kalman filter of the bearings knows the range, then the best plan on its estimate",
    params=ESTIMATE_PLAN_PARAMS | {
        "sigma": Param(math.radians(0.5), 1e-6, 0.5, "rad", "bearing noise the filter assumes (1 sigma)"),
        "accel": Param(1.0, 0.0, 100.0, "m/s^2", "intruder acceleration the filter allows (1 sigma)"),
        "rho": Param(0.2, 0.0, 10.0, "", "relative range uncertainty (1 sigma) below which a plan is flown"),
        "range_prior": Param(1000.0, 1.0, 1e5, "m", "range at the first bearing (the filter's prior; its 1 / range has this as its 1 sigma too)"),
    },
    memory=dict(zip(("direction", "until", "hold", "due", "clock", "heading", "own_x", "own_y", "last", "last_x", "last_y", "last_vx", "last_vy",
                     "bearing", "bearing_rate", "range_rate_over_range", "inverse_range") + tuple(f"p_{i}" for i in range(10))
                    + tuple(f"escape_{name}" for name in ESCAPE.memory), FILTERED_MEMORY)),
)  # fmt: skip


RANGING_GATED = Law(
    "ranging-gated", ranging_gated,
    description="escape until the bearings' fit knows the range (from its own residuals), then the best plan on the fit",
    params=ESTIMATE_PLAN_PARAMS | {
        "rho": Param(0.01, 0.0, 10.0, "", "relative range uncertainty (1 sigma, from the fit's residuals) below which a plan is flown"),
        "outlier": Param(1.0, 0.0, 100.0, "", "a bearing this many times the fit's scatter from it ends the plans")},
    memory=dict(zip(("direction", "until", "hold", "due", "clock", "heading", "own_x", "own_y", "last", "first", "count", "square",
                     "fit_x", "fit_y", "fit_vx", "fit_vy", "scatter") + tuple(f"normal_{i}" for i in range(10)) + tuple(f"rhs_{i}" for i in range(4))
                    + tuple(f"escape_{name}" for name in ESCAPE.memory), GATED_MEMORY)),
)  # fmt: skip


def default_laws():
    """`escape`, each full-information study at its delays, and the three LOS-only estimators."""
    laws = [make_law("escape")]
    laws += [make_law(PLAN_AFTER_ESCAPE.name, delay=d) for d in (2.0, 3.0, 4.0, 6.0)]
    laws += [make_law(PLAN_AFTER_TURN.name, delay=d) for d in (0.0, 0.5, 1.0, 2.0, 3.0)]
    laws += [make_law(RANGING.name, delay=d) for d in (0.5, 1.0, 2.0)]
    laws += [make_law(RANGING_FILTERED.name, accel=a, rho=r) for a in (0.0, 1.0) for r in (0.1, 0.2)]
    return laws + [make_law(RANGING_GATED.name)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--sensor", default="ideal")
    parser.add_argument("--laws", help="instead of the default list: laws as compare's --laws")
    parser.add_argument("--spec", default=SPEC, help="campaign spec (default: the design spec)")
    args = parser.parse_args()
    for law in (PLAN_AFTER_ESCAPE, PLAN_AFTER_TURN, RANGING, RANGING_FILTERED, RANGING_GATED):
        register_law(law)
    spec = load_campaign_spec(args.spec)
    laws = parse_laws(args.laws) if args.laws else default_laws()
    results = compare_laws(spec, laws, sensor_profile(args.sensor), args.n, args.seed)
    print(compare_markdown(spec, args.sensor, args.n, args.seed, results))


if __name__ == "__main__":
    main()
