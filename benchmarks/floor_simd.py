"""How far would SIMD over encounters take the floor? The floor's step over structure-of-arrays lanes, in a
loop the compiler vectorises (a benchmark for docs/performance.md, never a test).

    python benchmarks/floor_simd.py [--n 400] [--lanes 8,64,400]

The floor (:func:`losca.bench.floor_step`: the paper law on the exact bearing, one exact arc, a straight
obstacle, the chord minimum) flies the same ``straight-line-v1`` encounters (stepping, 1 core, best of
three) in four ways, each with every encounter turning from its first step (the acquire range made
infinite, so that each step is an avoided hold, as in a campaign's avoided arm) and once more as
``losca bench`` flies it (straight until the acquire range):

1. one encounter at a time (:func:`losca.bench.floor_loop`);
2. lanes, libm atan2: each hold a loop over a block of encounters held as arrays (structure of arrays),
   branch-free (the angle wrap by selects, :func:`wrap_select`, the same bits as the floor's), so that
   LLVM vectorises it (AVX2, four encounters at once) but for libm's ``atan2``, which it calls once per
   encounter. The exact arc's series and the chord's division and square root are IEEE operations: the
   same bits in a vector register;
3. lanes, polynomial atan2: the same loop with an ``atan2`` of our own (Cephes' rational form after
   reducing the argument to [0, 1]), vectorised too; not libm's bits, so the minimum distances differ in
   their last bits;
4. the same compiled with ``fastmath`` (reassociation and reciprocals: other bits again).

Prints JSON: ns per encounter-step for each, whether the hold's loop was vectorised (its assembly holds
``ymm`` divisions), and each variant's minimum distances against the floor's (largest difference, and
how many are the same to the bit); the polynomial ``atan2``'s error against libm's and
:func:`wrap_select` against ``wrap_angle`` on 10^6 random arguments.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
from numba import njit
from profile_kernel import _best  # this folder's benchmark: best of three

from losca.bench import SPEC, _stepping, floor_inputs, floor_loop
from losca.core.geometry import HALF_PI, TWO_PI, wrap_angle
from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
from losca.seeds import generator

MOREBITS = 6.123233995736765886130e-17
"""pi / 2 minus its double: Cephes adds it back after the reduction."""
P = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1, -1.228866684490136173410e2, -6.485021904942025371773e1)
Q = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2, 4.853903996359136964868e2, 1.945506571482613964425e2)
"""Cephes' atan: atan(u) = u + u z P(z) / Q(z), z = u^2, for |u| <= 0.66 (Q monic, highest power first)."""


@njit(inline="always", error_model="numpy")
def atan2_poly(y, x):
    """atan2 without branches the vectoriser cannot take: |y| and |x| ordered so that the argument lies in
    [0, 1], Cephes' reduction by pi/4 above 0.66, its rational approximation, then the octant restored."""
    ax, ay = abs(x), abs(y)
    swap = ay > ax
    num, den = (ax, ay) if swap else (ay, ax)
    t = num / den if den > 0.0 else 0.0
    big = t > 0.66
    u = (t - 1.0) / (t + 1.0) if big else t
    z = u * u
    p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4]
    q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4]
    r = u * (z * p / q) + u
    r = (0.25 * math.pi + (r + 0.5 * MOREBITS)) if big else r
    r = (HALF_PI - r) + MOREBITS if swap else r
    r = math.pi - r if x < 0.0 else r
    return -r if y < 0.0 else r


@njit(inline="always")
def wrap_select(a):
    """:func:`losca.core.geometry.wrap_angle` for |a| < 3 pi by selects instead of branches and fmod, to the
    bit: there fmod(a + pi, 2 pi) is (a + pi) - 2 pi where a + pi >= 2 pi, exact by Sterbenz's lemma."""
    w = a + math.pi
    w = w - TWO_PI if w >= TWO_PI else w
    w = w + TWO_PI if w <= 0.0 else w
    w = w - math.pi
    w = w if w > -math.pi else math.pi
    return a if -math.pi < a <= math.pi else w


def make_lanes(polynomial: bool, fastmath: bool):
    """A lane loop: each hold, every encounter of a block of ``lanes`` in turn, its state in arrays."""
    bearing = atan2_poly if polynomial else math.atan2

    @njit(error_model="numpy", fastmath=fastmath)
    def hold(xr, yr, psi, c, s, xo, yo, ax, ay, best, on, v_r, vox, voy, limit, k, turn_rate_max, dt):
        for j in range(xr.shape[0]):
            a_x, a_y = ax[j], ay[j]
            on_j = 1.0 if (on[j] != 0.0 or a_x * a_x + a_y * a_y <= limit[j]) else 0.0
            eta = wrap_select(psi[j] - bearing(a_y, a_x) + HALF_PI)
            omega = min(max(-k * eta, -turn_rate_max), turn_rate_max) * on_j
            h = 0.5 * omega * dt
            h2 = h * h
            sinc = 1.0 - h2 / 6.0 * (1.0 - h2 / 20.0 * (1.0 - h2 / 42.0 * (1.0 - h2 / 72.0 * (1.0 - h2 / 110.0))))
            cos_h = 1.0 - h2 / 2.0 * (1.0 - h2 / 12.0 * (1.0 - h2 / 30.0 * (1.0 - h2 / 56.0 * (1.0 - h2 / 90.0))))
            sin_h = h * sinc
            c_j, s_j = c[j], s[j]
            chord = v_r[j] * dt * sinc
            x_r = xr[j] + chord * (c_j * cos_h - s_j * sin_h)
            y_r = yr[j] + chord * (s_j * cos_h + c_j * sin_h)
            cos_2h, sin_2h = 1.0 - 2.0 * sin_h * sin_h, 2.0 * sin_h * cos_h
            c[j], s[j] = c_j * cos_2h - s_j * sin_2h, s_j * cos_2h + c_j * sin_2h
            psi[j] = wrap_select(psi[j] + omega * dt)
            x_o, y_o = xo[j] + vox[j] * dt, yo[j] + voy[j] * dt
            bx, by = x_o - x_r, y_o - y_r
            ex, ey = bx - a_x, by - a_y
            ee = ex * ex + ey * ey
            frac = min(1.0, max(0.0, -(a_x * ex + a_y * ey) / ee)) if ee > 0.0 else 0.0
            cx, cy = a_x + frac * ex, a_y + frac * ey
            best[j] = min(best[j], math.sqrt(cx * cx + cy * cy))
            xr[j], yr[j], xo[j], yo[j], ax[j], ay[j], on[j] = x_r, y_r, x_o, y_o, bx, by, on_j

    @njit(error_model="numpy", fastmath=fastmath)
    def fly(x0, v_r, v_o, k, turn_rate_max, acquire_range, dt, n_steps, min_distance, lanes):
        steps = 0
        for first in range(0, x0.shape[0], lanes):
            rows = slice(first, min(first + lanes, x0.shape[0]))
            xr, yr, psi = x0[rows, 0].copy(), x0[rows, 1].copy(), x0[rows, 2].copy()
            xo, yo, heading_o = x0[rows, 3].copy(), x0[rows, 4].copy(), x0[rows, 5]
            c, s = np.cos(psi), np.sin(psi)
            ax, ay = xo - xr, yo - yr
            best = np.sqrt(ax * ax + ay * ay)
            on = np.zeros(xr.shape[0])
            vox, voy = v_o[rows] * np.cos(heading_o), v_o[rows] * np.sin(heading_o)
            limit = acquire_range[rows] * acquire_range[rows]
            speed = v_r[rows].copy()
            for _ in range(n_steps):
                hold(xr, yr, psi, c, s, xo, yo, ax, ay, best, on, speed, vox, voy, limit, k, turn_rate_max, dt)
            min_distance[rows] = best
            steps += n_steps * xr.shape[0]
        return steps

    return hold, fly


@njit
def _wrap_mismatches(a):
    count = 0
    for i in range(a.shape[0]):
        count += wrap_select(a[i]) != wrap_angle(a[i])
    return count


@njit
def _atan2_ulps(y, x):
    worst, total = 0.0, 0.0
    for i in range(y.shape[0]):
        exact = math.atan2(y[i], x[i])
        ulps = abs(atan2_poly(y[i], x[i]) - exact) / (np.spacing(abs(exact)) if exact != 0.0 else 5e-324)
        worst = max(worst, ulps)
        total += ulps
    return worst, total / y.shape[0]


def _vectorised(hold) -> bool:
    assembly = next(iter(hold.inspect_asm().values()))
    return "vdivpd\t%ymm" in assembly or "vdivpd %ymm" in assembly


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=400, help="encounters")
    parser.add_argument("--lanes", default="8,64,400", help="encounters per block, comma-separated")
    args = parser.parse_args()
    spec = load_campaign_spec(SPEC)
    batch = _stepping(lower(spec, draw_encounters(spec, generator(0, 0), 0, args.n), avoidance=True))
    variants = {
        "lanes, libm atan2": make_lanes(False, False),
        "lanes, polynomial atan2": make_lanes(True, False),
        "lanes, polynomial atan2, fastmath": make_lanes(True, True),
    }
    rng = np.random.default_rng(1)
    y, x = rng.normal(size=1_000_000) * 1e3, rng.normal(size=1_000_000) * 1e3
    worst, mean = _atan2_ulps(y, x)
    result = {
        "encounters": args.n,
        "atan2_poly_ulps_against_libm": {"max": worst, "mean": mean},
        "wrap_select_mismatches_in_1e6": int(_wrap_mismatches(rng.uniform(-3.0 * math.pi, 3.0 * math.pi, 1_000_000))),
    }
    for regime, every_step_turns in (("every step an avoided hold", True), ("as losca bench flies it", False)):
        floor_args = list(floor_inputs(batch))
        if every_step_turns:
            floor_args[5] = np.full_like(floor_args[5], np.inf)
        floor_loop(*floor_inputs(batch.rows(slice(0, 2))))
        steps, elapsed = _best(lambda: floor_loop(*floor_args))
        reference = floor_args[-1].copy()
        rows = {"one encounter at a time (the floor)": round(elapsed / steps * 1e9, 1)}
        for name, (hold, fly) in variants.items():
            for lanes in (int(part) for part in args.lanes.split(",")):
                out = np.empty(args.n)
                fly(*floor_args[:-1], out, lanes)
                steps, elapsed = _best(lambda: fly(*floor_args[:-1], out, lanes))
                rows[f"{name}, {lanes} per block"] = {
                    "ns": round(elapsed / steps * 1e9, 1),
                    "min_distance_max_difference_m": float(np.max(np.abs(out - reference))),
                    "min_distances_same_bits": int(np.sum(out == reference)),
                }
            rows[f"{name}: vectorised"] = _vectorised(hold)
        result[regime] = rows
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
