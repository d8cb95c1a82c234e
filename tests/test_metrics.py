"""Risk ratio, NMAC probabilities and their bootstrap intervals against hand-computed cases."""

import itertools
import math

import numpy as np
import pytest

from losca.evaluation.metrics import ContributionCounts, risk_estimate


def _counts(with_, without, weights=None):
    c = ContributionCounts()
    w = np.ones(len(with_)) if weights is None else np.asarray(weights, float)
    c.add(np.asarray(with_, bool), np.asarray(without, bool), w)
    return c


def test_point_estimates_by_hand():
    # 10 encounters: 4 NMAC without avoidance, 1 of them also with; 1 induced NMAC.
    with_ = [1, 0, 0, 0, 1, 0, 0, 0, 0, 0]
    without = [1, 1, 1, 1, 0, 0, 0, 0, 0, 0]
    r = risk_estimate(_counts(with_, without), np.random.default_rng(0), 200)
    assert r.encounters == 10
    assert r.nmac_with == 2 and r.nmac_without == 4 and r.induced_nmac == 1
    assert r.p_nmac_with == 0.2 and r.p_nmac_without == 0.4
    assert r.risk_ratio == 0.5


def test_weighted_estimates_by_hand():
    r = risk_estimate(_counts([1, 0, 1], [1, 1, 0], [2.0, 0.5, 3.0]), np.random.default_rng(0), 100)
    assert r.nmac_with == 5.0 and r.nmac_without == 2.5 and r.induced_nmac == 3.0
    assert r.risk_ratio == 2.0
    assert r.p_nmac_with == pytest.approx(5.0 / 5.5) and r.p_nmac_without == pytest.approx(2.5 / 5.5)  # weighted means
    assert r.effective_sample_size == pytest.approx(5.5**2 / (4.0 + 0.25 + 9.0))


def test_bootstrap_interval_matches_the_enumerated_bootstrap():
    """All 4^4 resamples of 4 encounters, weighted equally, give the exact bootstrap distribution."""
    with_ = np.array([1, 0, 0, 0])
    without = np.array([1, 1, 1, 0])
    ratios = []
    for pick in itertools.product(range(4), repeat=4):
        b = without[list(pick)].sum()
        if b > 0:
            ratios.append(with_[list(pick)].sum() / b)
    ratios = np.sort(ratios)
    # Inverted-CDF percentiles of the exact (discrete) distribution.
    lo = ratios[int(math.ceil(0.025 * len(ratios))) - 1]
    hi = ratios[int(math.ceil(0.975 * len(ratios))) - 1]
    r = risk_estimate(_counts(with_, without), np.random.default_rng(1), 200_000)
    assert r.risk_ratio == pytest.approx(1 / 3)
    assert r.risk_ratio_ci == (pytest.approx(lo), pytest.approx(hi))
    assert (lo, hi) == (0.0, 1.0)


def test_bootstrap_matches_resampling_encounters():
    rng = np.random.default_rng(5)
    with_ = rng.random(300) < 0.05
    without = rng.random(300) < 0.4
    grouped = risk_estimate(_counts(with_, without), np.random.default_rng(2), 20_000)
    ratios = []
    for _ in range(20_000):
        i = rng.integers(0, 300, 300)
        if without[i].sum():
            ratios.append(with_[i].sum() / without[i].sum())
    naive = np.quantile(ratios, [0.025, 0.975], method="inverted_cdf")
    assert grouped.risk_ratio_ci[0] == pytest.approx(naive[0], abs=0.02)
    assert grouped.risk_ratio_ci[1] == pytest.approx(naive[1], abs=0.02)


def test_no_nmac_without_avoidance_leaves_ratio_undefined():
    r = risk_estimate(_counts([0, 0], [0, 0]), np.random.default_rng(0), 50)
    assert math.isnan(r.risk_ratio) and all(math.isnan(v) for v in r.risk_ratio_ci)
    assert r.p_nmac_with_ci == (0.0, pytest.approx(1.0 - 0.025**0.5, rel=1e-12))


