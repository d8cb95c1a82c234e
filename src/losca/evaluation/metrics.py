"""Safety metrics of paired encounters: NMAC probabilities, risk ratio, induced NMACs, bootstrap CIs.

Every estimate is a weighted sum, so importance-sampled campaigns need no other code: with weights
w_i (likelihood ratios, 1 for plain Monte Carlo) over N encounters,

    P(NMAC | avoidance) = sum_i w_i nmac_with_i / sum_i w_i,   P(NMAC | none) = sum_i w_i nmac_without_i / sum_i w_i,
    RR = sum_i w_i nmac_with_i / sum_i w_i nmac_without_i,     induced = sum_i w_i nmac_with_i (1 - nmac_without_i),

and the same for loss of well clear (LoWC) where it is evaluated. Weights need not be normalised
(the MIT LL pairing weights are not): every probability is a ratio of weighted sums.

The confidence intervals are percentile intervals of the nonparametric (paired) bootstrap. Encounters with
the same contribution (w nmac_with, w nmac_without) are exchangeable, so resampling N encounters is exactly
a multinomial draw over the distinct contributions: exact, and with unit weights only four groups.
With importance weights the bootstrap resamples encounters, weights and all (the weighted bootstrap).

Where a run has no event of a kind (no NMAC with avoidance, say), every replicate has none either and the
percentile interval collapses to [0, 0], which would claim the rate is known to be zero. The interval is
then [0, u] instead, with u = 1 - ((1 - confidence) / 2)^(1 / n) the Clopper-Pearson upper limit for zero
events in n trials (n the effective sample size; about 3.69 / n at 95 %): a probability's upper end is u,
a count's u sum w, and the risk ratio's u / P(NMAC | none).

Every weighted sum is taken in one fixed order (:func:`weighted_sum`, :mod:`losca.core.bootstrap`), not
by BLAS, whose order depends on the CPU's kernel: these sums do not change with the machine's BLAS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..core.bootstrap import column_sums, ordered_dot, sparse_replicates

__all__ = ["ContributionCounts", "RiskEstimate", "add_binned", "risk_estimate", "weighted_sum"]

CONFIDENCE = 0.95
N_BOOTSTRAP = 2000


CONSOLIDATE_AFTER = 64
"""Parts a :class:`ContributionCounts` keeps before merging them into one (bounds its memory to the
distinct contributions)."""


@dataclass
class ContributionCounts:
    """Counts of distinct contributions (w nmac_with, w nmac_without, w, w lowc_with, w lowc_without):
    all a risk estimate needs, in O(groups) memory. Without weights and well clear there are at most
    four groups; importance weights make every encounter its own group (40 bytes each, in arrays)."""

    parts: list = field(default_factory=list)
    well_clear: bool = False

    def add(self, nmac_with, nmac_without, weights, lowc_with=None, lowc_without=None) -> None:
        w = np.asarray(weights, dtype=float)
        if lowc_with is not None:
            self.well_clear = True
        zero = np.zeros_like(w)
        columns = [
            w * np.asarray(nmac_with, dtype=float), w * np.asarray(nmac_without, dtype=float), w,
            zero if lowc_with is None else w * np.asarray(lowc_with, dtype=float),
            zero if lowc_without is None else w * np.asarray(lowc_without, dtype=float),
        ]  # fmt: skip
        self.parts.append(_distinct(np.column_stack(columns).reshape(-1, 5), np.ones(len(w), dtype=np.int64)))
        if len(self.parts) > CONSOLIDATE_AFTER:
            self.parts = [self.groups()]

    def groups(self) -> tuple[np.ndarray, np.ndarray]:
        """The distinct contributions, in lexicographic order (G, 5), and the encounters of each (G,)."""
        if not self.parts:
            return np.empty((0, 5)), np.empty(0, dtype=np.int64)
        if len(self.parts) == 1:
            return self.parts[0]
        return _distinct(np.concatenate([g for g, _ in self.parts]), np.concatenate([k for _, k in self.parts]))

    @property
    def n(self) -> int:
        return int(sum(int(k.sum()) for _, k in self.parts))


def _distinct(rows: np.ndarray, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct ``rows`` in lexicographic order and the summed ``counts`` of each: what
    ``np.unique(rows, axis=0)`` gives, found on the rows' bytes (a sort of 40-byte keys rather than of
    five float fields; the same rows are the same bytes once -0.0 is made 0.0) and then ordered."""
    rows = np.ascontiguousarray(rows + 0.0)
    keys = rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    distinct = rows[first]
    order = np.lexsort(distinct.T[::-1])
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    summed = np.zeros(len(order), dtype=np.int64)
    np.add.at(summed, rank[inverse.ravel()], counts)
    return distinct[order], summed


