"""What a cold start compiles, for docs/performance.md (a benchmark, never a test).

    python benchmarks/cold_compile.py [--top 12]

Flies ``paper-scenario-1-v1`` once (what ``losca run`` and ``losca reproduce`` fly first) in a fresh
interpreter with an empty numba cache, and lists numba's compile events: the wall time of the first run,
the number of functions compiled, and the largest exclusive compile times (a function's own, less its
callees').
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, time
from numba.core import event

events, stack = [], []


class Timer(event.Listener):
    def on_start(self, ev):
        stack.append([time.perf_counter(), 0.0])

    def on_end(self, ev):
        start, inner = stack.pop()
        total = time.perf_counter() - start
        if stack:
            stack[-1][1] += total
        function = ev.data["dispatcher"].py_func
        events.append((total - inner, f"{function.__module__}.{function.__qualname__}", str(ev.data["args"])[:60]))


event.register("numba:compile", Timer())
start = time.perf_counter()
from losca.flight.sim import simulate
from losca.scenarios import load_scenario

simulate(load_scenario("paper-scenario-1-v1"), obstacle_speed=18.0)
print(json.dumps({"first_run_s": time.perf_counter() - start, "events": sorted(events, reverse=True)}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--top", type=int, default=12)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, check=True).stdout
    result = json.loads(out)
    events = result["events"]
    print(f"first run {result['first_run_s']:.2f} s; {len(events)} compilations, {sum(e[0] for e in events):.2f} s exclusive in all")
    for own, name, signature in events[: args.top]:
        print(f"{own:6.2f} s  {name}  {signature}")


if __name__ == "__main__":
    main()
