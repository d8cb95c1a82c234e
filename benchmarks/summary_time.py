"""What a campaign's summary costs once its shards are flown (a benchmark, never a test).

    python benchmarks/summary_time.py SPEC N SEED FOLDER [--repeats 3]

FOLDER holds a finished ``losca campaign SPEC --n N --seed SEED --out FOLDER``. Reads its shards once,
then, best of ``--repeats``: the grouping of every shard's contributions (overall and by bin), the
overall risk estimate (its bootstrap), and the whole summary (`losca.evaluation.campaign.summarise`).
Prints JSON with the times [s] and whether the summary is the one in FOLDER/summary.json.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

from losca.evaluation.campaign import _Accumulator, _bootstrap_rng, plan_campaign, read_shard, shard_path, summarise
from losca.evaluation.encounters import load_campaign_spec
from losca.evaluation.metrics import risk_estimate
from losca.jsonio import dumps


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec")
    parser.add_argument("n", type=int)
    parser.add_argument("seed", type=int)
    parser.add_argument("folder", type=Path)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    plan = plan_campaign(load_campaign_spec(args.spec), args.n, args.seed)
    started = time.perf_counter()
    shards = [read_shard(shard_path(args.folder, index), plan.fingerprint, index, count) for index, _, count in plan.shards]
    if any(columns is None for columns in shards):
        raise SystemExit(f"{args.folder} does not hold every shard of {args.spec} (n {args.n}, seed {args.seed})")
    read_s = time.perf_counter() - started
    grouping_s = estimate_s = summary_s = math.inf
    for _ in range(args.repeats):
        started = time.perf_counter()
        accumulator = _Accumulator(plan)
        for columns in shards:
            accumulator.add(columns)
        grouped = time.perf_counter()
        risk_estimate(accumulator.overall, _bootstrap_rng(plan.seed))
        estimated = time.perf_counter()
        summary = summarise(plan, iter(shards))
        summarised = time.perf_counter()
        grouping_s = min(grouping_s, grouped - started)
        estimate_s = min(estimate_s, estimated - grouped)
        summary_s = min(summary_s, summarised - estimated)
    written = json.loads((args.folder / "summary.json").read_text(encoding="utf-8"))
    print(json.dumps({
        "read_shards_s": round(read_s, 3), "grouping_s": round(grouping_s, 3), "overall_estimate_s": round(estimate_s, 3),
        "summary_s": round(summary_s, 3), "same_as_summary_json": json.loads(dumps(summary)) == written,
    }, indent=1))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
