"""Where a Dask campaign's time goes: each shard's start and end on each worker, and the fixed costs
around them (a benchmark for the Dask goal in README.md, never a test).

    python benchmarks/dask_timeline.py [--workers 2] [--n 100000] [--seed 1] [--in-process]

Starts the :class:`distributed.LocalCluster` that ``losca campaign --dask local`` starts (single-threaded
worker processes; with ``--in-process``, workers in this process, as threads), records its task stream
while :func:`losca.evaluation.campaign.run_campaign` flies ``straight-line-v1`` on it, then writes the
report; as in ``losca campaign``, the cluster is closed before the report is written. Prints JSON: the
seconds from the start to the cluster being up, to the first shard's start, to the last shard's end, to
the campaign's return, to the cluster being closed and to the report; each shard's worker, start and
duration; the CPU seconds of this process and of the workers' processes (with ``--in-process``, this
process's twice).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--in-process", action="store_true", help="workers in this process, as threads (worker_class=Worker)")
    args = parser.parse_args()
    began, epoch = time.perf_counter(), time.time()

    import distributed

    from losca.evaluation.campaign import _dask_client, plan_campaign, run_campaign
    from losca.evaluation.encounters import load_campaign_spec
    from losca.report.campaign_report import write_report

    plan = plan_campaign(load_campaign_spec("straight-line-v1"), args.n, args.seed)
    marks = {}
    with tempfile.TemporaryDirectory() as folder:
        if args.in_process:
            cluster = distributed.LocalCluster(
                n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None, worker_class=distributed.Worker
            )
            client = distributed.Client(cluster)
        else:
            client, cluster = _dask_client("local", args.workers)
        try:
            marks["cluster_up_s"] = time.perf_counter() - began
            with distributed.get_task_stream(client) as stream:
                result = run_campaign(plan, Path(folder) / "campaign", dask=cluster.scheduler_address)
            marks["campaign_returned_s"] = time.perf_counter() - began
            workers_cpu = sum(client.run(lambda: sum(os.times()[:2])).values())
        finally:
            client.close()
            cluster.close()
        marks["cluster_closed_s"] = time.perf_counter() - began
        write_report(result)
        marks["report_written_s"] = time.perf_counter() - began
    shards = []
    for task in stream.data:
        compute = next(part for part in task["startstops"] if part["action"] == "compute")
        shards.append(
            {"worker": task["worker"], "start_s": round(compute["start"] - epoch, 2), "duration_s": round(compute["stop"] - compute["start"], 2)}
        )
    shards.sort(key=lambda shard: shard["start_s"])
    marks["first_shard_start_s"] = shards[0]["start_s"]
    marks["last_shard_end_s"] = max(shard["start_s"] + shard["duration_s"] for shard in shards)
    found = {key: round(value, 2) for key, value in sorted(marks.items(), key=lambda item: item[1])}
    found["this_process_cpu_s"] = round(sum(os.times()[:2]), 2)
    found["workers_cpu_s"] = round(workers_cpu, 2)
    found["shards"] = shards
    print(json.dumps(found, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
