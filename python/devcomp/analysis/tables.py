"""The paper's table, the tests and faults of a study's runs, each column declared once
(`analysis.columns`). Reported fitness is the non-developmental (static) fitness per environment, as
in the paper."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .. import stats
from ..study.model import Variant
from .columns import ENVS, RUN_COUNT, VARIANT, Column, Columns
from .format import Table
from .paper import PAPER_MAX, PAPER_MIN, PAPER_PAIRS, REVERSE_PAIR, paper_shift
from .results import Group, Results

POWER_TRIALS = 2000
CL_RESAMPLES = 10000  # bootstrap resamples of each test's common-language effect size


@dataclass(frozen=True)
class _Fitness:
    """A row of the paper's table: one variant at one E, its medians and tests computed."""

    e: int
    v: Variant
    g: Group
    low: stats.Estimate  # the median of the run champions' minimum fitness, with its interval
    high: stats.Estimate  # ... of their maximum
    paper_min: tuple[float, float]  # the paper's median and spread (NaN: none)
    paper_max: tuple[float, float]
    sign: stats.SignTest  # our minima against the paper's median


def _std(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if len(x) >= 2 else math.nan


FITNESS = Columns(
    "table",
    "per E and treatment: runs; median over runs of the run champion's minimum (worst-environment) static fitness "
    "with a 95% bootstrap interval and the standard deviation; the paper's value and spread; how many of our runs "
    "fall below the paper's median and the exact two-sided sign-test p that a distribution with the paper's median "
    "gives that (`below_paper_min`, `sign_test_p`); the same for the maximum (the paper gives it for DC at E = 2 "
    "only)",
    (
        ENVS,
        VARIANT,
        RUN_COUNT,
        Column(
            "median_min",
            "median over runs of the run champion's worst-environment (minimum) static fitness",
            lambda r: r.low.value,
        ),
        Column("min_ci_low", "low end of `median_min`'s 95% percentile-bootstrap interval", lambda r: r.low.low),
        Column("min_ci_high", "high end of that interval", lambda r: r.low.high),
        Column(
            "std_min",
            "standard deviation over runs of the run champions' minimum fitness",
            lambda r: _std(r.g.min_fitness),
        ),
        Column(
            "paper_median_min",
            "the paper's median minimum fitness for the treatment at this E (empty beside another task)",
            lambda r: r.paper_min[0],
        ),
        Column(
            "paper_spread_min",
            "the paper's +/- beside it (it reads like a standard deviation)",
            lambda r: r.paper_min[1],
        ),
        Column(
            "below_paper_min",
            "runs whose champion's minimum fitness is below `paper_median_min`",
            lambda r: r.sign.below if r.sign.n else math.nan,
        ),
        Column(
            "sign_test_p",
            "two-sided exact sign-test p of `below_paper_min`, were the paper's median ours",
            lambda r: r.sign.p,
        ),
        Column(
            "median_max",
            "median over runs of the run champion's best-environment (maximum) static fitness",
            lambda r: r.high.value,
        ),
        Column("max_ci_low", "low end of `median_max`'s 95% percentile-bootstrap interval", lambda r: r.high.low),
        Column("max_ci_high", "high end of that interval", lambda r: r.high.high),
        Column(
            "std_max",
            "standard deviation over runs of the run champions' maximum fitness",
            lambda r: _std(r.g.max_fitness),
        ),
        Column(
            "paper_median_max",
            "the paper's median maximum fitness (DC at E = 2 only; empty beside another task)",
            lambda r: r.paper_max[0],
        ),
        Column("paper_spread_max", "the paper's standard deviation beside it", lambda r: r.paper_max[1]),
    ),
)


def fitness_table(results: Results, rng: np.random.Generator, resamples: int) -> Table:
    """The paper's table: per treatment and E, the median over runs of the run champion's worst- (and
    best-) environment static fitness, each with a 95% bootstrap interval; the paper's numbers beside,
    and a sign test of our runs against the paper's median worst environment (how many fall below
    it, and the two-sided exact p that a distribution with the paper's median would give that).
    The paper's columns are empty for a task other than the published quadruped."""
    rows = []
    published = results.task.published
    none = (math.nan, math.nan)
    for e in results.study.envs:
        for v in results.variants:
            g = results.groups[(v, e)]
            low = stats.median_ci(g.min_fitness, rng, resamples)
            high = stats.median_ci(g.max_fitness, rng, resamples)
            paper_min = PAPER_MIN.get((v.name, e), none) if published else none
            paper_max = PAPER_MAX.get((v.name, e), none) if published else none
            sign = stats.sign_test(g.min_fitness, paper_min[0])
            rows.append(FITNESS.row(_Fitness(e, v, g, low, high, paper_min, paper_max, sign)))
    return FITNESS.table(rows)


def test_families(names: list[str]) -> list[tuple[str, list[tuple[str, str]]]]:
    """The families of tests among the variants `names` (in report order) at one E, each
    Bonferroni-corrected on its own: the paper's 3 pairs; DC against reverse DC, planned alone;
    every other pair (other methods, other treatments), one exploratory family."""
    present = set(names)
    paper = [p for p in PAPER_PAIRS if set(p) <= present]
    reverse = [REVERSE_PAIR] if set(REVERSE_PAIR) <= present else []
    taken = {frozenset(p) for p in paper + reverse}
    other = [p for p in itertools.combinations(names, 2) if frozenset(p) not in taken]
    return [(f, pairs) for f, pairs in (("paper", paper), ("dc-reverse", reverse), ("other", other)) if pairs]


@dataclass(frozen=True)
class _Test:
    """A row of the tests: one pair at one E, in its family."""

    e: int
    family: str
    c: stats.Comparison
    pairs: int  # the tests of its family, Bonferroni-corrected over
    cl: tuple[float, float]  # the common-language effect size's 95% bootstrap interval
    shift: float  # the paper's effect for the pair (NaN: none)
    power: float


TESTS = Columns(
    "tests",
    "Mann-Whitney U (two-sided) on the run champions' minimum fitness, every pair of treatments at each E: U, p, "
    "Bonferroni p, the number of pairs corrected over, effect sizes (CL with a 95% interval, r), power at the "
    "paper's effect",
    (
        ENVS,
        Column(
            "family",
            "the family of tests Bonferroni-corrected together: `paper` (its 3 pairs), `dc-reverse` or `other`",
            lambda r: r.family,
        ),
        Column("a", "the first variant of the pair", lambda r: r.c.a),
        Column("b", "the second", lambda r: r.c.b),
        Column("n_a", "finished runs of `a`", lambda r: r.c.n_a),
        Column("n_b", "finished runs of `b`", lambda r: r.c.n_b),
        Column("median_min_a", "median of `a`'s run champions' minimum fitness", lambda r: r.c.median_a),
        Column("median_min_b", "the same of `b`", lambda r: r.c.median_b),
        Column(
            "U", "Mann-Whitney U of `a`: pairs of runs in which `a`'s beats `b`'s, ties counting 1/2", lambda r: r.c.u
        ),
        Column("p", "two-sided p, uncorrected", lambda r: r.c.p),
        Column(
            "method",
            "how `p` was found: `exact` (no ties), `exact, conditional on ties`, or a seeded `permutation` test",
            lambda r: r.c.method,
        ),
        Column("p_bonferroni", "`p` times the tests of the family, at most 1", lambda r: r.c.p_bonferroni),
        Column("pairs", "the tests of the family", lambda r: r.pairs),
        Column(
            "common_language",
            "CL = U / (n_a n_b): the chance that a run of `a` beats one of `b`",
            lambda r: r.c.common_language,
        ),
        Column("cl_low", "low end of CL's 95% percentile-bootstrap interval", lambda r: r.cl[0]),
        Column("cl_high", "high end of it", lambda r: r.cl[1]),
        Column("rank_biserial", "r = 2 CL - 1", lambda r: r.c.rank_biserial),
        Column(
            "paper_shift",
            "the paper's effect of `a` over `b`, in pooled standard deviations (empty where it gives none)",
            lambda r: r.shift,
        ),
        Column(
            "power_at_paper_effect",
            "the chance that this test, at its sample sizes and corrected level, finds `paper_shift`",
            lambda r: r.power,
        ),
    ),
)


def tests_table(results: Results) -> Table:
    """Mann-Whitney U on the run champions' minimum fitness at each E, in the families of
    `test_families`, Bonferroni within each; the p-value's method (exact, or a permutation test:
    `stats.mann_whitney`); the common-language effect size with a 95% bootstrap interval (is the
    paper's effect inside it?); and each test's power to see the paper's own effect for that pair
    (`paper_shift`) at its sample sizes and corrected level, none where the paper gives none (and on
    any task but the published quadruped)."""
    rows = []
    published = results.task.published
    for e in results.study.envs:
        samples = {v.name: results.groups[(v, e)].min_fitness for v in results.variants}
        tested = [n for n in samples if len(samples[n]) >= 2]
        for family, pairs in test_families(tested):
            comparisons = stats.pairwise(samples, tested, pairs)
            level = 0.05 / len(comparisons)
            for c in comparisons:
                shift = paper_shift(e, c.a, c.b) if published else math.nan
                # a fixed stream: a row's power depends only on its effect, sizes and level
                power = (
                    math.nan
                    if math.isnan(shift)
                    else stats.power(shift, c.n_a, level, np.random.default_rng(0), POWER_TRIALS, n_b=c.n_b)
                )
                # a fixed stream too: a row's interval depends only on its two samples
                a, b = samples[c.a], samples[c.b]
                cl = stats.common_language_ci(a, b, np.random.default_rng(0), CL_RESAMPLES)
                rows.append(TESTS.row(_Test(e, family, c, len(comparisons), cl, shift, power)))
    return TESTS.table(rows)


@dataclass(frozen=True)
class _Faults:
    """A row of the faults table: one variant at one E."""

    e: int
    v: Variant
    g: Group

    @property
    def faults(self) -> list[int]:
        return [int(tab["faults"].sum()) for tab in self.g.tables]


FAULTS = Columns(
    "faults",
    "per E and treatment: faulted evaluations, runs with any fault, run champions with a faulted simulation",
    (
        ENVS,
        VARIANT,
        RUN_COUNT,
        Column(
            "evaluations",
            "evaluations over the runs, reused results counted",
            lambda r: sum(int(tab["evaluations"][-1]) for tab in r.g.tables),
        ),
        Column("faulted_evaluations", "evaluations with a faulted simulation (scored 0)", lambda r: sum(r.faults)),
        Column("runs_with_faults", "runs with any faulted evaluation", lambda r: sum(f > 0 for f in r.faults)),
        Column("champions_with_faults", "run champions with a faulted simulation", lambda r: sum(r.g.champion_faulted)),
    ),
)


def faults_table(results: Results) -> Table:
    """Faulted simulations (the simulator stopped a blown-up world and scored it 0) per treatment and E."""
    rows = [FAULTS.row(_Faults(e, v, results.groups[(v, e)])) for e in results.study.envs for v in results.variants]
    return FAULTS.table(rows)
