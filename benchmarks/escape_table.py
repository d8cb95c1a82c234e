"""Derive the decision table of the `escape` law from the design specs (a design tool, never a test).

    python benchmarks/escape_table.py [--n 5000] [--seed 1] [--evaluate 2]

On every design spec named in ``SPECS`` it draws N encounters (the draws of ``losca campaign``), flies
the hindsight bound's family of full-rate turns (``losca.evaluation.hindsight``) begun at the switch-on,
and reads the geometry the law would see there: the relative bearing of the intruder and the sign and
size of its bearing rate (exact, from the straight tracks up to the switch-on). Mirrored so that the
bearing drifts counter-clockwise, every cell (relative bearing in 30 deg bins, drift rate below or
above ``SPLIT``) takes the choice (straight, or a turn to one side for one of the durations) that
clears the largest share of each spec's unavoided NMACs, summed over the specs. It prints the table
as `losca.laws.escape.TABLE` holds it.
"""

from __future__ import annotations

import argparse

import numpy as np

from losca.core.engine import STATE
from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
from losca.evaluation.hindsight import DURATIONS, fly_family
from losca.flight.engine import run_batch
from losca.laws.escape import BINS, table_cell
from losca.seeds import generator

SPECS = ("fast-traffic-design-v1", "straight-line-v1")


def features(spec, draws, batch, switch_on):
    """Relative bearing [rad] and bearing rate [rad/s] at the switch-on, from the straight tracks."""
    x0, s = batch.x0, STATE
    v_r = float(spec.uav.speed)
    t = np.where(np.isfinite(switch_on), switch_on, 0.0)
    xr = x0[:, s.x_r] + v_r * t * np.cos(x0[:, s.psi_r])
    yr = x0[:, s.y_r] + v_r * t * np.sin(x0[:, s.psi_r])
    vo = draws.obstacle_speed
    xo = x0[:, s.x_o] + vo * t * np.cos(x0[:, s.psi_o])
    yo = x0[:, s.y_o] + vo * t * np.sin(x0[:, s.psi_o])
    rx, ry = xo - xr, yo - yr
    vx = vo * np.cos(x0[:, s.psi_o]) - v_r * np.cos(x0[:, s.psi_r])
    vy = vo * np.sin(x0[:, s.psi_o]) - v_r * np.sin(x0[:, s.psi_r])
    relative = np.angle(np.exp(1j * (np.arctan2(ry, rx) - x0[:, s.psi_r])))
    return relative, (rx * vy - ry * vx) / (rx * rx + ry * ry)


def outcomes(spec_id: str, n: int, seed: int):
    """Each encounter's cell, whether each choice (straight, then turns relative to the drift) clears it,
    and its unavoided NMAC flag."""
    spec = load_campaign_spec(spec_id)
    draws = draw_encounters(spec, generator(seed, 0), 0, n)
    nmac = spec.nmac(run_batch(lower(spec, draws, False)))
    safe, switch_on = [~nmac], None
    for _, result in fly_family(spec, draws):
        safe.append(~spec.nmac(result))
        switch_on = result.first_detection
    relative, rate = features(spec, draws, lower(spec, draws, False), switch_on)
    drift = np.where(rate >= 0.0, 1.0, -1.0)
    k = len(DURATIONS)
    choices = [safe[0]] + [np.where(drift > 0, safe[1 + j], safe[1 + k + j]) for j in range(k)]
    choices += [np.where(drift > 0, safe[1 + k + j], safe[1 + j]) for j in range(k)]
    cell = np.array([table_cell(a, b) for a, b in zip(relative, rate)])
    return cell, np.array(choices), nmac


def scores(spec_id: str, n: int, seed: int) -> np.ndarray:
    """Share of the spec's unavoided NMACs each choice clears, per cell: (cells, 1 + 2 x durations)."""
    cell, choices, nmac = outcomes(spec_id, n, seed)
    out = np.array([[float(ok[cell == c].sum()) for ok in choices] for c in range(2 * BINS)])
    return out / max(int(nmac.sum()), 1)


OPTIONS = [(0.0, 0.0)] + [(1.0, d) for d in DURATIONS] + [(-1.0, d) for d in DURATIONS]
"""The choices, in the order of :func:`outcomes`: (turn direction relative to the drift, duration [s])."""


def table(n: int, seed: int) -> list[tuple[float, float]]:
    """(turn direction relative to the drift: +1, -1 or 0 for straight; duration [s]) per cell."""
    total = sum(scores(spec_id, n, seed) for spec_id in SPECS)
    return [OPTIONS[int(np.argmax(row))] for row in total]


def evaluate(chosen: list[tuple[float, float]], n: int, seed: int) -> dict[str, float]:
    """Risk ratio per design spec if every encounter flew its cell's choice from the switch-on, with the
    exact geometry there (what the table promises before the law has to estimate the drift)."""
    out = {}
    for spec_id in SPECS:
        cell, choices, nmac = outcomes(spec_id, n, seed)
        picked = np.array([OPTIONS.index((float(d), float(t))) for d, t in chosen])[cell]
        out[spec_id] = float((~choices[picked, np.arange(len(cell))]).sum() / max(int(nmac.sum()), 1))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--evaluate", type=int, metavar="SEED", help="also apply the table to the draws of this seed")
    args = parser.parse_args()
    chosen = table(args.n, args.seed)
    print("TABLE = (")
    for c, (direction, duration) in enumerate(chosen):
        low = -180 + (c // 2) * 360 // BINS
        print(f"    ({direction:+.0f}.0, {duration:g}),  # relative bearing [{low}, {low + 360 // BINS}) deg, drift {'fast' if c % 2 else 'slow'}")
    print(")")
    if args.evaluate is not None:
        for spec_id, ratio in evaluate(chosen, args.n, args.evaluate).items():
            print(f"# seed {args.evaluate}, {spec_id}: risk ratio {ratio:.4f} with the exact geometry at the switch-on")


if __name__ == "__main__":
    main()
