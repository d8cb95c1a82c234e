"""Where the batch engine's time goes, for docs/performance.md (a benchmark, never a test).

    python benchmarks/profile_kernel.py [--n 2000] [--kernel specialised|shared]

1. Per step, stepping (no coasting, no early stop), 1 core, best of three, on the same ``straight-line-v1``
   encounters: the floor loop, the engine with the ``none`` law (sensor, switch, arcs, chord), with the paper
   law (ideal sensor), with ``camera-good``, and with ``sided``.
2. A campaign's two arms as campaigns fly them (coasting and the early stop on): time, holds integrated one by
   one and control steps covered per encounter.

Everything is flown through the kernel ``--kernel`` names: specialised to each law (default) or shared by every law.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

from losca.bench import _stepping, floor_inputs, floor_loop
from losca.core.engine import SUMMARY
from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
from losca.flight.engine import fly, run_batch
from losca.flight.laws import make_law
from losca.flight.sensors import sensor_profile
from losca.seeds import generator

REPEATS = 3


def _best(fn):
    best, value = float("inf"), None
    for _ in range(REPEATS):
        start = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - start)
    return value, best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=2000)
    parser.add_argument("--kernel", choices=("specialised", "shared"), default="specialised", help="the engine's compiled kernel (losca.flight.engine.fly)")
    args = parser.parse_args()
    spec = load_campaign_spec("straight-line-v1")
    draws = draw_encounters(spec, generator(0, 0), 0, args.n)
    avoided, unavoided = lower(spec, draws, True), lower(spec, draws, False)
    variants = {
        "engine, none law": _stepping(unavoided),
        "engine, paper law, ideal": _stepping(avoided),
        "engine, paper law, camera-good": _stepping(lower(spec, draws, True, sensor=sensor_profile("camera-good"))),
        "engine, sided law, camera-good": _stepping(lower(spec, draws, True, make_law("sided"), sensor_profile("camera-good"))),
    }
    figures = {}
    floor_args = floor_inputs(variants["engine, paper law, ideal"])
    floor_loop(*floor_inputs(replace(avoided.rows(slice(0, 2)), n_steps=50)))
    steps, elapsed = _best(lambda: floor_loop(*floor_args))
    figures["floor loop"] = {"ns_per_step": 1e9 * elapsed / steps}
    for name, batch in variants.items():
        run_batch(replace(batch.rows(slice(0, 2)), n_steps=50), 1, args.kernel)
        result, elapsed = _best(lambda batch=batch: run_batch(batch, 1, args.kernel))
        figures[name] = {"ns_per_step": 1e9 * elapsed / result.steps.sum()}
    for arm, batch in (("campaign arm with avoidance", avoided), ("campaign arm without", unavoided)):
        flown, elapsed = _best(lambda batch=batch: fly(batch, 1, kernel=args.kernel))
        holds = flown.summaries[:, SUMMARY.holds]
        figures[arm] = {
            "s_per_1e6_encounters_1core": 1e6 * elapsed / args.n,
            "steps_per_encounter": float(flown.summaries[:, SUMMARY.steps].mean()),
            "holds_per_encounter": float(holds.mean()),
            "ns_per_hold": 1e9 * elapsed / holds.sum(),
        }
    print(json.dumps(figures, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
