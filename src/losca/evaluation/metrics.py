"""Safety metrics of paired encounters: NMAC probabilities, risk ratio, induced NMACs, bootstrap CIs.

Every estimate is a weighted sum, so importance-sampled campaigns need no other code: with weights
w_i (likelihood ratios, 1 for plain Monte Carlo) over N encounters,

    P(NMAC | avoidance) = sum_i w_i nmac_with_i / N,      P(NMAC | none) = sum_i w_i nmac_without_i / N,
    RR = sum_i w_i nmac_with_i / sum_i w_i nmac_without_i,  induced = sum_i w_i nmac_with_i (1 - nmac_without_i).

The confidence intervals are percentile intervals of the nonparametric (paired) bootstrap. Encounters with
the same contribution (w nmac_with, w nmac_without) are exchangeable, so resampling N encounters is exactly
a multinomial draw over the distinct contributions: exact, and with unit weights only four groups.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ContributionCounts", "RiskEstimate", "risk_estimate"]

CONFIDENCE = 0.95
N_BOOTSTRAP = 2000


@dataclass
class ContributionCounts:
    """Counts of distinct (w nmac_with, w nmac_without) pairs: all a risk estimate needs, in O(groups) memory."""

    counts: Counter = field(default_factory=Counter)

    def add(self, nmac_with: np.ndarray, nmac_without: np.ndarray, weights: np.ndarray) -> None:
        a = weights * nmac_with.astype(float)
        b = weights * nmac_without.astype(float)
        pairs, counts = np.unique(np.column_stack([a, b]), axis=0, return_counts=True)
        for (x, y), c in zip(pairs, counts):
            self.counts[(float(x), float(y))] += int(c)

    @property
    def n(self) -> int:
        return sum(self.counts.values())


@dataclass(frozen=True)
class RiskEstimate:
    """Point estimates and (lo, hi) bootstrap intervals. NaN where undefined (no NMAC without avoidance)."""

    encounters: int
    nmac_with: float
    nmac_without: float
    induced_nmac: float
    p_nmac_with: float
    p_nmac_without: float
    risk_ratio: float
    risk_ratio_ci: tuple[float, float]
    p_nmac_with_ci: tuple[float, float]
    p_nmac_without_ci: tuple[float, float]
    induced_nmac_ci: tuple[float, float]
    confidence: float
    bootstrap_replicates: int

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def _interval(values: np.ndarray, confidence: float) -> tuple[float, float]:
    values = values[np.isfinite(values)]
    if values.size == 0:
        return (math.nan, math.nan)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(values, [alpha, 1.0 - alpha], method="inverted_cdf")
    return (float(lo), float(hi))


def risk_estimate(
    counts: ContributionCounts,
    rng: np.random.Generator,
    n_bootstrap: int = N_BOOTSTRAP,
    confidence: float = CONFIDENCE,
) -> RiskEstimate:
    """Risk ratio and NMAC probabilities with percentile-bootstrap intervals from grouped contributions."""
    n = counts.n
    groups = sorted(counts.counts.items())
    a = np.array([g[0][0] for g in groups])
    b = np.array([g[0][1] for g in groups])
    c = np.array([g[0][0] if g[0][1] == 0.0 else 0.0 for g in groups])
    k = np.array([g[1] for g in groups], dtype=np.int64)
    total_a, total_b, total_c = float(a @ k), float(b @ k), float(c @ k)
    nan = (math.nan, math.nan)
    if n == 0:
        return RiskEstimate(0, 0.0, 0.0, 0.0, math.nan, math.nan, math.nan, nan, nan, nan, nan, confidence, 0)
    reps_a, reps_b, reps_c = [], [], []
    chunk = max(1, min(n_bootstrap, 10_000_000 // max(1, len(groups))))
    done = 0
    while done < n_bootstrap:
        size = min(chunk, n_bootstrap - done)
        m = rng.multinomial(n, k / n, size=size)
        reps_a.append(m @ a)
        reps_b.append(m @ b)
        reps_c.append(m @ c)
        done += size
    ra, rb, rc = np.concatenate(reps_a), np.concatenate(reps_b), np.concatenate(reps_c)
    with np.errstate(divide="ignore", invalid="ignore"):
        rr = np.where(rb > 0, ra / rb, np.nan)
    return RiskEstimate(
        encounters=n,
        nmac_with=total_a,
        nmac_without=total_b,
        induced_nmac=total_c,
        p_nmac_with=total_a / n,
        p_nmac_without=total_b / n,
        risk_ratio=total_a / total_b if total_b > 0 else math.nan,
        risk_ratio_ci=_interval(rr, confidence),
        p_nmac_with_ci=_interval(ra / n, confidence),
        p_nmac_without_ci=_interval(rb / n, confidence),
        induced_nmac_ci=_interval(rc, confidence),
        confidence=confidence,
        bootstrap_replicates=n_bootstrap,
    )
