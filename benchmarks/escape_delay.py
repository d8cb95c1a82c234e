"""What waiting for the drift costs the `escape` law (a design tool, never a test).

    python benchmarks/escape_delay.py [--n 5000] [--seed 2] [--sensor ideal]

Flies, on draws of the design spec ``fast-traffic-design-v1``, a FULL-INFORMATION user law that flies
`escape` with the exact geometry: a fixed delay after the switch-on it reads `escape`'s table
(``losca.laws.escape.TABLE``) with the exact relative bearing and bearing rate, turns as the cell says
and then flies `escape`'s biased tangent on the exact LOS angle, on the side the exact bearing drifts
to; nothing is commanded before the decision. It flies each delay of ``DELAYS``, beside the LOS-only
`escape` as it is (``early`` = turn) and with ``early`` = wait. Prints the comparison table
(docs/laws.md, "escape").
"""

from __future__ import annotations

import argparse
import math

from numba import njit

from losca import Law, Param
from losca.core.geometry import wrap_angle
from losca.core.laws import biased_tangent
from losca.evaluation.compare import compare_laws, compare_markdown
from losca.evaluation.encounters import load_campaign_spec
from losca.flight.laws import FULL_INFO, make_law, register_law
from losca.flight.sensors import sensor_profile
from losca.laws.escape import LAW as ESCAPE
from losca.laws.escape import table_turn
from losca.laws.turn import FULL_RATE

SPEC = "fast-traffic-design-v1"
DELAYS = (0.0, 0.5, 1.0, 2.0)


@njit(cache=True)
def delayed_table(t, psi_r, v_r, turn_rate_max, rel_x, rel_y, obstacle_vx, obstacle_vy, active, params, memory):
    """The table's turn for the exact geometry ``delay`` s after the switch-on, then the biased tangent."""
    delay, k, beta = params
    first, direction, until = memory
    if active == 0.0:
        return 0.0, memory
    if first == -math.inf:
        first = t
    vx, vy = obstacle_vx - v_r * math.cos(psi_r), obstacle_vy - v_r * math.sin(psi_r)
    rate = (rel_x * vy - rel_y * vx) / (rel_x * rel_x + rel_y * rel_y)
    lam = math.atan2(rel_y, rel_x)
    if math.isnan(direction):
        if t - first < delay:
            return 0.0, (first, direction, until)
        direction, duration = table_turn(wrap_angle(lam - psi_r), rate)
        until = t + duration
    if direction == 0.0:
        return 0.0, (first, direction, until)
    if t < until:
        return direction * FULL_RATE, (first, direction, until)
    side = 1.0 if rate >= 0.0 else -1.0
    return biased_tangent(psi_r, lam, k, side, beta), (first, direction, until)


DELAYED_TABLE = Law(
    "escape-table-delayed", delayed_table, FULL_INFO, "escape flown on the exact geometry, its table read `delay` s after the switch-on",
    params={"delay": Param(0.0, 0.0, 60.0, "s", "time from the switch-on to the decision"), "k": ESCAPE.params["k"], "beta": ESCAPE.params["beta"]},
    memory={"first": -math.inf, "direction": math.nan, "until": 0.0},
)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=2)
    parser.add_argument("--sensor", default="ideal")
    args = parser.parse_args()
    register_law(DELAYED_TABLE)
    spec = load_campaign_spec(SPEC)
    laws = [make_law("escape"), make_law("escape", early="wait")] + [make_law(DELAYED_TABLE.name, delay=d) for d in DELAYS]
    results = compare_laws(spec, laws, sensor_profile(args.sensor), args.n, args.seed)
    print(compare_markdown(spec, args.sensor, args.n, args.seed, results))


if __name__ == "__main__":
    main()
