"""The study statistics against values worked out by hand."""

import itertools
import math

import numpy as np
import pytest

from devcomp import stats


def rng(seed=0):
    return np.random.default_rng(seed)


def test_median_and_its_interval_for_two_values():
    # resampling two values gives medians a, (a+b)/2, b with chances 1/4, 1/2, 1/4,
    # so the 2.5% and 97.5% percentiles of the bootstrap distribution are a and b
    e = stats.median_ci([0.1, 0.3], rng(), resamples=4000)
    assert e.value == pytest.approx(0.2) and e.n == 2
    assert (e.low, e.high) == (0.1, 0.3)


def test_median_of_odd_and_even_samples_and_degenerate_cases():
    assert stats.median_ci([0.5, 0.1, 0.3], rng()).value == 0.3
    assert stats.median_ci([4.0, 1.0, 3.0, 2.0], rng()).value == 2.5
    one = stats.median_ci([0.2], rng())
    assert one.value == 0.2 and math.isnan(one.low) and math.isnan(one.high)
    assert math.isnan(stats.median_ci([], rng()).value)
    assert stats.median_ci([0.1] * 5, rng())[:3] == (0.1, 0.1, 0.1)


def test_interval_is_seeded_and_inside_the_sample():
    x = np.random.default_rng(5).lognormal(-2, 1, size=15)
    a = stats.median_ci(x, rng(1), 2000)
    assert a == stats.median_ci(x, rng(1), 2000)
    assert a != stats.median_ci(x, rng(2), 2000)
    assert x.min() <= a.low <= a.value <= a.high <= x.max()
    # a heavy tail does not move the median or its interval: replace the largest value by 1e6
    y = x.copy()
    y[np.argmax(y)] = 1e6
    b = stats.median_ci(y, rng(1), 2000)
    assert b.value == a.value and b.high < 1


def test_mann_whitney_separated_samples_exact_p_and_bonferroni():
    samples = {"dc": [6, 7, 8, 9, 10], "control": [1, 2, 3, 4, 5], "random": [1.5, 2.5, 3.5]}
    tests = {(c.a, c.b): c for c in stats.pairwise(samples, ["dc", "control", "random"])}
    assert set(tests) == {("dc", "control"), ("dc", "random"), ("control", "random")}
    c = tests[("dc", "control")]
    # every dc value beats every control value: U = 25; exact two-sided p = 2 / C(10, 5) = 2/252
    assert c.u == 25 and c.p == pytest.approx(2 / 252)
    assert c.p_bonferroni == pytest.approx(3 * 2 / 252)
    assert (c.common_language, c.rank_biserial) == (1.0, 1.0)
    assert (c.median_a, c.median_b, c.n_a, c.n_b) == (8, 3, 5, 5)
    # control 1..5 against random 1.5, 2.5, 3.5: 1 beats none, 2 one, 3 two, 4 and 5 three: U = 9
    d = tests[("control", "random")]
    by_hand = sum((x > y) + 0.5 * (x == y) for x in samples["control"] for y in samples["random"])
    assert by_hand == 9 and d.u == 9 and d.common_language == pytest.approx(9 / 15)
    assert d.p_bonferroni == 1.0  # 3 x p clipped at 1


def test_mann_whitney_exact_small_case_and_ties():
    u, p, method = stats.mann_whitney([1, 2, 3], [4, 5, 6])
    assert (u, p, method) == (0.0, pytest.approx(2 / 20), stats.EXACT)  # the two extreme rankings of C(6, 3) = 20
    (c,) = stats.pairwise({"a": [1, 2, 2], "b": [2, 3]}, ["a", "b"])
    # pairs: 1<2, 1<3, 2=2 (1/2), 2<3, 2=2 (1/2), 2<3 -> U = 1; one pair, so no correction
    assert c.u == 1.0 and c.common_language == pytest.approx(1 / 6)
    assert c.rank_biserial == pytest.approx(2 / 6 - 1) and c.p_bonferroni == c.p