def add_binned(groups: list[ContributionCounts], edges, values, weights, flags) -> None:
    """Add encounters to ``groups[k]`` by the bin ``[edges[k], edges[k+1])`` of ``values`` (the last
    bin closed); ``flags`` are (nmac_with, nmac_without, lowc_with or None, lowc_without or None)."""
    which = np.digitize(values, edges) - 1
    which[values == edges[-1]] = len(edges) - 2
    for k, group in enumerate(groups):
        mask = which == k
        if mask.any():
            picked = [None if f is None else np.asarray(f)[mask] for f in flags]
            group.add(picked[0], picked[1], weights[mask], picked[2], picked[3])


@dataclass(frozen=True)
class RiskEstimate:
    """Point estimates and (lo, hi) bootstrap intervals. NaN where undefined (no NMAC without avoidance).

    Probabilities are weighted means (sum of w x / sum of w); counts (``nmac_with``, ``induced_nmac``,
    ...) are weighted sums. ``effective_sample_size`` is (sum w)^2 / sum w^2 (N for unit weights).
    The ``lowc_*`` fields exist where well clear was evaluated.
    """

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
    effective_sample_size: float = math.nan
    lowc: dict | None = None

    def to_dict(self) -> dict:
        out = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items() if k != "lowc"}
        if self.lowc is not None:
            out.update({k: (list(v) if isinstance(v, tuple) else v) for k, v in self.lowc.items()})
        return out


def _interval(values: np.ndarray, confidence: float, total: float = math.nan, zero_upper: float = math.nan) -> tuple[float, float]:
    """The percentile interval of the replicates ``values``; where the run's own ``total`` of the events
    is 0, [0, ``zero_upper``] (the module's docstring says why)."""
    if total == 0.0:
        return (0.0, float(zero_upper))
    values = values[np.isfinite(values)]
    if values.size == 0:
        return (math.nan, math.nan)
    alpha = (1.0 - confidence) / 2.0
    lo, hi = np.quantile(values, [alpha, 1.0 - alpha], method="inverted_cdf")
    return (float(lo), float(hi))


MULTINOMIAL_GROUPS = 64
"""Up to this many groups a replicate is one multinomial draw over the groups. Beyond (importance weights
make every encounter its own group), a replicate draws how many of its N encounters fall among the
encounters with an NMAC or a LoWC in either arm (binomial), which of those (uniformly), and which of the
others (uniformly, for the sum of weights): the same resampling of N encounters, at O(N) per replicate."""


def weighted_sum(weights: np.ndarray, values: np.ndarray) -> float:
    """sum of weights[i] * values[i], in :func:`~losca.core.bootstrap.ordered_dot`'s order (not BLAS's)."""
    w, v = _writable(weights), _writable(values)
    return float(ordered_dot(w, v, 0, w.size))


def _writable(values) -> np.ndarray:
    """``values`` as a contiguous, writable float64 array: numba compiles a function once more for read-only
    arrays (a shard's columns read back from Parquet are), where the install compiled the writable one."""
    array = np.ascontiguousarray(values, dtype=float)
    return array if array.flags.writeable else array.copy()


