"""``losca bench``: throughput of the engine on ``straight-line-v1`` (a benchmark, never a test).

Encounter-steps are control holds integrated one by one: for the kernel figures, coasting and the early
stop are off, so every encounter flies its full horizon step by step. The floor (:func:`floor_loop`) is
the minimal closed-loop step written as one plain loop, timed in the same run on the same encounters:
the yardstick of the engine's per-core speed (``batch_to_floor_ratio``), with the full-featured step
(``camera-good`` sensor, switch, law memory) against it too. The engine's figures are those of the
kernel specialised to the law, which a campaign flies from its first encounter where numba's cache holds
it (the paper law's ships with the install) and else once its law has flown
:data:`~losca.flight.engine.SPECIALISE_AFTER` encounter-steps (the projected 10^6 campaign too); the
kernel every law shares (what a law without a kernel of its own flies first) is timed beside it
(``shared_kernel_steps_per_s_1core``). Kernel figures
are the best of three runs (the machine's other load only ever slows a run down).
"""

from __future__ import annotations

import math
import resource
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numba import njit

from .core.engine import OBSTACLE, RUN, STATE, SUMMARY, UAV
from .core.geometry import HALF_PI, wrap_angle
from .core.kinematics import half_angle_sin_cos
from .core.laws import SIDE_FIXED, tangent_step
from .core.sensors import SENSOR
from .evaluation.campaign import plan_campaign, run_campaign
from .evaluation.encounters import draw_encounters, load_campaign_spec, lower
from .flight import engine as flight_engine
from .flight.engine import Batch, available_threads, run_batch
from .flight.laws import Law, law_names, make_law, register_law
from .flight.reference import simulate_reference
from .flight.sensors import sensor_profile
from .flight.sim import fly_single
from .seeds import generator

SPEC = "straight-line-v1"
REPEATS = 3
SCALING_REPEATS = 5
"""Best of how many for the time exponents: a ratio of two times needs more than one time does."""
USER_LAW = "bench-user-paper"
ENGINE = "specialised"
"""The kernel the engine's figures are flown through (:func:`losca.flight.engine.fly`)."""


