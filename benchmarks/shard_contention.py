"""How long one campaign shard takes alone, beside a second one on two plain processes, and on two Dask
workers (a benchmark for the Dask goal in README.md, never a test).

    python benchmarks/shard_contention.py [--shards 6] [--rounds 1] [--modes alone,plain,dask]

Each mode flies the same ``straight-line-v1`` shards (10^4 paired encounters each, seed 1) with
:func:`losca.evaluation.campaign.compute_shard` on one thread, after a warm-up shard that loads the
kernel, and prints every shard's wall time. The modes alternate within a round: ``alone`` (one
process), ``plain`` (two plain processes side by side), ``dask`` (two Dask workers), and three Dask
variants: ``dask-no-profiler``, ``dask-in-process`` (``worker_class=Worker``: with no nanny to start
them, the two workers run in this process, as threads) and ``dask-quiet`` (:data:`QUIET`). A Dask
campaign on W workers cannot beat W times one worker by more than the ratio of the ``alone`` time to
the time a shard takes beside another.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor

SPEC = "straight-line-v1"
WARM_UP = 200


def timed_shard(spec_json: str, seed: int, index: int, start: int, count: int) -> float:
    from losca.evaluation.campaign import compute_shard

    began = time.perf_counter()
    compute_shard(spec_json, seed, index, start, count, 1)
    return time.perf_counter() - began


def _alone(jobs, warm):
    timed_shard(*warm)
    return [timed_shard(*job) for job in jobs]


def _plain(jobs, warm):
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        list(pool.map(timed_shard, *zip(warm, warm)))
        return list(pool.map(timed_shard, *zip(*jobs)))


QUIET = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "10s",
    "distributed.admin.system-monitor.gil.enabled": False,
    "distributed.worker.memory.monitor-interval": "1s",
}
"""Dask settings that silence a worker's periodic work: its statistical profiler (every 10 ms by
default), the event loop's tick, the system and memory monitors."""


def _dask(jobs, warm, config=None, in_process=False):
    import dask
    import distributed

    workers = {"worker_class": distributed.Worker} if in_process else {}
    with dask.config.set(config or {}), distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, **workers
    ) as cluster:
        with distributed.Client(cluster) as client:
            client.gather([client.submit(timed_shard, *warm, pure=False, workers=[w]) for w in client.scheduler_info()["workers"]])
            return client.gather([client.submit(timed_shard, *job, pure=False) for job in jobs])


MODES = {
    "alone": _alone,
    "plain": _plain,
    "dask": _dask,
    "dask-no-profiler": lambda jobs, warm: _dask(jobs, warm, {"distributed.worker.profile.enabled": False}),
    "dask-in-process": lambda jobs, warm: _dask(jobs, warm, in_process=True),
    "dask-quiet": lambda jobs, warm: _dask(jobs, warm, QUIET),
}


def _modes(text: str) -> list[str]:
    names = text.split(",")
    unknown = [name for name in names if name not in MODES]
    if unknown:
        raise argparse.ArgumentTypeError(f"unknown {unknown}; choose from {', '.join(MODES)}")
    return names


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shards", type=int, default=6)
    parser.add_argument("--rounds", type=int, default=1)
    parser.add_argument("--modes", type=_modes, default="alone,plain,dask", help="comma-separated, flown in this order in every round")
    args = parser.parse_args()
    from losca.evaluation.campaign import plan_campaign
    from losca.evaluation.encounters import load_campaign_spec

    plan = plan_campaign(load_campaign_spec(SPEC), 10_000 * args.shards, 1)
    spec_json = plan.spec.model_dump_json()
    jobs = [(spec_json, 1, index, start, count) for index, start, count in plan.shards]
    warm = (spec_json, 1, 0, 0, WARM_UP)
    rounds = []
    for _ in range(args.rounds):
        found = {}
        for mode in args.modes:
            times = MODES[mode](jobs, warm)
            found[mode] = {"shard_s": [round(t, 2) for t in times], "mean_s": round(sum(times) / len(times), 2)}
        rounds.append(found)
    print(json.dumps(rounds, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
