"""The statistics of a study: medians with bootstrap intervals, Mann-Whitney U (exact, or a
permutation test) and its power, robust axis limits.

Fitness is heavy tailed (1/d^2 is unbounded), so everything here is built on
medians and ranks; means appear only where the paper used them (compression).
Every bootstrap takes an explicit numpy Generator, so a report is deterministic.
"""

from __future__ import annotations

import itertools
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as _scipy

CONFIDENCE = 0.95


class Estimate(NamedTuple):
    value: float
    low: float  # 95% bootstrap percentile interval; NaN with fewer than 2 values
    high: float
    n: int


def _bootstrap(data: np.ndarray, statistic, rng: np.random.Generator, resamples: int):
    """Percentile bootstrap along axis 0 of `data` (runs first), vectorised over the other axes.

    Percentile rather than BCa: BCa's jackknife is undefined for the many tied
    values a median of few runs has, and the percentile interval is what we can
    state plainly.
    """
    with warnings.catch_warnings():
        # a constant sample gives a degenerate (zero-width) interval; that is the right answer
        warnings.simplefilter("ignore", getattr(_scipy, "DegenerateDataWarning", RuntimeWarning))
        result = _scipy.bootstrap(
            (data,),
            statistic,
            n_resamples=resamples,
            axis=0,
            vectorized=True,
            confidence_level=CONFIDENCE,
            method="percentile",
            rng=rng,
            batch=max(1, min(resamples, 2_000_000 // max(1, data.size))),
        )
    return result.confidence_interval.low, result.confidence_interval.high


def _median(x, axis):
    return np.median(x, axis=axis)


def _mean(x, axis):
    return np.mean(x, axis=axis)


def median_ci(values: ArrayLike, rng: np.random.Generator, resamples: int = 10000) -> Estimate:
    """Median of `values` with a 95% percentile-bootstrap interval."""
    x = np.asarray(values, dtype=float)
    if len(x) == 0:
        return Estimate(float("nan"), float("nan"), float("nan"), 0)
    median = float(np.median(x))
    if len(x) < 2:
        return Estimate(median, float("nan"), float("nan"), 1)
    if np.all(x == x[0]):
        return Estimate(median, median, median, len(x))
    low, high = _bootstrap(x, _median, rng, resamples)
    return Estimate(median, float(low), float(high), len(x))


class Band(NamedTuple):
    centre: np.ndarray  # (points,)
    low: np.ndarray
    high: np.ndarray


def band(curves: np.ndarray, rng: np.random.Generator, statistic: str = "median", resamples: int = 2000) -> Band:
    """Per point, the median (or mean) over runs of `curves` (runs, points) with a 95% bootstrap band."""
    curves = np.asarray(curves, dtype=float)
    fn = {"median": _median, "mean": _mean}[statistic]
    centre = fn(curves, axis=0)
    if curves.shape[0] < 2:
        nan = np.full(curves.shape[1], np.nan)
        return Band(centre, nan, nan.copy())
    low, high = _bootstrap(curves, fn, rng, resamples)
    # a constant column has a zero-width band (scipy may return NaN for it)
    constant = np.all(curves == curves[:1], axis=0)
    low = np.where(constant, centre, low)
    high = np.where(constant, centre, high)
    return Band(centre, low, high)


class Comparison(NamedTuple):
    """A two-sided Mann-Whitney U test of sample a against sample b."""

    a: str
    b: str
    n_a: int
    n_b: int
    median_a: float
    median_b: float
    u: float  # U of a: pairs (x in a, y in b) with x > y, ties counting 1/2
    p: float  # two-sided, uncorrected
    p_bonferroni: float  # p times the number of comparisons in its family, at most 1
    common_language: float  # U / (n_a n_b): the chance a value of a beats one of b (ties 1/2)
    rank_biserial: float  # 2 CL - 1, in [-1, 1]; positive when a tends to be larger
    method: str = ""  # how p was computed (`MannWhitney.method`)


#: With ties, p is exact (the permutation distribution counted in full) while the first sample's
#: ranks can be chosen in at most this many ways, C(n_a + n_b, n_a); past it, a permutation test.
ENUMERATION_LIMIT = 10**6
PERMUTATIONS = 10**5  # resamples of that permutation test

EXACT = "exact"
EXACT_TIES = "exact, conditional on ties"
PERMUTATION = f"permutation ({PERMUTATIONS:,} resamples)"


class MannWhitney(NamedTuple):
    u: float  # U of the first sample (ties count 1/2)
    p: float  # two-sided
    method: str  # EXACT, EXACT_TIES or PERMUTATION: what a report says beside p


def mann_whitney(a: ArrayLike, b: ArrayLike, method: str | None = None, seed: int = 0) -> MannWhitney:
    """Two-sided Mann-Whitney U test of a against b, never the normal approximation.

    Without ties: scipy's exact distribution. With ties (scipy's exact method ignores them
    silently, its default falls back to the normal approximation): the exact distribution of U
    conditional on the tied ranks, counted over all C(n_a + n_b, n_a) ways of choosing a's ranks
    while that is at most ENUMERATION_LIMIT, otherwise a permutation test of PERMUTATIONS
    resamples seeded by `seed`. `method` forces EXACT_TIES or PERMUTATION (for tests).
    The two-sided p is twice the smaller tail, at most 1, as scipy's exact test defines it."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    if len(x) == 0 or len(y) == 0:
        raise ValueError(f"Mann-Whitney needs a value on each side, got {len(x)} and {len(y)}")
    pooled = np.concatenate([x, y])
    if method is None:
        if len(np.unique(pooled)) == len(pooled):
            method = EXACT
        else:
            method = EXACT_TIES if math.comb(len(pooled), len(x)) <= ENUMERATION_LIMIT else PERMUTATION
    if method == EXACT:
        result = _scipy.mannwhitneyu(x, y, alternative="two-sided", method="exact")
        return MannWhitney(float(result.statistic), float(result.pvalue), EXACT)
    # twice the midranks: integers, so the tails are counted without rounding
    ranks = np.rint(2 * _scipy.rankdata(pooled)).astype(np.int64)
    observed = int(ranks[: len(x)].sum())
    offset = len(x) * (len(x) + 1)  # 2 U = 2 R_a - n_a (n_a + 1)
    if method == EXACT_TIES:
        sums, counts = _rank_sum_counts(ranks, len(x))
        total = counts.sum()
        upper = counts[sums >= observed].sum() / total
        lower = counts[sums <= observed].sum() / total
    elif method == PERMUTATION:
        rng = np.random.default_rng(seed)
        drawn = _permuted_rank_sums(ranks, len(x), rng, PERMUTATIONS)
        upper = (1 + np.sum(drawn >= observed)) / (PERMUTATIONS + 1)
        lower = (1 + np.sum(drawn <= observed)) / (PERMUTATIONS + 1)
    else:
        raise ValueError(f"method must be one of {EXACT!r}, {EXACT_TIES!r}, {PERMUTATION!r}, got {method!r}")
    return MannWhitney((observed - offset) / 2, float(min(1.0, 2 * min(upper, lower))), method)


def _rank_sum_counts(ranks: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(sums, counts): how many of the C(len(ranks), k) subsets of size k have each rank sum
    (integer ranks), by dynamic programming over the ranks: the full enumeration, counted."""
    top = int(np.sort(ranks)[-k:].sum()) if k else 0
    ways = np.zeros((k + 1, top + 1), dtype=np.float64)  # counts up to 1e6 or so: exact in float64
    ways[0, 0] = 1
    for r in ranks:
        ways[1:, r:] += ways[:-1, : top + 1 - r].copy()
    sums = np.flatnonzero(ways[k])
    return sums, ways[k, sums]


def _permuted_rank_sums(ranks: np.ndarray, k: int, rng: np.random.Generator, resamples: int) -> np.ndarray:
    """The rank sum of the first k of `resamples` random permutations of `ranks`."""
    out = np.empty(resamples, dtype=np.int64)
    chunk = max(1, 2_000_000 // len(ranks))
    for start in range(0, resamples, chunk):
        n = min(chunk, resamples - start)
        out[start : start + n] = rng.permuted(np.tile(ranks, (n, 1)), axis=1)[:, :k].sum(axis=1)
    return out


def compare(a: str, b: str, x: ArrayLike, y: ArrayLike, family: int = 1) -> Comparison:
    """One Mann-Whitney test of sample `x` (named a) against `y` (named b), Bonferroni over `family`."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    test = mann_whitney(x, y)
    cl = test.u / (len(x) * len(y))
    return Comparison(
        a,
        b,
        len(x),
        len(y),
        float(np.median(x)),
        float(np.median(y)),
        test.u,
        test.p,
        min(1.0, test.p * family),
        cl,
        2 * cl - 1,
        test.method,
    )


def pairwise(
    samples: Mapping[str, ArrayLike], order: Sequence[str], pairs: Sequence[tuple[str, str]] | None = None
) -> list[Comparison]:
    """The pairs of samples named in `pairs` (default: every pair in `order`), Bonferroni-corrected
    over the pairs compared: one family of tests.

    Samples with fewer than 2 values are left out of the family (no test is possible).
    """
    arrays = {n: np.asarray(samples[n], float) for n in order if n in samples}
    names = [n for n in order if n in arrays and len(arrays[n]) >= 2]
    if pairs is None:
        pairs = list(itertools.combinations(names, 2))
    pairs = [(a, b) for a, b in pairs if a in names and b in names]
    return [compare(a, b, arrays[a], arrays[b], len(pairs)) for a, b in pairs]


class SignTest(NamedTuple):
    below: int  # values strictly below the reference median
    n: int  # values not equal to it (ties carry no sign)
    p: float  # two-sided exact binomial p of `below` of `n` at 1/2; NaN with nothing to test


def sign_test(values: ArrayLike, median: float) -> SignTest:
    """Could `values` come from a distribution whose median is `median`? (Our runs against the
    paper's reported median: under that hypothesis each run falls below it with chance 1/2.)"""
    x = np.asarray(values, float)
    if np.isnan(median):
        return SignTest(0, 0, float("nan"))
    below, n = int(np.sum(x < median)), int(np.sum(x != median))
    p = float(_scipy.binomtest(below, n, 0.5).pvalue) if n else float("nan")
    return SignTest(below, n, p)


def _common_language(x, y, axis=-1):
    """CL of x over y along the last axis of each (bootstrap resamples stacked in front)."""
    d = x[..., :, None] - y[..., None, :]
    return ((d > 0).sum((-2, -1)) + 0.5 * (d == 0).sum((-2, -1))) / (x.shape[-1] * y.shape[-1])


def common_language_ci(a: ArrayLike, b: ArrayLike, rng: np.random.Generator, resamples: int = 10000) -> tuple:
    """95% percentile-bootstrap interval of the common-language effect size of a over b (the chance a
    value of a beats one of b, ties 1/2), resampling each sample on its own (the runs are independent:
    scipy's unpaired bootstrap, in batches that bound its memory). (NaN, NaN) with fewer than 2 values
    a side."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    if len(x) < 2 or len(y) < 2:
        return float("nan"), float("nan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", getattr(_scipy, "DegenerateDataWarning", RuntimeWarning))
        result = _scipy.bootstrap(
            (x, y),
            _common_language,
            n_resamples=resamples,
            vectorized=True,
            paired=False,
            confidence_level=CONFIDENCE,
            method="percentile",
            rng=rng,
            batch=max(1, 4_000_000 // (len(x) * len(y))),
        )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def power(
    shift: float, n: int, alpha: float, rng: np.random.Generator, trials: int = 2000, n_b: int | None = None
) -> float:
    """Monte-Carlo power of the two-sided Mann-Whitney U test at level `alpha` with `n` runs on one
    side and `n_b` (default `n`) on the other, when one side is the other shifted by `shift` standard
    deviations (normal samples). Normal samples have no ties, so this is the test `mann_whitney`
    runs on them, scipy's exact one."""
    n_b = n if n_b is None else n_b
    if min(n, n_b) < 2:
        return 0.0
    x = rng.standard_normal((trials, n))
    y = rng.standard_normal((trials, n_b)) + shift
    p = _scipy.mannwhitneyu(x, y, alternative="two-sided", axis=1, method="exact").pvalue
    return float(np.mean(p < alpha))


def runs_for_power(
    shift: float, alpha: float, rng: np.random.Generator, target: float = 0.8, largest: int = 200
) -> int:
    """The fewest runs per side that give `target` power (see `power`); `largest` + 1 if none up to it."""
    for n in range(2, largest + 1):
        if power(shift, n, alpha, rng) >= target:
            return n
    return largest + 1


def normal_shift(common_language: float) -> float:
    """The normal shift, in standard deviations, whose common-language effect size is `common_language`
    (CL = Phi(d / sqrt 2))."""
    return float(np.sqrt(2) * _scipy.norm.ppf(common_language))


def power_standard_error(power: float, trials: int) -> float:
    """Monte-Carlo standard error of a power estimated from `trials` independent trials."""
    return float(math.sqrt(power * (1 - power) / trials))


#: Ordered-group tests enumerate every assignment of the pooled values to the groups while there
#: are at most this many; past it, a permutation test of PERMUTATIONS resamples.
ASSIGNMENT_LIMIT = 20_000


class OrderedTest(NamedTuple):
    statistic: float
    p: float  # one-sided, in the direction the test names
    method: str  # EXACT, EXACT_TIES or PERMUTATION


def _multinomial(sizes: Sequence[int]) -> int:
    total, out = 0, 1
    for n in sizes:
        total += n
        out *= math.comb(total, n)
    return out


def _assignments(sizes: Sequence[int]) -> np.ndarray:
    """Every assignment of len = sum(sizes) positions to groups 0, 1, ... of those sizes, one a row."""
    rows: list[np.ndarray] = []
    labels = np.empty(sum(sizes), dtype=np.int64)

    def fill(group: int, free: tuple[int, ...]) -> None:
        if group == len(sizes) - 1:
            labels[list(free)] = group
            rows.append(labels.copy())
            return
        for chosen in itertools.combinations(free, sizes[group]):
            labels[list(chosen)] = group
            fill(group + 1, tuple(i for i in free if i not in chosen))

    fill(0, tuple(range(len(labels))))
    return np.array(rows)


def _permuted_labels(sizes: Sequence[int], rng: np.random.Generator, resamples: int) -> np.ndarray:
    base = np.repeat(np.arange(len(sizes)), sizes)
    return rng.permuted(np.tile(base, (resamples, 1)), axis=1)


def _upper_tail(statistic, observed: float, sizes: Sequence[int], seed: int, method: str | None):
    """(p, method) of P(statistic >= observed) over the assignments of the pooled values to groups
    of `sizes`: counted in full while there are at most ASSIGNMENT_LIMIT, else permuted."""
    if method is None:
        method = EXACT_TIES if _multinomial(sizes) <= ASSIGNMENT_LIMIT else PERMUTATION
    # a relative tolerance keeps float sums that equal the observed value in the tail
    tol = 1e-9 * max(1.0, abs(observed))
    if method == EXACT_TIES:
        values = statistic(_assignments(sizes))
        return float(np.mean(values >= observed - tol)), method
    if method != PERMUTATION:
        raise ValueError(f"method must be {EXACT_TIES!r} or {PERMUTATION!r}, got {method!r}")
    rng = np.random.default_rng(seed)
    hits, chunk = 0, 2000
    for start in range(0, PERMUTATIONS, chunk):
        n = min(chunk, PERMUTATIONS - start)
        hits += int(np.sum(statistic(_permuted_labels(sizes, rng, n)) >= observed - tol))
    return (1 + hits) / (PERMUTATIONS + 1), method


def _mann_whitney_null(n: int, m: int) -> np.ndarray:
    """P(U = u), u = 0 .. n m, of Mann-Whitney's U of n values against m with no ties."""
    sums, counts = _rank_sum_counts(np.arange(1, n + m + 1), n)
    out = np.zeros(n * m + 1)
    out[sums - n * (n + 1) // 2] = counts / counts.sum()
    return out


def jonckheere(samples: Sequence[ArrayLike], seed: int = 0, method: str | None = None) -> OrderedTest:
    """Jonckheere-Terpstra test of a steady decline along the order of `samples` (group 0 first).

    The statistic J counts the pairs (x in an earlier group, y in a later one) with x > y, ties 1/2;
    p = P(J >= observed) when every assignment of the pooled values to groups of these sizes is
    equally likely (no difference between the groups). Without ties p is exact: J is the sum over
    groups of the Mann-Whitney U of the group against all later ones, independent under that null,
    so its distribution is their convolution. With ties: the conditional distribution, counted over
    every assignment while there are at most ASSIGNMENT_LIMIT, else a permutation test of
    PERMUTATIONS resamples seeded by `seed`. `method` forces EXACT_TIES or PERMUTATION (for tests)."""
    groups = [np.asarray(g, float) for g in samples]
    if len(groups) < 2 or any(len(g) == 0 for g in groups):
        raise ValueError(f"Jonckheere-Terpstra needs 2 or more non-empty groups, got sizes {[len(g) for g in groups]}")
    sizes = [len(g) for g in groups]
    pooled = np.concatenate(groups)
    labels = np.repeat(np.arange(len(groups)), sizes)
    beats = (pooled[:, None] > pooled[None, :]) + 0.5 * (pooled[:, None] == pooled[None, :])

    def statistic(lab: np.ndarray) -> np.ndarray:
        earlier = lab[..., :, None] < lab[..., None, :]
        return (earlier * beats).sum(axis=(-2, -1))

    observed = float(statistic(labels))
    if method is None and len(np.unique(pooled)) == len(pooled):
        dist = np.ones(1)
        for i, n in enumerate(sizes[:-1]):
            dist = np.convolve(dist, _mann_whitney_null(n, sum(sizes[i + 1 :])))
        p = float(dist[int(round(observed)) :].sum())
        return OrderedTest(observed, min(1.0, p), EXACT)
    p, method = _upper_tail(statistic, observed, sizes, seed, method)
    return OrderedTest(observed, p, method)


def midpoint_test(
    low: ArrayLike, middle: ArrayLike, high: ArrayLike, seed: int = 0, method: str | None = None
) -> OrderedTest:
    """Does the middle group lie above the midpoint of the two outer ones? A permutation test of the
    contrast of mean pooled ranks T = mean rank(middle) - (mean rank(low) + mean rank(high)) / 2
    (midranks for ties), one-sided: p = P(T >= observed) when every assignment of the pooled values to
    groups of these sizes is equally likely.

    A steady decline puts the middle group at the midpoint (T near 0); a step between the middle
    and the high group puts it with the low one (T > 0). With equal outer sizes T rises with the
    middle group's rank sum alone, so p is the exact (conditional on ties) one-sided rank-sum test of
    the middle group against the outer two pooled; otherwise the assignments are counted in full
    while at most ASSIGNMENT_LIMIT, else permuted (PERMUTATIONS resamples seeded by `seed`)."""
    groups = [np.asarray(g, float) for g in (low, middle, high)]
    if any(len(g) == 0 for g in groups):
        raise ValueError(f"the midpoint test needs a value in each group, got sizes {[len(g) for g in groups]}")
    sizes = [len(g) for g in groups]
    pooled = np.concatenate(groups)
    ranks = _scipy.rankdata(pooled)
    labels = np.repeat(np.arange(3), sizes)
    weights = np.array([-0.5 / sizes[0], 1.0 / sizes[1], -0.5 / sizes[2]])

    def statistic(lab: np.ndarray) -> np.ndarray:
        return (weights[lab] * ranks).sum(axis=-1)

    observed = float(statistic(labels))
    if method is None and sizes[0] == sizes[2]:
        doubled = np.rint(2 * ranks).astype(np.int64)
        sums, counts = _rank_sum_counts(doubled, sizes[1])
        p = counts[sums >= int(doubled[labels == 1].sum())].sum() / counts.sum()
        exact = EXACT if len(np.unique(pooled)) == len(pooled) else EXACT_TIES
        return OrderedTest(observed, float(p), exact)
    p, method = _upper_tail(statistic, observed, sizes, seed, method)
    return OrderedTest(observed, p, method)


def common_language_difference(
    a1: ArrayLike, b1: ArrayLike, a2: ArrayLike, b2: ArrayLike, rng: np.random.Generator, resamples: int = 10000
) -> Estimate:
    """CL(a1 over b1) - CL(a2 over b2) with a 95% percentile-bootstrap interval that resamples each
    of the four samples on its own (independent runs); n is the smallest sample. NaN interval with
    fewer than 2 values in a sample."""
    samples = [np.asarray(s, float) for s in (a1, b1, a2, b2)]
    value = float(_common_language(samples[0], samples[1]) - _common_language(samples[2], samples[3]))
    n = min(len(s) for s in samples)
    if n < 2:
        return Estimate(value, float("nan"), float("nan"), n)
    diffs = np.empty(resamples)
    chunk = max(1, 2_000_000 // max(len(samples[0]) * len(samples[1]), len(samples[2]) * len(samples[3])))
    for start in range(0, resamples, chunk):
        k = min(chunk, resamples - start)
        drawn = [s[rng.integers(0, len(s), (k, len(s)))] for s in samples]
        diffs[start : start + k] = _common_language(drawn[0], drawn[1]) - _common_language(drawn[2], drawn[3])
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(diffs, [tail, 100 - tail])
    return Estimate(value, float(low), float(high), n)


class Limits(NamedTuple):
    low: float
    high: float
    below: int  # values under `low` (including non-positive values on a log axis)
    above: int  # values over `high`
    largest: float


def robust_limits(values, log: bool = True, fence: float = 3.0) -> Limits:
    """Axis limits that one blown-up value cannot stretch, and a count of what falls outside.

    Limits are the extreme values unless they lie beyond `fence` interquartile
    ranges outside the quartiles (in log10 space on a log axis); then the fence
    is the limit and the values past it are counted, to be said on the plot.
    """
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if log:
        nonpositive = int(np.sum(v <= 0))
        v = v[v > 0]
    else:
        nonpositive = 0
    if len(v) == 0:
        return Limits(np.nan, np.nan, nonpositive, 0, np.nan)
    t = np.log10(v) if log else v
    q1, q3 = np.percentile(t, [25, 75])
    spread = max(q3 - q1, 0.02 if log else 1e-12)
    low, high = max(t.min(), q1 - fence * spread), min(t.max(), q3 + fence * spread)
    pad = 0.05 * max(high - low, 0.02 if log else 1e-12)
    below = nonpositive + int(np.sum(t < low))
    above = int(np.sum(t > high))
    low, high = low - pad, high + pad
    if log:
        low, high = 10**low, 10**high
    return Limits(float(low), float(high), below, above, float(v.max()))