@njit(cache=True)
def _user_paper(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """The paper law written as a user would, registered from outside the package's laws."""
    k, tau = params
    return tangent_step(t, psi_r, bearing, stamp, valid, active, memory, k, 0.0, 0.0, 1.0, SIDE_FIXED, 1.0, tau)


@njit(cache=True, inline="always")
def floor_start(x0, v_o, acquire_range, j):
    """Encounter ``j``'s floor state (UAV x, y, psi, cos psi, sin psi; obstacle x, y; relative x, y; the
    minimum so far; 1 once on) and constants (obstacle velocity x, y; the acquire range squared)."""
    xr, yr, psi, xo, yo = x0[j, 0], x0[j, 1], x0[j, 2], x0[j, 3], x0[j, 4]
    ax, ay = xo - xr, yo - yr
    state = (xr, yr, psi, math.cos(psi), math.sin(psi), xo, yo, ax, ay, math.sqrt(ax * ax + ay * ay), 0.0)
    return state, (v_o[j] * math.cos(x0[j, 5]), v_o[j] * math.sin(x0[j, 5]), acquire_range[j] * acquire_range[j])


@njit(cache=True, inline="always")
def floor_step(state, v_r, constants, k, turn_rate_max, dt):
    """One step of the floor: the paper law on the exact bearing once within the acquire range (latched),
    one exact arc, the straight obstacle, the chord minimum. Returns the new state (layout as
    :func:`floor_start`'s)."""
    xr, yr, psi, c, s, xo, yo, ax, ay, best, on = state
    vox, voy, limit = constants
    if on == 0.0 and ax * ax + ay * ay <= limit:
        on = 1.0
    omega = 0.0
    if on != 0.0:
        eta = wrap_angle(psi - math.atan2(ay, ax) + HALF_PI)
        omega = min(max(-k * eta, -turn_rate_max), turn_rate_max)
    sin_h, cos_h, sinc = half_angle_sin_cos(0.5 * omega * dt)
    chord = v_r * dt * sinc
    xr += chord * (c * cos_h - s * sin_h)
    yr += chord * (s * cos_h + c * sin_h)
    cos_2h, sin_2h = 1.0 - 2.0 * sin_h * sin_h, 2.0 * sin_h * cos_h
    c, s = c * cos_2h - s * sin_2h, s * cos_2h + c * sin_2h
    psi = wrap_angle(psi + omega * dt)
    xo += vox * dt
    yo += voy * dt
    bx, by = xo - xr, yo - yr
    ex, ey = bx - ax, by - ay
    ee = ex * ex + ey * ey
    frac = min(1.0, max(0.0, -(ax * ex + ay * ey) / ee)) if ee > 0.0 else 0.0
    cx, cy = ax + frac * ex, ay + frac * ey
    best = min(best, math.sqrt(cx * cx + cy * cy))
    return (xr, yr, psi, c, s, xo, yo, bx, by, best, on)


@njit(cache=True)
def floor_loop(x0, v_r, v_o, k, turn_rate_max, acquire_range, dt, n_steps, min_distance):
    """The floor: the minimal closed-loop step (:func:`floor_step`) as one plain loop, one encounter
    after the other. Returns the steps flown; ``min_distance`` receives each encounter's minimum [m]."""
    steps = 0
    for j in range(x0.shape[0]):
        state, constants = floor_start(x0, v_o, acquire_range, j)
        for _ in range(n_steps):
            state = floor_step(state, v_r[j], constants, k, turn_rate_max, dt)
            steps += 1
        min_distance[j] = state[9]
    return steps


def floor_inputs(batch: Batch) -> tuple:
    """The floor's arguments for the encounters of ``batch`` (paper law, straight obstacle, ideal sensor)."""
    return (
        np.ascontiguousarray(batch.x0), batch.uav[:, UAV.speed].copy(), batch.obstacle[:, OBSTACLE.speed].copy(),
        float(batch.law.params["k"]), float(batch.uav[0, UAV.turn_rate_max]), batch.sensor[:, SENSOR.acquire_range].copy(),
        float(batch.run[0, RUN.dt]), int(batch.n_steps), np.empty(len(batch)),
    )  # fmt: skip


def _user_law():
    if USER_LAW not in law_names():
        paper = make_law("paper").law
        register_law(Law(USER_LAW, _user_paper, description="bench: the paper law as a user law", params=dict(paper.params), memory=dict(paper.memory)))
    return make_law(USER_LAW)


def _stepping(batch: Batch) -> Batch:
    run = batch.run.copy()
    run[:, RUN.coast] = 0.0
    run[:, RUN.stop_range] = math.inf
    return replace(batch, run=run)


INTRUDER_COUNTS = (1, 2, 4, 8)


def intruder_scaling(n: int = 200, seed: int = 0) -> dict:
    """Cost of a control step against 1, 2, 4 and 8 intruders (paper law, ideal sensor, 1 core, stepping):
    the same ``multi-intruder-v1`` draws with 8 intruders each, truncated; a least-squares line through the
    four costs and its largest relative residual (how linear the cost is in the intruder count)."""
    spec = load_campaign_spec("multi-intruder-v1")
    encounter = spec.encounter.model_copy(update={"intruders": spec.encounter.intruders.model_copy(update={"low": 8, "high": 8})})
    spec = spec.model_copy(update={"encounter": encounter})
    full = _stepping(lower(spec, draw_encounters(spec, generator(seed, 0), 0, n), avoidance=True))
    costs = []
    for count in INTRUDER_COUNTS:
        intruders = full.intruders.copy()
        intruders[:, count - 1 :, :] = np.nan
        batch = replace(full, intruders=intruders)
        run_batch(replace(batch.rows(slice(0, 2)), n_steps=50), 1, ENGINE)
        best = math.inf
        for _ in range(REPEATS):
            flown, elapsed = _timed(lambda: run_batch(batch, 1, ENGINE))
            best = min(best, elapsed / flown.steps.sum())
        costs.append(best * 1e9)
    slope, intercept = np.polyfit(INTRUDER_COUNTS, costs, 1)
    fitted = intercept + slope * np.array(INTRUDER_COUNTS)
    return {
        "intruders": list(INTRUDER_COUNTS),
        "ns_per_step": [float(c) for c in costs],
        "fit_ns_per_intruder": float(slope),
        "fit_ns_fixed": float(intercept),
        "fit_max_relative_residual": float(np.max(np.abs(np.array(costs) - fitted) / np.array(costs))),
    }


@dataclass(frozen=True)
class Goal:
    """A speed goal that ``losca bench`` checks: ``figure`` (a key of its figures, ``a.b`` for a nested
    one) against ``low`` and ``high`` (None: unbounded)."""

    name: str
    figure: str
    low: float | None = None
    high: float | None = None

    def measured(self, figures: dict) -> float:
        value = figures
        for part in self.figure.split("."):
            value = value[part]
        return float(value)

    def met(self, value: float) -> bool:
        return (self.low is None or value >= self.low) and (self.high is None or value <= self.high)


GOALS = (
    Goal("batch engine per core, against the floor", "batch_to_floor_ratio", low=0.5),
    Goal("speedup from every core, per core (1.8x from 2)", "parallel_efficiency", low=0.9),
    Goal("10^6 paired encounters of straight-line-v1 [s], projected", "campaign_projected_s_for_1e6_pairs", high=60.0),
    Goal("time against the number of encounters, exponent", "time_exponent.encounters", low=0.95, high=1.05),
    Goal("time against the horizon, exponent", "time_exponent.horizon", low=0.95, high=1.05),
)
"""The speed goals of the engine on the machine it runs on (those a bench can measure; a whole 10^6 campaign's
wall time and memory, the Dask path and the cold start are measured by ``benchmarks/``)."""


def goals(figures: dict) -> list[dict]:
    """Each of :data:`GOALS` with its measured value and whether ``figures`` meet it (None where the figure
    is NaN: not measurable here, as a speedup on one core)."""
    out = []
    for goal in GOALS:
        value = goal.measured(figures)
        out.append({
            "goal": goal.name, "figure": goal.figure, "measured": value, "low": goal.low, "high": goal.high,
            "met": None if math.isnan(value) else goal.met(value),
        })  # fmt: skip
    return out


RECEDING_SPEED = 10.0
"""How fast the obstacles of :func:`_receding` move away from the UAV [m/s]."""


def _receding(batch: Batch) -> Batch:
    """``batch``'s encounters with each obstacle flying straight away from the UAV along the line of
    sight, :data:`RECEDING_SPEED` faster than the UAV: flown without avoidance, every step of the horizon
    is alike (both straight, the range opening at a constant rate, the minimum distance the first)."""
    x0, obstacle = batch.x0.copy(), batch.obstacle.copy()
    rx, ry = x0[:, STATE.x_o] - x0[:, STATE.x_r], x0[:, STATE.y_o] - x0[:, STATE.y_r]
    r = np.hypot(rx, ry)
    v_r, psi_r = batch.uav[:, UAV.speed], x0[:, STATE.psi_r]
    vx, vy = v_r * np.cos(psi_r) + RECEDING_SPEED * rx / r, v_r * np.sin(psi_r) + RECEDING_SPEED * ry / r
    x0[:, STATE.psi_o] = np.arctan2(vy, vx)
    obstacle[:, OBSTACLE.speed] = np.hypot(vx, vy)
    return replace(batch, x0=x0, obstacle=obstacle)


def scaling_exponents(n: int = 2000, seed: int = 0) -> dict:
    """Exponents of the time against the number of encounters (campaign mode: coasting and the early stop
    on; n and 4n) and against the horizon (stepping, every hold integrated; n / 4 encounters at half and at
    the full horizon), on ``straight-line-v1`` with the paper law, 1 core, best of :data:`SCALING_REPEATS`
    with the two sizes timed in turn; 1 is linear.

    The horizon's steps are not alike: the UAV turns from detection until the obstacle is lost and then
    holds its heading, a straight step is cheaper than a turning one, and a chord that cannot lower the
    minimum distance skips its square root, so the second half of the horizon costs less per step than
    the first and the exponent falls below 1. ``horizon_alike_steps`` is the horizon's exponent where
    every step is alike: the same n / 4 encounters unavoided, each obstacle receding from the UAV
    (:func:`_receding`)."""
    spec = load_campaign_spec(SPEC)
    draws = draw_encounters(spec, generator(seed, 0), 0, 4 * n)
    campaign = lower(spec, draws, avoidance=True)
    run_batch(replace(campaign.rows(slice(0, 2)), n_steps=50), 1, ENGINE)

    def ratio(large: Batch, small: Batch) -> float:
        """Best time of ``large`` over best time of ``small``, the two timed in turn (a slow spell of the
        machine then slows both, not one)."""
        t_large, t_small = math.inf, math.inf
        for _ in range(SCALING_REPEATS):
            t_large = min(t_large, _timed(lambda: run_batch(large, 1, ENGINE))[1])
            t_small = min(t_small, _timed(lambda: run_batch(small, 1, ENGINE))[1])
        return t_large / t_small

    encounters = math.log(ratio(campaign, campaign.rows(slice(0, n)))) / math.log(4.0)
    stepping = _stepping(campaign.rows(slice(0, n // 4)))
    horizon = math.log(ratio(stepping, replace(stepping, n_steps=stepping.n_steps // 2))) / math.log(2.0)
    alike = _receding(_stepping(lower(spec, draws, avoidance=False).rows(slice(0, n // 4))))
    horizon_alike = math.log(ratio(alike, replace(alike, n_steps=alike.n_steps // 2))) / math.log(2.0)
    return {"encounters": float(encounters), "horizon": float(horizon), "horizon_alike_steps": float(horizon_alike)}


def _timed(fn):
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start


def run_bench(n_batch: int = 400, n_campaign: int = 20_000, seed: int = 0) -> dict:
    """Measure and return the figures (keys as ``losca bench --json``)."""
    spec = load_campaign_spec(SPEC)
    draws = draw_encounters(spec, generator(seed, 0), 0, n_batch * available_threads())
    batch = _stepping(lower(spec, draws, avoidance=True))
    user = batch.with_law(_user_law())
    for warm in (batch, user):
        run_batch(replace(warm.rows(slice(0, 2)), n_steps=50), 1, ENGINE)
    run_batch(replace(batch.rows(slice(0, 2)), n_steps=50), 1, "shared")

    def rows(b: Batch, k: int) -> Batch:
        return b.rows(slice(0, k))

    featured = _stepping(lower(spec, draws, avoidance=True, sensor=sensor_profile("camera-good")))
    run_batch(replace(featured.rows(slice(0, 2)), n_steps=50), 1, ENGINE)
    floor_args = floor_inputs(rows(batch, n_batch))
    floor_loop(*floor_inputs(replace(batch.rows(slice(0, 2)), n_steps=50)))
    t_one, t_user, t_all, t_floor, t_featured, t_shared = (math.inf,) * 6
    for _ in range(REPEATS):  # best of REPEATS, the engine, the floor and the variants alternating
        one, elapsed = _timed(lambda: run_batch(rows(batch, n_batch), 1, ENGINE))
        t_one = min(t_one, elapsed)
        floor_steps, elapsed = _timed(lambda: floor_loop(*floor_args))
        t_floor = min(t_floor, elapsed)
        featured_one, elapsed = _timed(lambda: run_batch(rows(featured, n_batch), 1, ENGINE))
        t_featured = min(t_featured, elapsed)
        user_one, elapsed = _timed(lambda: run_batch(rows(user, n_batch), 1, ENGINE))
        t_user = min(t_user, elapsed)
        every, elapsed = _timed(lambda: run_batch(rows(batch, n_batch * available_threads()), available_threads(), ENGINE))
        t_all = min(t_all, elapsed)
        shared_one, elapsed = _timed(lambda: run_batch(rows(batch, n_batch), 1, "shared"))
        t_shared = min(t_shared, elapsed)
    single_rows = min(20, n_batch)
    fly_single(batch, 0)
    singles, t_single = _timed(lambda: [fly_single(batch, j)[1][SUMMARY.holds] for j in range(single_rows)])

    reference_rows = 3
    dt = float(batch.run[0, RUN.dt])
    t_ref = 0.0
    for j in range(reference_rows):
        _, elapsed = _timed(lambda j=j: simulate_reference(batch.rows(slice(j, j + 1)), rtol=1e-8, atol=1e-6))
        t_ref += elapsed

    # A 10^6 campaign flies the kernel specialised to its law, from its first encounter where numba's cache
    # holds it and else after its first 2 x 10^4 (flight.engine.SPECIALISE_AFTER): the projection times that
    # one, compiled (or loaded) here so that fly takes it from the first encounter.
    flight_engine.compiled_kernel(batch, specialised=True)
    with tempfile.TemporaryDirectory() as folder:
        plan = plan_campaign(spec, n_campaign, seed)
        _, t_campaign = _timed(lambda: run_campaign(plan, Path(folder) / "c"))

    builtin_rate = float(one.steps.sum() / t_one)
    user_rate = float(user_one.steps.sum() / t_user)
    floor_rate = float(floor_steps / t_floor)
    featured_rate = float(featured_one.steps.sum() / t_featured)
    figures = {
        "spec": SPEC,
        "threads": available_threads(),
        "batch_steps_per_s_1core": builtin_rate,
        "batch_steps_per_s_all": float(every.steps.sum() / t_all),
        "parallel_speedup": float((every.steps.sum() / t_all) / builtin_rate),
        "parallel_efficiency": (
            float((every.steps.sum() / t_all) / builtin_rate / available_threads()) if available_threads() > 1 else math.nan
        ),
        "floor_steps_per_s": floor_rate,
        "batch_to_floor_ratio": builtin_rate / floor_rate,
        "full_featured_steps_per_s_1core": featured_rate,
        "full_featured_to_floor_ratio": featured_rate / floor_rate,
        "shared_kernel_steps_per_s_1core": float(shared_one.steps.sum() / t_shared),
        "shared_kernel_to_floor_ratio": float(shared_one.steps.sum() / t_shared) / floor_rate,
        "user_law_steps_per_s_1core": user_rate,
        "user_law_cost_ratio": builtin_rate / user_rate,
        "single_run_steps_per_s": float(sum(singles) / t_single),
        "solve_ivp_steps_per_s": float(reference_rows * batch.n_steps / t_ref),
        "solve_ivp_rtol": 1e-8,
        "campaign_pairs_per_s": float(n_campaign / t_campaign),
        "campaign_projected_s_for_1e6_pairs": float(1e6 * t_campaign / n_campaign),
        "control_rate_hz": float(1.0 / dt),
        "intruder_step_cost": intruder_scaling(),
        "time_exponent": scaling_exponents(),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }
    return {**figures, "goals": goals(figures)}