def test_zero_events_give_the_clopper_pearson_upper_limit_not_zero():
    """With no NMAC with avoidance every bootstrap replicate has none, and the percentile interval was
    [0, 0]: a claim that the rate is known to be zero. It is now Clopper-Pearson's upper limit for zero
    events in the effective sample size, here checked against scipy's beta quantile (the exact interval's
    definition); the risk ratio's is that limit over P(NMAC | none), the induced count's that limit times N."""
    from scipy.stats import beta

    n, without = 5000, 700
    r = risk_estimate(_counts(np.zeros(n), np.arange(n) < without), np.random.default_rng(0), 200)
    upper = beta.ppf(0.975, 1, n)
    assert r.risk_ratio == 0.0 and r.p_nmac_with_ci == (0.0, pytest.approx(upper, rel=1e-9))
    assert r.risk_ratio_ci == (0.0, pytest.approx(upper / (without / n), rel=1e-9))
    assert r.induced_nmac_ci == (0.0, pytest.approx(upper * n, rel=1e-9)) and 3.68 < upper * n < 3.70
    assert r.p_nmac_without_ci[0] > 0.1  # an arm with events keeps its bootstrap interval
    weighted = risk_estimate(_counts(np.zeros(4), [1, 1, 0, 0], [1.0, 1.0, 2.0, 4.0]), np.random.default_rng(0), 200)
    effective = 8.0**2 / 22.0
    assert weighted.p_nmac_with_ci == (0.0, pytest.approx(1.0 - 0.025 ** (1.0 / effective), rel=1e-12))


def test_same_seed_same_interval():
    c = _counts([1, 0, 1, 0, 0], [1, 1, 1, 0, 1])
    assert risk_estimate(c, np.random.default_rng(9)) == risk_estimate(c, np.random.default_rng(9))


def test_the_sparse_bootstrap_resamples_like_the_multinomial(monkeypatch):
    """With many groups a replicate draws events and the rest apart; on unit weights forced through that
    path, the intervals agree with the multinomial ones within the bootstrap's own noise."""
    from losca.evaluation import metrics

    rng = np.random.default_rng(3)
    with_, without = rng.random(4000) < 0.03, rng.random(4000) < 0.08
    dense = risk_estimate(_counts(with_, without), np.random.default_rng(4), 20_000)
    monkeypatch.setattr(metrics, "MULTINOMIAL_GROUPS", 0)
    sparse = risk_estimate(_counts(with_, without), np.random.default_rng(4), 20_000)
    assert sparse.risk_ratio == dense.risk_ratio
    for name in ("risk_ratio_ci", "p_nmac_with_ci", "induced_nmac_ci"):
        for a, b in zip(getattr(sparse, name), getattr(dense, name)):
            assert a == pytest.approx(b, rel=0.05), name


def test_contributions_added_in_many_parts_group_as_added_at_once():
    """Shards add their contributions one at a time (merged every CONSOLIDATE_AFTER parts): the groups, in
    lexicographic order, their counts and the estimate's bits are those of every encounter added at once."""
    from losca.evaluation.metrics import CONSOLIDATE_AFTER

    rng = np.random.default_rng(11)
    n = 150 * (CONSOLIDATE_AFTER + 7)
    weights = np.round(rng.lognormal(0.0, 1.0, n), 1)  # rounded: encounters share contributions across parts
    flags = [rng.random(n) < p for p in (0.05, 0.2, 0.1, 0.3)]
    whole, parts = ContributionCounts(), ContributionCounts()
    whole.add(flags[0], flags[1], weights, flags[2], flags[3])
    for start in range(0, n, 150):
        part = slice(start, start + 150)
        parts.add(flags[0][part], flags[1][part], weights[part], flags[2][part], flags[3][part])
    rows, counts = parts.groups()
    assert len(parts.parts) < CONSOLIDATE_AFTER and parts.n == n == counts.sum()
    assert rows.tobytes() == whole.groups()[0].tobytes() and counts.tobytes() == whole.groups()[1].tobytes()
    assert [tuple(r) for r in rows.tolist()] == sorted(tuple(r) for r in rows.tolist()) and len(rows) < n
    a, b = risk_estimate(whole, np.random.default_rng(5), 300), risk_estimate(parts, np.random.default_rng(5), 300)
    assert a == b and math.isfinite(a.risk_ratio) and a.risk_ratio_ci[0] < a.risk_ratio < a.risk_ratio_ci[1]



