"""``losca bench``: throughput of the engine on ``straight-line-v1`` (a benchmark, never a test).

Encounter-steps are control holds integrated one by one: for the kernel figures, coasting and the early
stop are off, so every encounter flies its full horizon step by step. Kernel figures are the best of
three runs (the machine's other load only ever slows a run down).
"""

from __future__ import annotations

import math
import resource
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from numba import njit

from .core.engine import RUN, SUMMARY
from .core.laws import SIDE_FIXED, tangent_step
from .evaluation.campaign import plan_campaign, run_campaign
from .evaluation.encounters import draw_encounters, load_campaign_spec, lower
from .flight.engine import Batch, available_threads, run_batch
from .flight.laws import Law, law_names, make_law, register_law
from .flight.reference import simulate_reference
from .flight.sim import fly_single
from .seeds import generator

SPEC = "straight-line-v1"
REPEATS = 3
USER_LAW = "bench-user-paper"


@njit(cache=True)
def _user_paper(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """The paper law written as a user would, registered from outside the package's laws."""
    k, tau = params
    return tangent_step(t, psi_r, bearing, stamp, valid, active, memory, k, 0.0, 0.0, 1.0, SIDE_FIXED, 1.0, tau)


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
        run_batch(replace(warm.rows(slice(0, 2)), n_steps=50), 1)

    def rows(b: Batch, k: int) -> Batch:
        return b.rows(slice(0, k))

    t_one, t_user, t_all = math.inf, math.inf, math.inf
    for _ in range(REPEATS):  # best of REPEATS, the built-in and the user law alternating
        one, elapsed = _timed(lambda: run_batch(rows(batch, n_batch), 1))
        t_one = min(t_one, elapsed)
        user_one, elapsed = _timed(lambda: run_batch(rows(user, n_batch), 1))
        t_user = min(t_user, elapsed)
        every, elapsed = _timed(lambda: run_batch(rows(batch, n_batch * available_threads()), available_threads()))
        t_all = min(t_all, elapsed)
    single_rows = min(20, n_batch)
    fly_single(batch, 0)
    singles, t_single = _timed(lambda: [fly_single(batch, j)[1][SUMMARY.holds] for j in range(single_rows)])

    reference_rows = 3
    dt = float(batch.run[0, RUN.dt])
    t_ref = 0.0
    for j in range(reference_rows):
        _, elapsed = _timed(lambda j=j: simulate_reference(batch.rows(slice(j, j + 1)), rtol=1e-8, atol=1e-6))
        t_ref += elapsed

    with tempfile.TemporaryDirectory() as folder:
        plan = plan_campaign(spec, n_campaign, seed)
        _, t_campaign = _timed(lambda: run_campaign(plan, Path(folder) / "c"))

    builtin_rate = float(one.steps.sum() / t_one)
    user_rate = float(user_one.steps.sum() / t_user)
    return {
        "spec": SPEC,
        "threads": available_threads(),
        "batch_steps_per_s_1core": builtin_rate,
        "batch_steps_per_s_all": float(every.steps.sum() / t_all),
        "parallel_speedup": float((every.steps.sum() / t_all) / builtin_rate),
        "user_law_steps_per_s_1core": user_rate,
        "user_law_cost_ratio": builtin_rate / user_rate,
        "single_run_steps_per_s": float(sum(singles) / t_single),
        "solve_ivp_steps_per_s": float(reference_rows * batch.n_steps / t_ref),
        "solve_ivp_rtol": 1e-8,
        "campaign_pairs_per_s": float(n_campaign / t_campaign),
        "campaign_projected_s_for_1e6_pairs": float(1e6 * t_campaign / n_campaign),
        "control_rate_hz": float(1.0 / dt),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }
