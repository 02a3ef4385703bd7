"""A study's runs as tables: the paper's table, the tests, specialisation (per variant and per run)
and faults. Reported fitness is the non-developmental (static) fitness per environment, as in the paper."""

from __future__ import annotations

import itertools
import math

import numpy as np

from .. import stats
from .format import Table
from .paper import PAPER_MAX, PAPER_MIN, PAPER_PAIRS, REVERSE_PAIR, paper_shift
from .results import Results

POWER_TRIALS = 2000
CL_RESAMPLES = 10000  # bootstrap resamples of each test's common-language effect size


def fitness_table(results: Results, rng: np.random.Generator, resamples: int) -> Table:
    """The paper's table: per treatment and E, the median over runs of the run champion's worst- (and
    best-) environment static fitness, each with a 95% bootstrap interval; the paper's numbers beside,
    and a sign test of our runs against the paper's median worst environment (how many fall below
    it, and the two-sided exact p that a distribution with the paper's median would give that).
    The paper's columns are empty for a task other than the published quadruped."""
    columns = [
        "E",
        "treatment",
        "runs",
        "median_min",
        "min_ci_low",
        "min_ci_high",
        "std_min",
        "paper_median_min",
        "paper_spread_min",
        "below_paper_min",
        "sign_test_p",
        "median_max",
        "max_ci_low",
        "max_ci_high",
        "std_max",
        "paper_median_max",
        "paper_spread_max",
    ]
    rows = []
    published = results.task.published
    for e in results.study.envs:
        for v in results.variants:
            g = results.groups[(v, e)]
            lo = stats.median_ci(g.min_fitness, rng, resamples)
            hi = stats.median_ci(g.max_fitness, rng, resamples)
            paper_min = PAPER_MIN.get((v.name, e), (math.nan, math.nan)) if published else (math.nan, math.nan)
            paper_max = PAPER_MAX.get((v.name, e), (math.nan, math.nan)) if published else (math.nan, math.nan)
            sign = stats.sign_test(g.min_fitness, paper_min[0])
            rows.append(
                [
                    e,
                    v.name,
                    g.runs,
                    lo.value,
                    lo.low,
                    lo.high,
                    _std(g.min_fitness),
                    *paper_min,
                    sign.below if sign.n else math.nan,
                    sign.p,
                    hi.value,
                    hi.low,
                    hi.high,
                    _std(g.max_fitness),
                    *paper_max,
                ]
            )
    return Table(columns, rows)


def _std(x: np.ndarray) -> float:
    return float(np.std(x, ddof=1)) if len(x) >= 2 else math.nan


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


#: the columns of `tests_table`, in order (tests.csv)
TESTS_COLUMNS = (
    "E",
    "family",
    "a",
    "b",
    "n_a",
    "n_b",
    "median_min_a",
    "median_min_b",
    "U",
    "p",
    "method",
    "p_bonferroni",
    "pairs",
    "common_language",
    "cl_low",
    "cl_high",
    "rank_biserial",
    "paper_shift",
    "power_at_paper_effect",
)


def tests_table(results: Results) -> Table:
    """Mann-Whitney U on the run champions' minimum fitness at each E, in the families of
    `test_families`, Bonferroni within each; the p-value's method (exact, or a permutation test:
    `stats.mann_whitney`); the common-language effect size with a 95% bootstrap interval (is the
    paper's effect inside it?); and each test's power to see the paper's own effect for that pair
    (`paper_shift`) at its sample sizes and corrected level, none where the paper gives none (and on
    any task but the published quadruped)."""
    columns = list(TESTS_COLUMNS)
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
                cl_low, cl_high = stats.common_language_ci(a, b, np.random.default_rng(0), CL_RESAMPLES)
                rows.append(
                    [
                        e,
                        family,
                        c.a,
                        c.b,
                        c.n_a,
                        c.n_b,
                        c.median_a,
                        c.median_b,
                        c.u,
                        c.p,
                        c.method,
                        c.p_bonferroni,
                        len(comparisons),
                        c.common_language,
                        cl_low,
                        cl_high,
                        c.rank_biserial,
                        shift,
                        power,
                    ]
                )
    return Table(columns, rows)