def _replicates(rng: np.random.Generator, n: int, k: np.ndarray, values: np.ndarray, size: int) -> np.ndarray:
    """``size`` bootstrap replicates of the column sums of ``values`` (one row per group, ``k`` encounters each)."""
    if k.size <= MULTINOMIAL_GROUPS:
        columns = np.ascontiguousarray(values.T)
        chunk = max(1, min(size, 10_000_000 // k.size))  # bounds the (replicates x groups) count matrix
        return np.concatenate(
            [column_sums(rng.multinomial(n, k / n, size=min(chunk, size - done)).astype(float), columns) for done in range(0, size, chunk)]
        )
    events = np.any(values[:, [0, 1, 4, 5]] != 0.0, axis=1)
    event_columns = np.ascontiguousarray(np.repeat(values[events], k[events], axis=0).T)
    quiet_w = np.ascontiguousarray(np.repeat(values[~events, 3], k[~events]))
    return sparse_replicates(rng, n, event_columns, quiet_w, 3, size)


def _ratio(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(b > 0, a / b, np.nan)


def risk_estimate(
    counts: ContributionCounts,
    rng: np.random.Generator,
    n_bootstrap: int = N_BOOTSTRAP,
    confidence: float = CONFIDENCE,
) -> RiskEstimate:
    """Risk ratios and NMAC (and LoWC) probabilities with percentile-bootstrap intervals from grouped contributions."""
    n = counts.n
    g, k = counts.groups()
    a, b, w, la, lb = g.T
    c = np.where(b == 0.0, a, 0.0)
    lc = np.where(lb == 0.0, la, 0.0)
    nan = (math.nan, math.nan)
    if n == 0:
        return RiskEstimate(0, 0.0, 0.0, 0.0, math.nan, math.nan, math.nan, nan, nan, nan, nan, confidence, 0)
    values = np.column_stack([a, b, c, w, la, lb, lc])
    totals = column_sums(k.astype(float)[None, :], np.ascontiguousarray(values.T))[0]
    r = _replicates(rng, n, k, values, n_bootstrap)
    ra, rb, rc, rw, rla, rlb, rlc = r.T
    total_a, total_b, total_c, total_w, total_la, total_lb, total_lc = (float(v) for v in totals)
    effective = total_w**2 / weighted_sum(k, w * w)
    u = 1.0 - ((1.0 - confidence) / 2.0) ** (1.0 / effective)

    def ratio_upper(total_without: float) -> float:
        return u * total_w / total_without if total_without > 0 else math.nan

    lowc = None
    if counts.well_clear:
        lowc = {
            "lowc_with": total_la,
            "lowc_without": total_lb,
            "induced_lowc": total_lc,
            "p_lowc_with": total_la / total_w,
            "p_lowc_without": total_lb / total_w,
            "lowc_risk_ratio": total_la / total_lb if total_lb > 0 else math.nan,
            "lowc_risk_ratio_ci": _interval(_ratio(rla, rlb), confidence, total_la if total_lb > 0 else math.nan, ratio_upper(total_lb)),
            "p_lowc_with_ci": _interval(rla / rw, confidence, total_la, u),
            "p_lowc_without_ci": _interval(rlb / rw, confidence, total_lb, u),
            "induced_lowc_ci": _interval(rlc, confidence, total_lc, u * total_w),
        }
    return RiskEstimate(
        encounters=n,
        nmac_with=total_a,
        nmac_without=total_b,
        induced_nmac=total_c,
        p_nmac_with=total_a / total_w,
        p_nmac_without=total_b / total_w,
        risk_ratio=total_a / total_b if total_b > 0 else math.nan,
        risk_ratio_ci=_interval(_ratio(ra, rb), confidence, total_a if total_b > 0 else math.nan, ratio_upper(total_b)),
        p_nmac_with_ci=_interval(ra / rw, confidence, total_a, u),
        p_nmac_without_ci=_interval(rb / rw, confidence, total_b, u),
        induced_nmac_ci=_interval(rc, confidence, total_c, u * total_w),
        confidence=confidence,
        bootstrap_replicates=n_bootstrap,
        effective_sample_size=effective,
        lowc=lowc,
    )