@pytest.mark.parametrize("seed", range(6))
def test_distinct_rows_are_numpys_unique_rows(seed):
    """Rows grouped by their bytes come out as ``np.unique(axis=0)`` gives them (order and counts), -0.0 with 0.0."""
    from losca.evaluation.metrics import _distinct

    rng = np.random.default_rng(seed)
    n = 3000
    w = np.round(rng.lognormal(0.0, 1.0, n), seed % 3) if seed % 2 else np.ones(n)
    rows = np.column_stack([w * (rng.random(n) < p) for p in (0.3, 0.3, 1.0, 0.2, 0.5)])
    rows[rng.random(n) < 0.05, 0] = -0.0
    expected_rows, expected_counts = np.unique(rows, axis=0, return_counts=True)
    found_rows, found_counts = _distinct(rows, np.ones(n, dtype=np.int64))
    np.testing.assert_array_equal(found_rows, expected_rows)
    np.testing.assert_array_equal(found_counts, expected_counts)
    assert not np.signbit(found_rows).any()


def _in_the_documented_order(x, y):
    """``core.bootstrap.ordered_dot`` as its docstring states it, in Python floats."""
    total = compensation = 0.0
    for first in range(0, len(x), 128):
        block = [float(a) * float(b) for a, b in zip(x[first : first + 128], y[first : first + 128])]
        whole = len(block) - len(block) % 8
        sums = [0.0] * 8
        for i in range(whole):
            sums[i % 8] += block[i]
        part = ((sums[0] + sums[1]) + (sums[2] + sums[3])) + ((sums[4] + sums[5]) + (sums[6] + sums[7]))
        for term in block[whole:]:
            part += term
        t = total + part
        compensation += ((total - t) + part) if abs(total) >= abs(part) else ((part - t) + total)
        total = t
    return total + compensation


@pytest.mark.parametrize("count", [0, 1, 7, 8, 9, 127, 128, 129, 300, 1031])
def test_weighted_sums_are_taken_in_the_documented_order_to_the_bit(count):
    """Every weighted sum (point estimates, replicates, the campaign's means) goes through one order of our
    own instead of BLAS's, which depends on the CPU: a Python transcription of the documented order gives
    the same bits, and the sum lies within 20 eps of the exact one's scale."""
    from losca.evaluation.metrics import weighted_sum

    rng = np.random.default_rng(count)
    x, y = rng.lognormal(0.0, 2.0, count), rng.normal(0.0, 1e3, count)
    found = weighted_sum(x, y)
    assert found == _in_the_documented_order(x, y)
    assert abs(found - math.fsum(x * y)) <= 20 * np.finfo(float).eps * math.fsum(np.abs(x * y))


def test_the_weighted_bootstrap_draws_what_numpys_own_calls_draw():
    """The weighted bootstrap's loop (compiled) resamples as the same calls of numpy's Generator would, in
    the same order: the generator ends in the same state, and each replicate's sums are those of the
    encounters those calls pick (summed exactly here)."""
    from losca.evaluation.metrics import _replicates

    rng = np.random.default_rng(8)
    n = 700
    w = rng.lognormal(0.0, 1.0, n)
    values = np.column_stack([w * (rng.random(n) < p) for p in (0.03, 0.06, 0.0)] + [w] + [w * (rng.random(n) < 0.1), np.zeros(n), np.zeros(n)])
    k = np.ones(n, dtype=np.int64)
    compiled, by_hand = np.random.default_rng(3), np.random.default_rng(3)
    found = _replicates(compiled, n, k, values, 50)
    events = np.any(values[:, [0, 1, 4, 5]] != 0.0, axis=1)
    event_rows, quiet = values[events], values[~events, 3]
    for r in range(50):
        m = by_hand.binomial(n, len(event_rows) / n)
        picked = event_rows[by_hand.integers(0, len(event_rows), m)]
        expected = [math.fsum(picked[:, c]) for c in range(values.shape[1])]
        expected[3] += math.fsum(quiet[by_hand.integers(0, len(quiet), n - m)])
        np.testing.assert_allclose(found[r], expected, rtol=1e-13, atol=0.0)
    assert compiled.bit_generator.state == by_hand.bit_generator.state
