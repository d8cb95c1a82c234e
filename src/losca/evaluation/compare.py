"""``losca compare``: every law flown on the same draws, against the same unavoided arm.

Draws come shard by shard from ``SeedSequence(seed, spawn_key=(j,))`` exactly as in a campaign, so the
paper law's row equals ``losca campaign`` for the same spec, seed and N. Memory is bounded by the shard.
Each law's ``by_obstacle_speed`` rows (risk ratios by obstacle or intruder speed) bootstrap every law from
the same stream, so two laws that fly identically get identical rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..flight.engine import run_batch
from ..flight.laws import LawChoice
from ..flight.sensors import SensorSpec
from ..provenance import platform_line, platform_record
from ..reprs import compact_repr
from ..seeds import BOOTSTRAP_KEY, generator
from .encounters import CampaignSpec, check_draws, draw_encounters, lower
from .metrics import ContributionCounts, add_binned, risk_estimate, weighted_sum

__all__ = ["LawResult", "compare_laws"]


@dataclass
class _Sums:
    counts: ContributionCounts = field(default_factory=ContributionCounts)
    by_speed: list = field(default_factory=list)
    time_in_avoidance: float = 0.0
    max_deviation: float = 0.0
    extra_path: float = 0.0
    weight: float = 0.0


@dataclass(frozen=True)
class LawResult:
    """One law's row of a comparison.

    Parameters
    ----------
    law : str
        The law's label.
    full_info : bool
        Whether it is a full-information baseline.
    summary : dict
        Risk ratio with CI, induced NMACs, mean time in avoidance [s], deviation [m], extra path [m].
    """

    __repr__ = compact_repr

    law: str
    full_info: bool
    summary: dict


def compare_laws(
    spec: CampaignSpec, laws: list[LawChoice], sensor: SensorSpec | None, n: int, seed: int, threads: int | None = None, progress=None
) -> list[LawResult]:
    """Fly every law on the same ``n`` paired encounters of ``spec``, against the same unavoided arm.

    Parameters
    ----------
    spec : CampaignSpec
        The encounters (drawn as ``losca campaign`` draws them).
    laws : list of LawChoice
        The laws.
    sensor : SensorSpec or None
        Overrides the spec's sensor.
    n : int
        Paired encounters.
    seed : int
        Seed of the draws.
    threads : int, optional
        Threads.
    progress : callable, optional
        Called with the encounter-law pairs flown so far (of ``n * len(laws)``).

    Returns
    -------
    list of LawResult
        In the order of ``laws``.
    """
    n = check_draws(spec, sensor, n)
    if not isinstance(laws, (list, tuple)) or not laws or not all(isinstance(law, LawChoice) for law in laws):
        raise ParameterError(f"laws must be a non-empty list of LawChoice (make_law, parse_laws) (got {laws!r})")
    sums = {law.label: _Sums(by_speed=[ContributionCounts() for _ in spec.bins.obstacle_speed[:-1]]) for law in laws}
    if len(sums) != len(laws):
        raise ParameterError("laws names the same law twice (with the same parameters)")
    size = spec.shard_size
    flown = 0
    for j in range((n + size - 1) // size):
        count = min(size, n - j * size)
        rng = generator(seed, j)
        draws = draw_encounters(spec, rng, j * size, count)
        unavoided = run_batch(lower(spec, draws, False), threads)
        for law in laws:
            result = run_batch(lower(spec, draws, True, law, sensor), threads)
            s = sums[law.label]
            w = draws.weight
            flags = (spec.nmac(result), spec.nmac(unavoided), spec.lowc(result), spec.lowc(unavoided))
            s.counts.add(flags[0], flags[1], w, flags[2], flags[3])
            add_binned(s.by_speed, spec.bins.obstacle_speed, draws.obstacle_speed, w, flags)
            s.time_in_avoidance += weighted_sum(w, result.time_in_avoidance)
            s.max_deviation += weighted_sum(w, result.max_deviation)
            s.extra_path += weighted_sum(w, result.extra_path_length)
            s.weight += float(w.sum())
            flown += count
            if progress:
                progress(flown)
    out = []
    for k, law in enumerate(laws):
        s = sums[law.label]
        risk = risk_estimate(s.counts, generator(seed, BOOTSTRAP_KEY, 3, k))
        summary = {
            **risk.to_dict(),
            "full_info": law.law.full_info,
            "params": law.params,
            "time_in_avoidance_mean": s.time_in_avoidance / s.weight,
            "max_deviation_mean": s.max_deviation / s.weight,
            "extra_path_length_mean": s.extra_path / s.weight,
            "by_obstacle_speed": [
                {"low": lo, "high": hi, **risk_estimate(group, generator(seed, BOOTSTRAP_KEY, 4, b)).to_dict()}
                for b, (group, lo, hi) in enumerate(zip(s.by_speed, spec.bins.obstacle_speed, spec.bins.obstacle_speed[1:]))
            ],
        }
        out.append(LawResult(law.label, law.law.full_info, summary))
    return out


def compare_markdown(spec: CampaignSpec, sensor_name: str, n: int, seed: int, results: list[LawResult]) -> str:
    def f(v, digits=4):
        return "n/a" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.{digits}g}"

    well_clear = spec.from_model
    lowc_head = " LoWC risk ratio | 95% CI | induced LoWCs |" if well_clear else ""
    lines = [
        f"# {spec.id}, sensor {sensor_name}, {n} paired encounters, seed {seed}",
        "",
        f"| law | kind | risk ratio | 95% CI | induced NMACs |{lowc_head} mean time in avoidance [s] | mean max deviation [m] | mean extra path [m] |",
        "|---|---|---|---|---|" + ("---|---|---|" if well_clear else "") + "---|---|---|",
    ]
    for r in results:
        s = r.summary
        lowc = f" {f(s['lowc_risk_ratio'])} | [{f(s['lowc_risk_ratio_ci'][0])}, {f(s['lowc_risk_ratio_ci'][1])}] | {f(s['induced_lowc'])} |" if well_clear else ""
        lines.append(
            f"| {r.law} | {'full-info' if r.full_info else 'LOS-only'} | {f(s['risk_ratio'])} | [{f(s['risk_ratio_ci'][0])}, {f(s['risk_ratio_ci'][1])}] "
            f"| {f(s['induced_nmac'])} |{lowc} {f(s['time_in_avoidance_mean'])} | {f(s['max_deviation_mean'])} | {f(s['extra_path_length_mean'])} |"
        )
    if results and well_clear:
        ess = results[0].summary["effective_sample_size"]
        lines += [
            "",
            f"Importance-weighted encounters: effective sample size {ess:.0f} of {n}. Induced counts are weighted sums, "
            "risk ratios ratios of weighted sums, and the means (time, deviation, extra path) weighted means.",
        ]
    lines += ["", f"Flown on: {platform_line(platform_record())}."]
    return "\n".join(lines)