def specialisation_table(results: Results, stand_still: float) -> Table:
    """When generational champions forget: per variant and E, how many runs' champions were ever, and
    are at the end, specialists (worst-environment static fitness below standing still: doing worse
    somewhere than not moving at all), from which generation, for what share of the run, and how low
    their worst environment went; and whether the search is still going: how many runs end with a
    collapsed population (P copies of one genome) and the median of distinct genomes at the end.
    Generations are the variant's own (DC runs half as many)."""
    columns = [
        "E",
        "treatment",
        "runs",
        "generations",
        "specialists_at_end",
        "ever_specialists",
        "recovered",
        "median_first_generation",
        "median_share_of_run",
        "median_lowest_min",
        "collapsed_at_end",
        "median_distinct_genomes",
    ]
    rows = []
    for e in results.study.envs:
        for v in results.variants:
            g = results.groups[(v, e)]
            if g.runs == 0:
                rows.append([e, v.name, 0, math.nan, 0, 0, 0, math.nan, math.nan, math.nan, math.nan, math.nan])
                continue
            worst = g.column("fitness_min")  # (runs, generations)
            below = worst < stand_still
            ever = below.any(axis=1)
            first = np.argmax(below, axis=1)[ever]
            rows.append(
                [
                    e,
                    v.name,
                    g.runs,
                    worst.shape[1],
                    int(below[:, -1].sum()),
                    int(ever.sum()),
                    int((ever & ~below[:, -1]).sum()),
                    float(np.median(first)) if len(first) else math.nan,
                    float(np.median(below.mean(axis=1))),
                    float(np.median(worst.min(axis=1))),
                    int((g.distinct == 1).sum()) if g.distinct_genomes else math.nan,
                    float(np.median(g.distinct)),
                ]
            )
    return Table(columns, rows)


def runs_table(results: Results, stand_still: float) -> Table:
    """Every finished run, one row: its generation-0 and final champions' worst and best environment,
    the lowest worst environment its champions reached and when, how many of its generations had a
    specialist champion (below standing still), whether it ends as one and since which generation
    that has held without a break (when it settled), its compression at the start and the end, and
    how many distinct genomes its final population holds (1: P copies of one genome, which one-weight
    mutations of it have stopped improving)."""
    columns = [
        "E",
        "treatment",
        "seed",
        "generations",
        "first_min",
        "first_max",
        "champion_min",
        "champion_max",
        "lowest_min",
        "lowest_min_generation",
        "specialist_generations",
        "specialist_at_end",
        "settled_generation",
        "first_compression",
        "last_compression",
        "distinct_genomes",
    ]
    rows = []
    for e in results.study.envs:
        for v in results.variants:
            g = results.groups[(v, e)]
            for seed, fitness, t, n_distinct in zip(g.seeds, g.champion_fitness, g.tables, g.distinct):
                worst = np.asarray(t["fitness_min"], dtype=float)
                below = worst < stand_still
                switches = np.flatnonzero(below != below[-1])  # generations not in the end state
                compression = np.asarray(t["compression"], dtype=float)
                rows.append(
                    [
                        e,
                        v.name,
                        seed,
                        len(worst),
                        float(worst[0]),
                        float(t["fitness_max"][0]),
                        float(fitness.min()),
                        float(fitness.max()),
                        float(worst.min()),
                        int(worst.argmin()),
                        int(below.sum()),
                        bool(below[-1]),
                        int(switches[-1] + 1) if len(switches) else 0,
                        float(compression[0]),
                        float(compression[-1]),
                        n_distinct if math.isnan(n_distinct) else int(n_distinct),
                    ]
                )
    return Table(columns, rows)


def faults_table(results: Results) -> Table:
    """Faulted simulations (the simulator stopped a blown-up world and scored it 0) per treatment and E."""
    columns = [
        "E",
        "treatment",
        "runs",
        "evaluations",
        "faulted_evaluations",
        "runs_with_faults",
        "champions_with_faults",
    ]
    rows = []
    for e in results.study.envs:
        for v in results.variants:
            g = results.groups[(v, e)]
            faults = [int(tab["faults"].sum()) for tab in g.tables]
            evaluations = sum(int(tab["evaluations"][-1]) for tab in g.tables)
            rows.append(
                [e, v.name, g.runs, evaluations, sum(faults), sum(f > 0 for f in faults), sum(g.champion_faulted)]
            )
    return Table(columns, rows)
