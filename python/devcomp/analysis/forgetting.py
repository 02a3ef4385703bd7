"""When generational champions forget, per variant (`specialisation_table`) and per run
(`runs_table`): a champion is a specialist while its worst-environment static fitness is below
the zero controller's score in its own worst environment (`Results.specialist_line`): it then does
worse somewhere than not moving at all, and the zero controller itself is none. Each column is
declared once (`analysis.columns`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..study.model import Variant
from .columns import ENVS, RUN_COUNT, VARIANT, WORDED_ABOVE, Column, Columns
from .format import Table
from .results import Group, Results


@dataclass(frozen=True)
class _Variant:
    """A row of the specialisation table: one variant at one E, its runs' champions read against
    standing still."""

    e: int
    v: Variant
    g: Group
    worst: np.ndarray  # (runs, generations) the champions' worst environment
    below: np.ndarray  # (runs, generations) a specialist

    @property
    def ever(self) -> np.ndarray:
        return np.any(self.below, axis=1)

    @property
    def first(self) -> np.ndarray:
        """The first specialist generation of each run that had one."""
        return np.argmax(self.below, axis=1)[self.ever]


SPECIALISATION = Columns(
    "specialisation",
    "per E and treatment, over the generational champions: runs that end as, and that ever were, specialists "
    "(worst environment below standing still), runs that recovered, the median first generation as one, the "
    "median share of the run as one, the median lowest worst-environment fitness; runs whose final population "
    "collapsed to one genome, and the median of distinct genomes at the end",
    (
        ENVS,
        VARIANT,
        RUN_COUNT,
        Column(
            "generations", "the generations a run of the variant has (DC runs half as many)", lambda r: r.worst.shape[1]
        ),
        Column(
            "specialists_at_end",
            "runs whose final generational champion is a specialist",
            lambda r: int(r.below[:, -1].sum()),
            0,
            "runs whose champion is one at the end",
        ),
        Column(
            "ever_specialists",
            "runs whose generational champion ever was one",
            lambda r: int(r.ever.sum()),
            0,
            "runs whose champion ever was one",
        ),
        Column(
            "recovered",
            "runs whose champion was one and is no longer at the end",
            lambda r: int((r.ever & ~r.below[:, -1]).sum()),
            0,
            "runs that were and are no longer (`recovered`)",
        ),
        Column(
            "median_first_generation",
            "median over the runs that had one of their first specialist generation",
            lambda r: float(np.median(r.first)) if len(r.first) else math.nan,
            words="the median first generation of those that were (the treatment's own generations)",
        ),
        Column(
            "median_share_of_run",
            "median over runs of the share of their generations with a specialist champion",
            lambda r: float(np.median(r.below.mean(axis=1))),
            words="the median share of a run's generations spent as one",
        ),
        Column(
            "median_lowest_min",
            "median over runs of the lowest worst-environment fitness their champions reached",
            lambda r: float(np.median(r.worst.min(axis=1))),
            words="the median lowest worst-environment fitness a champion reached",
        ),
        Column(
            "collapsed_at_end",
            "runs whose final population is P copies of one genome (empty without run directories)",
            lambda r: int((r.g.distinct == 1).sum()) if r.g.distinct_genomes else math.nan,
        ),
        Column(
            "median_distinct_genomes",
            "median over runs of the distinct genomes in the final population",
            lambda r: float(np.median(r.g.distinct)),
        ),
    ),
)


def specialisation_table(results: Results, stand_still: float | None = None) -> Table:
    """When generational champions forget: per variant and E, how many runs' champions were ever, and
    are at the end, specialists (worst-environment static fitness below `stand_still`, by default
    `results.specialist_line`), from which generation, for what share of the run, and how low their
    worst environment went; and whether the search is still going: how many runs end with a
    collapsed population (P copies of one genome) and the median of distinct genomes at the end.
    Generations are the variant's own (DC runs half as many)."""
    line = results.specialist_line if stand_still is None else stand_still
    rows = []
    for e in results.study.envs:
        for v in results.variants:
            g = results.groups[(v, e)]
            if g.runs == 0:
                none = np.zeros((0, 0))
                rows.append(SPECIALISATION.empty_row(_Variant(e, v, g, none, none < line)))
                continue
            worst = g.column("fitness_min")
            rows.append(SPECIALISATION.row(_Variant(e, v, g, worst, worst < line)))
    return SPECIALISATION.table(rows)


@dataclass(frozen=True)
class _Run:
    """A row of the runs table: one finished run, its generations read against standing still."""

    e: int
    v: Variant
    seed: int
    fitness: np.ndarray  # (E,) the run champion's static fitness
    table: np.ndarray  # its generations.csv
    distinct: float  # the distinct genomes of its final population (NaN: unknown)
    stand_still: float

    @property
    def worst(self) -> np.ndarray:
        return np.asarray(self.table["fitness_min"], dtype=float)

    @property
    def below(self) -> np.ndarray:
        return self.worst < self.stand_still

    @property
    def compression(self) -> np.ndarray:
        return np.asarray(self.table["compression"], dtype=float)

    @property
    def settled(self) -> int:
        """The generation from which the run's end state (specialist or not) has held without a break."""
        below = self.below
        switches = np.flatnonzero(below != below[-1])  # generations not in the end state
        return int(switches[-1] + 1) if len(switches) else 0


RUNS = Columns(
    "runs",
    "one row per finished run: its generation-0 and final champions' worst and best environment, the lowest "
    "worst environment and its generation, the generations with a specialist champion, whether it ends as one "
    "and the generation from which that has held without a break (`settled_generation`: when it forgot, or "
    "recovered, for good), compression at the start and the end, and the distinct genomes in its final "
    "population (`checkpoint.npz`; 1 means P copies of one genome)",
    (
        ENVS,
        VARIANT,
        Column("seed", "the run's seed", lambda r: r.seed),
        Column("generations", "the generations the run has", lambda r: len(r.worst)),
        Column(
            "first_min",
            "the generation-0 champion's worst-environment static fitness",
            lambda r: float(r.worst[0]),
            words="the generation-0 and final champions' worst and best environment",
        ),
        Column("first_max", "its best environment", lambda r: float(r.table["fitness_max"][0]), words=WORDED_ABOVE),
        Column(
            "champion_min", "the run champion's worst environment", lambda r: float(r.fitness.min()), words=WORDED_ABOVE
        ),
        Column("champion_max", "its best environment", lambda r: float(r.fitness.max()), words=WORDED_ABOVE),
        Column(
            "lowest_min",
            "the lowest worst environment of the run's generational champions",
            lambda r: float(r.worst.min()),
            words="the lowest worst environment and its generation",
        ),
        Column(
            "lowest_min_generation",
            "the generation of `lowest_min`",
            lambda r: int(r.worst.argmin()),
            words=WORDED_ABOVE,
        ),
        Column(
            "specialist_generations",
            "the generations whose champion is a specialist",
            lambda r: int(r.below.sum()),
            words="the generations spent as a specialist",
        ),
        Column("specialist_at_end", "whether the final champion is one", lambda r: bool(r.below[-1])),
        Column(
            "settled_generation",
            "the generation from which `specialist_at_end` has held without a break",
            lambda r: r.settled,
        ),
        Column(
            "first_compression",
            "the generation-0 champion's compression (NaN for a treatment that does not develop)",
            lambda r: float(r.compression[0]),
            words="the compression at the start and the end",
        ),
        Column(
            "last_compression",
            "the final champion's compression",
            lambda r: float(r.compression[-1]),
            words=WORDED_ABOVE,
        ),
        Column(
            "distinct_genomes",
            "the distinct genomes in the final population (empty without run directories)",
            lambda r: r.distinct if math.isnan(r.distinct) else int(r.distinct),
        ),
    ),
)


def runs_table(results: Results, stand_still: float | None = None) -> Table:
    """Every finished run, one row: its generation-0 and final champions' worst and best environment,
    the lowest worst environment its champions reached and when, how many of its generations had a
    specialist champion (below `stand_still`, by default `results.specialist_line`), whether it ends as
    one and since which generation that has held without a break (when it settled), its compression
    at the start and the end, and how many distinct genomes its final population holds (1: P copies
    of one genome, which one-weight mutations of it have stopped improving)."""
    line = results.specialist_line if stand_still is None else stand_still
    rows = []
    for e in results.study.envs:
        for v in results.variants:
            g = results.groups[(v, e)]
            for seed, fitness, t, n_distinct in zip(g.seeds, g.champion_fitness, g.tables, g.distinct):
                rows.append(RUNS.row(_Run(e, v, seed, fitness, t, n_distinct, line)))
    return RUNS.table(rows)