def test_common_language_interval_separated_seeded_and_covering():
    rng = np.random.default_rng
    assert stats.common_language_ci([6, 7, 8, 9], [1, 2, 3], rng(0), 500) == (1.0, 1.0)  # every resample: 1
    assert all(np.isnan(stats.common_language_ci([1, 2], [3.0], rng(0))))  # one value: no interval
    x, y = rng(1).normal(0.5, 1, 12), rng(2).normal(0, 1, 9)
    low, high = stats.common_language_ci(x, y, rng(3), 2000)
    (c,) = stats.pairwise({"x": x, "y": y}, ["x", "y"])
    assert low < c.common_language < high and (low, high) == stats.common_language_ci(x, y, rng(3), 2000)
    assert stats.common_language_ci(y, x, rng(3), 2000) != (low, high)
    # coverage: normal samples 0.5 sd apart have CL = Phi(0.5 / sqrt 2) = 0.638; 150 studies of 15 a side
    from scipy.stats import norm

    true, r = norm.cdf(0.5 / np.sqrt(2)), rng(4)
    hits = [
        lo <= true <= hi
        for lo, hi in (stats.common_language_ci(r.normal(0.5, 1, 15), r.normal(0, 1, 15), r, 1000) for _ in range(150))
    ]
    assert 0.85 <= np.mean(hits) <= 1.0  # a percentile interval at n = 15 is a little narrow, not badly


def test_sign_test_against_a_reported_median():
    # none of 10 below: two-sided exact p = 2 / 2^10
    t = stats.sign_test(np.linspace(0.2, 0.3, 10), 0.1)
    assert (t.below, t.n) == (0, 10) and t.p == pytest.approx(2 / 1024)
    half = stats.sign_test([1, 2, 3, 4, 5, 6], 3.5)
    assert (half.below, half.n, half.p) == (3, 6, 1.0)
    tied = stats.sign_test([1, 2, 2, 5], 2)  # ties carry no sign: 1 of 2
    assert (tied.below, tied.n) == (1, 2) and tied.p == 1.0
    assert np.isnan(stats.sign_test([1, 2], float("nan")).p)  # no reported median


def test_samples_too_small_are_left_out_of_the_family():
    tests = stats.pairwise({"a": [1, 2, 3], "b": [4, 5, 6], "c": [1.0]}, ["a", "b", "c"])
    assert [(t.a, t.b) for t in tests] == [("a", "b")] and tests[0].p_bonferroni == tests[0].p


def test_band_is_the_median_per_point_with_zero_width_where_constant():
    curves = np.array([[0.1, 0.2, 0.5], [0.1, 0.4, 0.7], [0.1, 0.3, 0.6], [0.1, 0.9, 0.8]])
    b = stats.band(curves, rng(), "median", 1000)
    np.testing.assert_array_equal(b.centre, np.median(curves, axis=0))
    assert b.low[0] == b.high[0] == 0.1
    assert np.all(b.low <= b.centre) and np.all(b.centre <= b.high)
    m = stats.band(curves, rng(), "mean", 1000)
    np.testing.assert_allclose(m.centre, curves.mean(axis=0))
    single = stats.band(curves[:1], rng())
    assert np.all(np.isnan(single.low))


def test_robust_limits_clip_one_blow_up_and_say_so():
    values = [0.10, 0.105, 0.11, 0.095, 0.12, 0.09, 1e5]
    lim = stats.robust_limits(values)
    assert lim.above == 1 and lim.below == 0 and lim.largest == 1e5
    assert 0.12 < lim.high < 1 and lim.low < 0.09
    tame = stats.robust_limits([0.1, 0.11, 0.12, 0.13])
    assert (tame.above, tame.below) == (0, 0) and tame.low < 0.1 and tame.high > 0.13
    faulted = stats.robust_limits([0.1, 0.11, 0.0])  # a faulted run scores 0: not on a log axis
    assert faulted.below == 1
    linear = stats.robust_limits([1.0, 1.1, 0.9, 1.05, -50.0], log=False)
    assert linear.below == 1 and linear.low > -50


def _enumerated_p(x, y) -> float:
    """Two-sided p by listing every way of splitting the pooled values into samples of x's and y's
    sizes: twice the smaller tail of U (ties 1/2), at most 1. Independent of stats' own code."""
    pooled = list(x) + list(y)

    def u(a, b):
        return sum((v > w) + 0.5 * (v == w) for v in a for w in b)

    observed = u(x, y)
    values = []
    for chosen in itertools.combinations(range(len(pooled)), len(x)):
        rest = [pooled[i] for i in range(len(pooled)) if i not in chosen]
        values.append(u([pooled[i] for i in chosen], rest))
    values = np.array(values)
    return min(1.0, 2 * min(np.mean(values >= observed - 1e-9), np.mean(values <= observed + 1e-9)))


