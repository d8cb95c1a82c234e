"""``losca bench``: throughput of the engine on ``straight-line-v1`` (a benchmark, never a test).

Encounter-steps are control holds integrated one by one: for the kernel figures, coasting and the early
stop are off, so every encounter flies its full horizon step by step.
"""

from __future__ import annotations

import resource
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .campaign import plan_campaign, run_campaign
from .core import layout as L
from .encounters import EncounterBatch, draw_encounters, load_campaign_spec, lower
from .engine import available_threads, run_batch, run_one
from .reference import simulate_reference
from .sim import Problem

SPEC = "straight-line-v1"


def _stepping(batch: EncounterBatch) -> EncounterBatch:
    p = batch.p.copy()
    p[:, L.P_COAST] = 0.0
    p[:, L.P_STOP_RANGE] = np.inf
    return replace(batch, p=p)


def _timed(fn):
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start


def run_bench(n_batch: int = 400, n_campaign: int = 20_000, seed: int = 0) -> dict:
    """Measure and return the figures (keys as ``losca bench --json``)."""
    spec = load_campaign_spec(SPEC)
    draws = draw_encounters(spec, np.random.default_rng(seed), 0, n_batch * available_threads())
    batch = _stepping(lower(spec, draws, avoidance=True))
    run_batch(replace(batch.rows(slice(0, 2)), n_steps=50), 1)

    def rows(k: int) -> EncounterBatch:
        return batch.rows(slice(0, k))

    one, t_one = _timed(lambda: run_batch(rows(n_batch), 1))
    every, t_all = _timed(lambda: run_batch(rows(n_batch * available_threads()), available_threads()))
    single_rows = min(20, n_batch)
    run_one(rows(1), 0)
    singles, t_single = _timed(lambda: [run_one(batch, j)[1][L.S_HOLDS] for j in range(single_rows)])

    reference_rows = 3
    dt = batch.p[0, L.P_DT]
    t_ref = 0.0
    for j in range(reference_rows):
        problem = Problem(None, None, True, batch.p[j], batch.x0[j], np.empty(0), np.empty(0), batch.n_steps)
        _, elapsed = _timed(lambda problem=problem: simulate_reference(problem, rtol=1e-8, atol=1e-6))
        t_ref += elapsed

    with tempfile.TemporaryDirectory() as folder:
        plan = plan_campaign(spec, n_campaign, seed)
        _, t_campaign = _timed(lambda: run_campaign(plan, Path(folder) / "c"))

    return {
        "spec": SPEC,
        "threads": available_threads(),
        "batch_steps_per_s_1core": float(one.steps.sum() / t_one),
        "batch_steps_per_s_all": float(every.steps.sum() / t_all),
        "parallel_speedup": float((every.steps.sum() / t_all) / (one.steps.sum() / t_one)),
        "single_run_steps_per_s": float(sum(singles) / t_single),
        "solve_ivp_steps_per_s": float(reference_rows * batch.n_steps / t_ref),
        "solve_ivp_rtol": 1e-8,
        "campaign_pairs_per_s": float(n_campaign / t_campaign),
        "campaign_projected_s_for_1e6_pairs": float(1e6 * t_campaign / n_campaign),
        "control_rate_hz": float(1.0 / dt),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }
