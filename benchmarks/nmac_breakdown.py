"""Where a law's NMACs come from: induced ones against ones it did not resolve, counted and weighted
(an analysis of results, never a test; no design choice is made from it).

    python benchmarks/nmac_breakdown.py SPEC [SPEC ...] [--law escape] [--sensor camera-good] [--n 100000] [--seed 1]

Flies the same draws as ``losca campaign SPEC --n N --seed S`` (both arms), with the law and sensor
given, and prints one JSON line per spec: NMACs without and with avoidance, the induced ones (an NMAC
with avoidance only) and the unresolved ones (an NMAC in both arms), each as [encounters, weighted sum];
the weighted risk ratio and the one counted without weights; what the weighted risk ratio would be
without the induced NMACs; and the median importance weight of the induced NMACs against that of the
unavoided ones (docs/laws.md, "escape").
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from losca.evaluation.encounters import draw_encounters, load_campaign_spec, lower
from losca.flight.engine import run_batch
from losca.flight.laws import parse_law
from losca.flight.sensors import sensor_profile
from losca.seeds import generator


def breakdown(spec_name: str, law: str, sensor: str, n: int, seed: int) -> dict:
    spec = load_campaign_spec(spec_name)
    choice, profile = parse_law(law), sensor_profile(sensor)
    weights, with_, without = [], [], []
    size = spec.shard_size
    for j in range((n + size - 1) // size):
        draws = draw_encounters(spec, generator(seed, j), j * size, min(size, n - j * size))
        weights.append(draws.weight)
        without.append(spec.nmac(run_batch(lower(spec, draws, False))))
        with_.append(spec.nmac(run_batch(lower(spec, draws, True, choice, profile))))
    w, nw, nu = (np.concatenate(parts) for parts in (weights, with_, without))
    induced, unresolved = nw & ~nu, nw & nu

    def both(mask):
        return [int(mask.sum()), round(float(w[mask].sum()), 1)]

    return {
        "spec": spec_name, "law": law, "sensor": sensor, "n": n, "seed": seed,
        "nmac_without": both(nu), "nmac_with": both(nw), "induced": both(induced), "unresolved": both(unresolved),
        "risk_ratio": round(float(w[nw].sum() / w[nu].sum()), 4),
        "risk_ratio_unweighted": round(float(nw.sum() / nu.sum()), 4),
        "risk_ratio_without_induced": round(float(w[unresolved].sum() / w[nu].sum()), 4),
        "median_weight_induced": round(float(np.median(w[induced])), 1) if induced.any() else None,
        "median_weight_unavoided_nmac": round(float(np.median(w[nu])), 1),
    }  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("specs", nargs="+")
    parser.add_argument("--law", default="escape")
    parser.add_argument("--sensor", default="camera-good")
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    for name in args.specs:
        print(json.dumps(breakdown(name, args.law, args.sensor, args.n, args.seed)), flush=True)


if __name__ == "__main__":
    main()