def test_mann_whitney_p_is_the_enumeration_without_and_with_ties():
    r = np.random.default_rng(11)
    no_ties = (r.normal(size=6), r.normal(0.8, 1, size=5))
    test = stats.mann_whitney(*no_ties)
    assert test.method == stats.EXACT and test.p == pytest.approx(_enumerated_p(*no_ties), rel=1e-12)
    # ties within and across the samples: scipy's exact method would ignore them
    for x, y in [([1, 2, 2, 3, 5, 5], [2, 3, 3, 4, 6]), ([0.1, 0.1, 0.1, 0.2], [0.1, 0.2, 0.2, 0.3, 0.3])]:
        test = stats.mann_whitney(x, y)
        assert test.method == stats.EXACT_TIES
        assert test.p == pytest.approx(_enumerated_p(x, y), rel=1e-12)
        assert test.u == sum((v > w) + 0.5 * (v == w) for v in x for w in y)
    # the paper-sized case of study 1 (n = 10 a side, no ties): exact, not the normal approximation
    x, y = r.normal(1.3, 1, 10), r.normal(0, 1, 10)
    from scipy.stats import mannwhitneyu

    assert stats.mann_whitney(x, y).p == mannwhitneyu(x, y, method="exact").pvalue
    assert stats.mann_whitney(x, y).p != mannwhitneyu(x, y).pvalue  # scipy's default at n = 10


def test_permutation_fallback_is_seeded_and_close_to_the_enumeration():
    x, y = [1, 2, 2, 3, 5, 5, 7], [2, 3, 3, 4, 6, 8]
    exact = stats.mann_whitney(x, y)
    a = stats.mann_whitney(x, y, method=stats.PERMUTATION, seed=3)
    assert a == stats.mann_whitney(x, y, method=stats.PERMUTATION, seed=3)
    assert a.p != stats.mann_whitney(x, y, method=stats.PERMUTATION, seed=4).p
    assert a.method == stats.PERMUTATION and a.u == exact.u
    # 10^5 resamples: the standard error of a tail near 0.3 is about 0.0015
    assert abs(a.p - exact.p) < 0.01
    # past the enumeration limit, ties go to the permutation test by themselves
    r = np.random.default_rng(0)
    big_x, big_y = np.round(r.normal(size=15), 1), np.round(r.normal(size=15), 1)
    assert stats.mann_whitney(big_x, big_y).method == stats.PERMUTATION
    with pytest.raises(ValueError, match="method must be one of"):
        stats.mann_whitney(x, y, method="normal")


def test_a_comparison_names_its_method():
    (c,) = stats.pairwise({"a": [1, 2, 2], "b": [2, 3]}, ["a", "b"])
    assert c.method == stats.EXACT_TIES
    (d,) = stats.pairwise({"a": [1, 2, 4], "b": [3, 5]}, ["a", "b"])
    assert d.method == stats.EXACT


def test_pairwise_corrects_over_the_pairs_it_is_given():
    samples = {"dc": [6, 7, 8, 9, 10], "control": [1, 2, 3, 4, 5], "random": [1.5, 2.5, 3.5], "rev": [2, 4, 6]}
    family = stats.pairwise(samples, list(samples), pairs=[("dc", "control"), ("dc", "random")])
    assert [(c.a, c.b) for c in family] == [("dc", "control"), ("dc", "random")]
    assert family[0].p_bonferroni == pytest.approx(2 * family[0].p)
    (alone,) = stats.pairwise(samples, list(samples), pairs=[("dc", "rev")])
    assert alone.p_bonferroni == alone.p


def test_power_uses_the_exact_test_and_both_sample_sizes():
    from scipy.stats import mannwhitneyu

    r = np.random.default_rng(1)
    x, y = r.standard_normal((500, 8)), r.standard_normal((500, 6)) + 1.2
    by_hand = np.mean(mannwhitneyu(x, y, axis=1, method="exact").pvalue < 0.05)
    assert stats.power(1.2, 8, 0.05, np.random.default_rng(1), 500, n_b=6) == by_hand


def _brute_force_upper_tail(groups, statistic):
    """P(statistic >= observed) over every distinct assignment of the pooled values to the groups,
    listed as the distinct permutations of the group labels."""
    pooled = np.concatenate([np.asarray(g, float) for g in groups])
    labels = tuple(np.repeat(np.arange(len(groups)), [len(g) for g in groups]))
    observed = statistic(pooled, np.array(labels))
    arrangements = set(itertools.permutations(labels))
    hits = sum(statistic(pooled, np.array(a)) >= observed - 1e-9 for a in arrangements)
    return observed, hits / len(arrangements)


def _jonckheere_by_hand(pooled, labels):
    return sum(
        (pooled[i] > pooled[j]) + 0.5 * (pooled[i] == pooled[j])
        for i in range(len(pooled))
        for j in range(len(pooled))
        if labels[i] < labels[j]
    )


