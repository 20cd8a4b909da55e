"""Bootstrap CIs, IQM, paired differences and the probability of improvement."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from ri_gym.policy_bench.stats import (
    bootstrap_ci,
    cost_ratio,
    iqm,
    mean_difference_ci,
    paired_comparison,
    runs_bootstrap_ci,
    summarise,
)


def record(seed, cost, success=True, ret=None, **extra):
    base = {"seed": seed, "success": success, "collision": not success, "truncated": False,
            "cost": cost, "distance": cost, "bits": 0.0, "ret": -cost if ret is None else ret,
            "steps": 10, "senses": 1, "policy_seconds": 0.01, "arrival": success,
            "spc": 1.0 if success else 0.0}
    return {**base, **extra}


def test_bootstrap_is_seeded_and_covers_the_mean() -> None:
    x = np.random.default_rng(1).normal(5.0, 1.0, 40)
    a, b = bootstrap_ci(x), bootstrap_ci(x)
    assert a == b
    assert a[0] < float(np.mean(x)) < a[1]
    assert bootstrap_ci([3.0, 3.0, 3.0]) == (3.0, 3.0)
    assert all(math.isnan(v) for v in bootstrap_ci([1.0]))


def test_iqm_is_the_mean_of_the_middle_half() -> None:
    x = np.arange(1.0, 9.0)  # 1..8: the middle half is 3..6
    assert iqm(x) == pytest.approx(4.5)
    assert iqm([0, 0, 0, 100.0]) == pytest.approx(0.0)


def test_summarise_rates_means_and_success_only() -> None:
    recs = [record(0, 2.0), record(1, 4.0), record(2, 30.0, success=False)]
    s = summarise(recs)
    assert s["episodes"] == 3
    assert s["success_rate"] == pytest.approx(2 / 3)
    assert s["cost_mean"] == pytest.approx(12.0)
    assert s["success_cost_mean"] == pytest.approx(3.0)
    assert s["success_rate_low"] <= s["success_rate"] <= s["success_rate_high"]
    none_won = summarise([record(0, 1.0, success=False), record(1, 2.0, success=False)])
    assert math.isnan(none_won["success_cost_mean"])
    with pytest.raises(ValueError):
        summarise([])


def test_paired_comparison() -> None:
    base = [record(s, 10.0) for s in range(6)]
    same = paired_comparison(base, base)
    assert same["cost_diff_mean"] == 0.0 and same["prob_improvement"] == 0.5
    better = [record(s, 9.0) for s in range(6)]
    out = paired_comparison(better, base)
    assert out["cost_diff_mean"] == pytest.approx(-1.0)
    assert out["prob_improvement"] == 1.0
    assert out["return_diff_mean"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="same seeds"):
        paired_comparison([record(99, 1.0)], base)


def test_cost_ratio_over_maps_where_both_succeeded() -> None:
    base = [record(0, 10.0), record(1, 10.0), record(2, 10.0, success=False)]
    model = [record(0, 12.0), record(1, 11.0), record(2, 5.0)]
    out = cost_ratio(model, base)
    assert out["both_succeeded"] == 2
    assert out["cost_ratio_mean"] == pytest.approx(1.15)


def test_the_runs_bootstrap_counts_the_spread_between_training_seeds() -> None:
    rng = np.random.default_rng(3)
    # three training seeds far apart, each with precise episodes (unequal counts)
    runs = [rng.normal(mu, 0.01, n) for mu, n in ((0.0, 400), (1.0, 500), (2.0, 600))]
    mean, low, high = runs_bootstrap_ci(runs)
    assert mean == pytest.approx(np.mean([r.mean() for r in runs]))  # mean of run means
    assert (mean, low, high) == runs_bootstrap_ci(runs)  # seeded
    assert low < 0.5 and high > 1.5  # the seeds' spread, not the episodes'
    pooled = bootstrap_ci(np.concatenate(runs))
    assert pooled[1] - pooled[0] < 0.2  # pooling every episode would hide it
    # many seeds: the interval matches the normal-theory one of a mean of run means
    mus = rng.normal(0.0, 0.5, 20)
    runs = [rng.normal(mu, 1.0, 200) for mu in mus]
    mean, low, high = runs_bootstrap_ci(runs)
    se = np.std([r.mean() for r in runs], ddof=1) / math.sqrt(len(runs))
    assert high - low == pytest.approx(2 * 1.96 * se, rel=0.25)
    assert low < mean < high


def test_the_runs_bootstrap_needs_two_runs_for_an_interval() -> None:
    mean, low, high = runs_bootstrap_ci([[1.0, 3.0]])
    assert mean == 2.0 and math.isnan(low) and math.isnan(high)
    with pytest.raises(ValueError, match="at least one value"):
        runs_bootstrap_ci([[1.0], []])
    with pytest.raises(ValueError, match="finite"):
        runs_bootstrap_ci([[1.0], [float("nan")]])


def test_the_mean_difference_interval_is_welchs_and_covers_at_three_seeds() -> None:
    rng = np.random.default_rng(5)
    a, b = rng.normal(10.0, 2.0, 7), rng.normal(9.0, 1.0, 4)
    diff, low, high = mean_difference_ci(a, b)
    oracle = sps.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert diff == pytest.approx(a.mean() - b.mean())
    assert (low, high) == pytest.approx((oracle.low, oracle.high), rel=1e-9)
    # three values against three: the interval holds the true difference (1.0) in about
    # 95 % of draws (a percentile bootstrap there: about 80 %)
    hits = 0
    for _ in range(2000):
        _, lo, hi = mean_difference_ci(rng.normal(1.0, 1.0, 3), rng.normal(0.0, 1.0, 3))
        hits += lo <= 1.0 <= hi
    assert 0.93 <= hits / 2000 <= 0.985
    # samples far apart: the interval excludes 0; constant ones: exact
    assert mean_difference_ci([10.0, 11.0, 12.0], [1.0, 2.0, 3.0])[1] > 0
    assert mean_difference_ci([2.0, 2.0], [1.0, 1.0, 1.0]) == (1.0, 1.0, 1.0)


def test_the_mean_difference_needs_two_values_a_sample_for_an_interval() -> None:
    diff, low, high = mean_difference_ci([4.0], [1.0, 2.0])
    assert diff == 2.5 and math.isnan(low) and math.isnan(high)
    with pytest.raises(ValueError, match="at least one value"):
        mean_difference_ci([], [1.0])
    with pytest.raises(ValueError, match="finite"):
        mean_difference_ci([1.0, float("inf")], [1.0])
    with pytest.raises(ValueError, match="confidence"):
        mean_difference_ci([1.0, 2.0], [1.0, 2.0], confidence=95)
