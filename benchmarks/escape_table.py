"""Derive the decision table of the `escape` law from the design specs (a design tool, never a test).

    python benchmarks/escape_table.py [--n 5000] [--seed 1] [--in-loop 10000] [--evaluate 2]

First, with the hindsight bound's turns: on every design spec named in ``SPECS`` it draws N encounters
(the draws of ``losca campaign``), flies the hindsight bound's family of full-rate turns
(``losca.evaluation.hindsight``) begun at the switch-on, and reads the geometry the law would see
there: the relative bearing of the intruder and the sign and size of its bearing rate (exact, from the
straight tracks up to the switch-on). Mirrored so that the bearing drifts counter-clockwise, every cell
(relative bearing in 30 deg bins, drift rate below or above ``SPLIT``) takes the choice (straight, or a
turn to one side for one of the durations) that clears the largest share of each spec's unavoided
NMACs, summed over the specs.

Then, with ``--in-loop M``, with the law in the loop: on M draws of each design spec, with each sensor
of ``SENSORS``, `escape` itself is flown once per choice, that choice in every cell, its early turns
those of the table so far. Each encounter is decided in one cell, found by replaying the law on its
recorded inputs (checked against the flown commands), so its outcome under a table is its outcome
under its own cell's choice. Every cell then takes the choice with the fewest NMACs (induced ones
included), as a share of each spec's unavoided NMACs summed over specs and sensors; the early turns
follow the new table, and the rounds repeat until they stop changing, at most three times (each round's
shares go to stderr).

It prints the table as `losca.laws.escape.TABLE` holds it.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from numba import njit

from losca import Law, Param
from losca.core.engine import RECORD, STATE, SUMMARY
from losca.core.switching import SWITCH
from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
from losca.evaluation.hindsight import DURATIONS, fly_family
from losca.flight.engine import fly, run_batch
from losca.flight.laws import make_law, register_law
from losca.flight.sensors import sensor_profile
from losca.laws.escape import BINS, committed_turns, filtered_relative, fly_table, table_cell
from losca.laws.escape import LAW as ESCAPE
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


# --- With the law in the loop -------------------------------------------------------------------------

SENSORS = ("ideal", "camera-good")
"""The sensors the in-loop table is chosen on (the risk-ratio goal holds for both)."""


@njit(cache=True)
def one_turn(t, psi_r, v_r, bearing, stamp, valid, active, params, memory):
    """`escape` with its early turns given (params c0 to c11) and one turn (direction relative to the
    drift, duration) in every cell of its table."""
    k, beta, sigma, walk, confidence, wait, early, direction, duration = params[:9]
    committed = np.array(params[9:])
    directions, durations = np.full(2 * BINS, direction), np.full(2 * BINS, duration)
    return fly_table(committed, directions, durations, t, psi_r, v_r, bearing, stamp, valid, active, (k, beta, sigma, walk, confidence, wait, early), memory)


ONE_TURN = Law(
    "escape-one-turn", one_turn, description="escape with one turn in every cell of its table (a design tool)",
    params={**ESCAPE.params,
            "direction": Param(0.0, -1.0, 1.0, "", "the turn's direction relative to the drift (0: none)"),
            "duration": Param(0.0, 0.0, 1e4, "s", "the turn's duration"),
            **{f"c{i}": Param(0.0, -1.0, 1.0, "", f"the early turn in relative-bearing cell {i}") for i in range(BINS)}},
    memory=ESCAPE.memory,
)  # fmt: skip


@njit(cache=True)
def decision_cell(record, steps, coast_time, committed, params, memory):
    """Replay `escape` (its early turns ``committed``) on one recorded run: the table cell of its
    decision (-1: none), and the largest difference between the replayed and the recorded command."""
    r = RECORD
    worst = 0.0
    table = np.zeros(2 * BINS)  # read only at the decision, where the replay stops
    for j in range(steps + 1):
        t, psi_r = record[j, r.t], record[j, r.psi_r]
        stamp = record[j, r.bearing_stamp]
        valid = 1.0 if t - stamp <= coast_time else 0.0
        active = record[j, r.switch]
        omega, after = fly_table(committed, table, table, t, psi_r, record[j, r.v_r], record[j, r.bearing], stamp, valid, active, params, memory)
        if active != 0.0:
            worst = max(worst, abs(omega - record[j, r.omega_ca]))
        if after[2] == 1.0 and memory[2] == 0.0:
            lam, rate, last = after[4], after[5], after[9]
            return table_cell(filtered_relative(t, psi_r, lam, rate, last), rate), worst
        memory = after
    return -1, worst


def decision_cells(batch, committed, chunk: int = 200) -> np.ndarray:
    """Each encounter's decision cell under `escape` with the early turns ``committed`` (recorded in
    chunks, replayed by :func:`decision_cell`); raises if a replayed command differs from the flown one."""
    law = make_law(ONE_TURN.name, **{f"c{i}": float(c) for i, c in enumerate(committed)})
    batch = batch.with_law(law)
    params = tuple(float(p) for p in make_law("escape").row())
    memory = tuple(float(m) for m in ESCAPE.memory.values())
    cells = np.empty(len(batch), dtype=np.int64)
    for start in range(0, len(batch), chunk):
        flown = fly(batch.rows(slice(start, start + chunk)), record=True)
        for i in range(flown.summaries.shape[0]):
            steps = int(flown.summaries[i, SUMMARY.steps])
            coast = float(batch.switch[start + i, SWITCH.coast_time])
            cells[start + i], worst = decision_cell(flown.records[i], steps, coast, np.asarray(committed, dtype=np.float64), params, memory)
            if worst != 0.0:
                raise RuntimeError(f"the replay of encounter {start + i} commands {worst:g} rad/s off the flown run")
    return cells


def in_loop_outcomes(spec_id: str, sensor: str, n: int, seed: int, committed):
    """(decision cell, NMAC under each option of OPTIONS, weight, unavoided NMAC) for N draws of a design spec."""
    spec = load_campaign_spec(spec_id)
    draws = draw_encounters(spec, generator(seed, 0), 0, n)
    unavoided = spec.nmac(run_batch(lower(spec, draws, False)))
    batch = lower(spec, draws, True, make_law("escape"), sensor_profile(sensor))
    cells = decision_cells(batch, committed)
    extra = {f"c{i}": float(c) for i, c in enumerate(committed)}
    nmac = np.array([spec.nmac(run_batch(batch.with_law(make_law(ONE_TURN.name, direction=d, duration=t, **extra)))) for d, t in OPTIONS])
    return cells, nmac, draws.weight, unavoided


def committed_of(chosen) -> np.ndarray:
    """The early turns (as :data:`losca.laws.escape.COMMITTED`) of a table."""
    return committed_turns(np.array([d for d, _ in chosen]))


def in_loop_table(n: int, seed: int, start, rounds: int = 3):
    """Re-choose every cell of the table ``start`` with `escape` in the loop: per cell, the option with the
    fewest NMACs (as a share of each spec's unavoided ones, summed over SPECS and SENSORS); the early
    turns follow the table, and the rounds repeat until they stop changing."""
    chosen = list(start)
    for round_ in range(1, rounds + 1):
        committed = committed_of(chosen)
        total = np.zeros((2 * BINS, len(OPTIONS)))
        for spec_id in SPECS:
            for sensor in SENSORS:
                cells, nmac, weight, unavoided = in_loop_outcomes(spec_id, sensor, n, seed, committed)
                share = nmac * weight / max(float(weight[unavoided].sum()), 1e-300)
                for c in range(2 * BINS):
                    total[c] += share[:, cells == c].sum(axis=1)
        seen = total.max(axis=1) > 0.0
        before, chosen = chosen, [OPTIONS[int(np.argmin(row))] if seen[c] else chosen[c] for c, row in enumerate(total)]
        changed = sum(a != b for a, b in zip(before, chosen))
        print(f"# round {round_}: early turns {committed.astype(int).tolist()}, {changed} cells changed, summed NMAC share"
              f" {total[np.arange(2 * BINS), [OPTIONS.index(c) for c in before]].sum():.4f} -> {total.min(axis=1).sum():.4f}", file=sys.stderr)
        if np.array_equal(committed_of(chosen), committed):
            break
    return chosen


def evaluate_in_loop(chosen, n: int, seed: int) -> dict[tuple[str, str], float]:
    """Risk ratio of `escape` with the table ``chosen`` per design spec and sensor, on N draws of ``seed``
    (from the per-option runs: an encounter's outcome depends only on its own cell's turn)."""
    out = {}
    picked = np.array([OPTIONS.index((float(d), float(t))) for d, t in chosen])
    for spec_id in SPECS:
        for sensor in SENSORS:
            cells, nmac, weight, unavoided = in_loop_outcomes(spec_id, sensor, n, seed, committed_of(chosen))
            flown = nmac[np.where(cells >= 0, picked[cells], 0), np.arange(len(cells))]
            out[spec_id, sensor] = float((weight * flown).sum() / max(float(weight[unavoided].sum()), 1e-300))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--evaluate", type=int, metavar="SEED", help="also apply the table to the draws of this seed")
    parser.add_argument("--in-loop", type=int, metavar="M", help="then re-choose every cell with the law in the loop, on M draws per spec and sensor")
    args = parser.parse_args()
    start = chosen = table(args.n, args.seed)
    if args.in_loop:
        register_law(ONE_TURN)
        chosen = in_loop_table(args.in_loop, args.seed, start)
    print("TABLE = (")
    for c, (direction, duration) in enumerate(chosen):
        low = -180 + (c // 2) * 360 // BINS
        print(f"    ({direction:+.0f}.0, {duration:g}),  # relative bearing [{low}, {low + 360 // BINS}) deg, drift {'fast' if c % 2 else 'slow'}")
    print(")")
    if args.evaluate is not None and args.in_loop:
        for name, table_ in (("the hindsight table", start), ("this table", chosen)):
            for (spec_id, sensor), ratio in evaluate_in_loop(table_, args.in_loop, args.evaluate).items():
                print(f"# seed {args.evaluate}, {spec_id}, {sensor}: risk ratio {ratio:.4f} of escape with {name}")
    elif args.evaluate is not None:
        for spec_id, ratio in evaluate(chosen, args.n, args.evaluate).items():
            print(f"# seed {args.evaluate}, {spec_id}: risk ratio {ratio:.4f} with the exact geometry at the switch-on")


if __name__ == "__main__":
    main()