def _midpoint_by_hand(pooled, labels):
    ranks = [1 + sum(v < x for v in pooled) + (sum(v == x for v in pooled) - 1) / 2 for x in pooled]
    mean = [np.mean([r for r, lab in zip(ranks, labels) if lab == g]) for g in range(3)]
    return mean[1] - (mean[0] + mean[2]) / 2


@pytest.mark.parametrize(
    "groups",
    [
        ([0.9, 0.7, 0.8], [0.5, 0.6, 0.75], [0.1, 0.55]),  # no ties: the convolution
        ([3, 2, 2], [2, 1], [1, 0, 2]),  # ties: the conditional enumeration
        ([0.2, 0.1], [0.3, 0.4, 0.35], [0.9, 0.8]),  # a rise: p near 1
    ],
)
def test_jonckheere_equals_a_brute_force_permutation(groups):
    observed, p = _brute_force_upper_tail(groups, _jonckheere_by_hand)
    test = stats.jonckheere(groups)
    assert test.statistic == pytest.approx(observed)
    assert test.p == pytest.approx(p, abs=1e-12)
    forced = stats.jonckheere(groups, method=stats.EXACT_TIES)
    assert forced.p == pytest.approx(p, abs=1e-12)
    # the permutation test estimates the same p
    assert stats.jonckheere(groups, method=stats.PERMUTATION).p == pytest.approx(p, abs=0.01)


@pytest.mark.parametrize(
    "groups",
    [
        ([0.9, 0.7, 0.8], [0.85, 0.6, 0.75], [0.1, 0.55, 0.2]),  # equal outer sizes: the rank sum
        ([3, 2, 2], [2, 3, 1], [1, 0, 2]),  # equal outer sizes, ties
        ([0.9, 0.7], [0.65, 0.6, 0.75], [0.1, 0.55, 0.2, 0.3]),  # unequal outer sizes: enumeration
        ([1, 1, 2], [1, 2], [0, 1, 1, 1]),  # unequal, ties
    ],
)
def test_midpoint_test_equals_a_brute_force_permutation(groups):
    observed, p = _brute_force_upper_tail(groups, _midpoint_by_hand)
    test = stats.midpoint_test(*groups)
    assert test.statistic == pytest.approx(observed)
    assert test.p == pytest.approx(p, abs=1e-12)
    assert stats.midpoint_test(*groups, method=stats.EXACT_TIES).p == pytest.approx(p, abs=1e-12)
    assert stats.midpoint_test(*groups, method=stats.PERMUTATION).p == pytest.approx(p, abs=0.01)


def test_a_step_and_a_slope_read_apart_by_the_two_tests():
    slope = ([5, 6, 7, 8, 9, 10], [2.7, 3.7, 4.7, 5.7, 6.7, 7.7], [0.1, 1.1, 2.1, 3.1, 4.1, 5.1])
    step = ([5, 6, 7, 8, 9, 10], [5.5, 6.5, 7.5, 8.5, 9.5, 10.5], [0.1, 1.1, 2.1, 3.1, 4.1, 5.1])
    assert stats.jonckheere(slope).p < 0.05 and stats.jonckheere(step).p < 0.05
    assert stats.midpoint_test(*slope).p > 0.3
    assert stats.midpoint_test(*step).p < 0.05
    with pytest.raises(ValueError, match="sizes"):
        stats.jonckheere([[1, 2], []])


def test_common_language_difference_interval_covers_a_known_difference():
    # two pairs of normal samples whose true CLs are 0.8 and 0.5 (a difference of 0.3)
    r = rng(3)
    shift = stats.normal_shift(0.8)
    covered, trials = 0, 200
    for _ in range(trials):
        a1, b1 = r.normal(shift, 1, 10), r.normal(0, 1, 10)
        a2, b2 = r.normal(0, 1, 10), r.normal(0, 1, 10)
        e = stats.common_language_difference(a1, b1, a2, b2, r, resamples=1000)
        assert e.low <= e.value <= e.high
        covered += e.low <= 0.3 <= e.high
    # a 95% percentile interval at 10 a side: at least 88% of 200 (the binomial 1% tail at 0.95)
    assert covered / trials >= 0.88
    by_hand = stats.common_language_difference([2, 3], [1, 2], [1, 1], [1, 1], r)
    assert by_hand.value == pytest.approx((1 + 1 + 0.5 + 1) / 4 - 0.5)
