"""The batch engine: many encounters in one call on the same kernel as the single run."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from .core import layout as L
from .core.engine import simulate_batch, simulate_kernel
from .encounters import EncounterBatch
from .errors import ParameterError

__all__ = ["BatchSummary", "available_threads", "run_batch", "run_one"]


def available_threads() -> int:
    """Threads numba may use on this machine."""
    return int(numba.config.NUMBA_NUM_THREADS)


@dataclass(frozen=True, eq=False)
class BatchSummary:
    """Per-encounter results of one batch (SI units)."""

    min_distance: np.ndarray
    time_of_min_distance: np.ndarray
    time_in_avoidance: np.ndarray
    duration: np.ndarray
    max_deviation: np.ndarray
    path_length: np.ndarray
    extra_path_length: np.ndarray
    first_detection: np.ndarray
    steps: np.ndarray


def run_batch(batch: EncounterBatch, threads: int | None = None) -> BatchSummary:
    """Fly every encounter of ``batch`` in parallel (``threads`` numba threads; default all)."""
    threads = available_threads() if threads is None else threads
    if not 1 <= threads <= available_threads():
        raise ParameterError(f"threads must be between 1 and {available_threads()} (got {threads})")
    n = batch.x0.shape[0]
    summaries = np.empty((n, L.NS))
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        simulate_batch(
            np.ascontiguousarray(batch.x0),
            np.ascontiguousarray(batch.p),
            np.ascontiguousarray(batch.schedule_t),
            np.ascontiguousarray(batch.schedule_w),
            batch.n_steps,
            np.zeros(n),
            np.ascontiguousarray(batch.seeds, dtype=np.uint64),
            summaries,
        )
    finally:
        numba.set_num_threads(previous)
    dt = batch.p[:, L.P_DT] if n else np.empty(0)
    steps = summaries[:, L.S_STEPS]
    return BatchSummary(
        min_distance=summaries[:, L.S_MIN_D].copy(),
        time_of_min_distance=summaries[:, L.S_T_MIN_D].copy(),
        time_in_avoidance=summaries[:, L.S_STEPS_ON] * dt,
        duration=steps * dt,
        max_deviation=summaries[:, L.S_MAX_DEVIATION].copy(),
        path_length=summaries[:, L.S_PATH_LENGTH].copy(),
        extra_path_length=summaries[:, L.S_EXTRA_PATH].copy(),
        first_detection=summaries[:, L.S_FIRST_ON].copy(),
        steps=steps.astype(np.int64),
    )


def run_one(batch: EncounterBatch, j: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The single-run path for encounter ``j`` of ``batch``: its recorded time series and S_* summary."""
    record = np.empty((batch.n_steps + 1, L.NR))
    summary = np.empty(L.NS)
    simulate_kernel(
        batch.x0[j], batch.p[j], batch.schedule_t[j], batch.schedule_w[j], batch.n_steps, 0.0, np.uint64(batch.seeds[j]), record, summary
    )
    steps = int(summary[L.S_STEPS])
    data = {name: record[: steps + 1, k].copy() for k, name in enumerate(L.RECORD_COLUMNS)}
    return data, summary
