"""Drift: what mutation alone does to a champion's compression, the null model its trajectory is
read against.

A champion's compression (the distance between the ends of its development) changes as its
lineage takes mutations. Without selection the published operator still shrinks it: a weight is
multiplied by 1 + N(0, 1), and E log|1 + Z| < 0. So "compression fell" means something only
beside what the same number of mutations does to the same genome with no selection at all.

How many mutations a lineage took between two generations is not in the run files (only the
champions are), so it is bracketed: `lineage_mutations` gives lower bounds (champion changes,
changed sheets, weights that differ at the end) and an upper one (every weight difference between
consecutive champions, summed); `verdict` states a direction only where drift at both ends of the
bracket agrees. Drift starts from the lineage's generation-0 champion (`drift`), or, where a run's
last champion descends from another generation-0 genome, one not on record, from fresh draws of the
initial distribution (`drift_from_random`).
"""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np

from . import mutation as mutation_mod, tasks
from .evolution.engine import initial_genomes
from .treatments import make_treatment

CONFIDENCE = 0.95


class Drift(NamedTuple):
    """Compression after `mutations` neutral mutations of one start genome, over many lineages."""

    start: float  # the start genome's compression
    mutations: int
    mean: float
    low: float  # the central 95% of lineages
    high: float

    @property
    def fall(self) -> float:
        """The mean fall from the start (positive: compression shrinks)."""
        return self.start - self.mean


def drift(
    treatment: str,
    envs: int,
    start: np.ndarray,
    mutations: int,
    mutation: str | None = None,
    lineages: int = 2000,
    seed: int = 0,
    task: str = tasks.DEFAULT,
) -> Drift:
    """`lineages` independent lineages from the genome `start` (S sheets of `task`'s controller
    shape: (S, 5, 8) on the quadruped), each taking `mutations` mutations of the run's operator
    (`mutation`; None: the treatment's own), with no selection."""
    _check_count(mutations)
    t, steps = _from_start(treatment, envs, start, mutations, mutation, lineages, seed, task)
    start_compression = float(t.compression(np.asarray(start, dtype=float)))
    return _summary(t, steps, start_compression, mutations)


def drift_from_random(
    treatment: str,
    envs: int,
    mutations: int,
    mutation: str | None = None,
    lineages: int = 4000,
    seed: int = 0,
    task: str = tasks.DEFAULT,
) -> Drift:
    """`drift` for a lineage whose start is not on record: one that took a run's champion over from
    another generation-0 genome, of which only the champions are saved. Its null starts where every
    lineage of a run starts, `lineages` independent draws of the initial distribution; `start` is
    their mean compression."""
    _check_count(mutations)
    t, steps = random_lineages(treatment, envs, mutations, mutation, lineages, seed, task)
    first = next(steps)
    return _summary(t, itertools.chain([first], steps), float(np.mean(t.compression(first))), mutations)


def random_lineages(treatment, envs, mutations, mutation, lineages, seed, task=tasks.DEFAULT):
    """The treatment, and `lineages` fresh draws of the initial distribution (each its own
    lineage) after 0, 1, ..., `mutations` neutral mutations of the run's operator (`mutation`;
    None: the treatment's own)."""
    t = make_treatment(treatment, envs, task)
    rng = np.random.default_rng(seed)
    first = initial_genomes(rng, lineages, t.sheets, t.sheet_shape)
    return t, _steps(t, first, mutation, rng, mutations)


def _check_count(mutations: int) -> None:
    if mutations < 0:
        raise ValueError(f"mutations must be at least 0, got {mutations}")


def _summary(t, steps, start_compression: float, mutations: int) -> Drift:
    """The mean and central share of the lineages' compression after the last of `steps`."""
    genomes = deque(steps, maxlen=1)[0]  # only the last generation counts: keep one at a time
    values = np.asarray(t.compression(genomes), dtype=float)
    tail = 100 * (1 - CONFIDENCE) / 2
    low, high = np.percentile(values, [tail, 100 - tail])
    return Drift(start_compression, mutations, float(np.mean(values)), float(low), float(high))


def drift_curve(
    treatment: str,
    envs: int,
    start: np.ndarray,
    counts,
    mutation: str | None = None,
    lineages: int = 2000,
    seed: int = 0,
    task: str = tasks.DEFAULT,
) -> np.ndarray:
    """`drift(...).mean` at each mutation count of `counts`, from one pass of the same lineages:
    equal to calling `drift` once per count with the same `lineages` and `seed`."""
    counts = np.asarray(counts, dtype=int)
    if np.any(counts < 0):
        raise ValueError(f"mutation counts must be at least 0, got {counts.min()}")
    t, steps = _from_start(treatment, envs, start, int(counts.max(initial=0)), mutation, lineages, seed, task)
    wanted = set(counts.tolist())
    # compression only where asked: a lineage's counts are a few of the steps
    means = {m: float(np.mean(t.compression(genomes))) for m, genomes in enumerate(steps) if m in wanted}
    return np.array([means[m] for m in counts.tolist()])


def _from_start(treatment, envs, start, mutations, mutation, lineages, seed, task):
    """The treatment, and `lineages` copies of the genome `start` after 0, 1, ..., `mutations`
    neutral mutations of the run's operator: what `drift` and `drift_curve` both read."""
    t = make_treatment(treatment, envs, task)
    start = np.asarray(start, dtype=float)
    if start.shape != t.genome_shape:
        raise ValueError(
            f"start should be one genome of shape {t.genome_shape} for {treatment} on task {t.task.name}, "
            f"got {start.shape}"
        )
    first = np.repeat(start[None], lineages, axis=0)
    return t, _steps(t, first, mutation, np.random.default_rng(seed), mutations)


def _steps(
    t, first: np.ndarray, mutation: str | None, rng: np.random.Generator, mutations: int
) -> Iterator[np.ndarray]:
    """`first`, then the lineages after each of `mutations` mutations of the run's operator
    (`mutation`; None: the treatment's own)."""
    operator = mutation_mod.get(t.spec.mutation if mutation is None else mutation)
    return itertools.chain([first], neutral_lineages(operator, first, rng, mutations))


def neutral_lineages(operator, genomes: np.ndarray, rng: np.random.Generator, mutations: int) -> Iterator[np.ndarray]:
    """Each of `genomes` (n, S, inputs, outputs) as its own lineage under `operator` with no selection: the
    genomes after each of `mutations` mutations, one a lineage at a time."""
    traits = operator.initial_traits(len(genomes))
    itself = np.arange(len(genomes))
    for _ in range(mutations):
        m = operator.mutate(genomes, traits, rng, len(genomes), parent=itself)
        genomes, traits = m.children, {**traits, **m.traits}
        yield genomes


class LineageMutations(NamedTuple):
    """Bounds on the mutations a champion lineage took between two generations."""

    champion_changes: int  # generations whose champion differs from the one before (lower bound)
    changed_sheets: int  # sheets that differ between consecutive champions, summed (lower bound)
    differing_weights: int  # weights of the last champion that differ from the first's (lower bound)
    weight_differences: int  # weights that differ between consecutive champions, summed (upper bound)

    @property
    def lower(self) -> int:
        return max(self.champion_changes, self.changed_sheets, self.differing_weights)

    @property
    def upper(self) -> int:
        return self.weight_differences


def lineage_mutations(champions: np.ndarray, first: int, last: int) -> LineageMutations:
    """The bounds between generations `first` and `last` of a run's champions (G, S, inputs, outputs).

    A champion replaced by an unrelated individual counts every weight it differs in, so the
    upper bound may overcount; a weight mutated twice, or back, between two champions undercounts
    the lower ones. Each champion change is at least one mutation of its lineage."""
    c = np.asarray(champions)[first : last + 1]
    step = c[1:] != c[:-1]  # (G-1, S, inputs, outputs)
    return LineageMutations(
        int(np.sum(step.any(axis=(1, 2, 3)))),
        int(np.sum(step.any(axis=(2, 3)))),
        int(np.sum(c[-1] != c[0])),
        int(np.sum(step)),
    )


class LineageCounts(NamedTuple):
    """A run's champion lineage from generation 0: where it started, and at each generation g the
    fewest and the most mutations it can have taken since, if each champion descends from the one
    before: its champion changes (each at least one mutation), and g (a lineage takes at most one
    mutation a generation) or the weight differences summed, whichever is smaller. Where a champion
    comes from another lineage the counts are a reference, not that lineage's own."""

    start: np.ndarray  # generation 0's champion (S, inputs, outputs)
    lower: np.ndarray  # (G,) int
    upper: np.ndarray  # (G,) int


def lineage_counts(champions: np.ndarray) -> LineageCounts:
    """The counts of every generation at once, from a run's champions (G, S, inputs, outputs)."""
    c = np.asarray(champions)
    step = c[1:] != c[:-1]
    zero = np.zeros(1, dtype=int)
    changes = np.concatenate([zero, np.cumsum(step.any(axis=(1, 2, 3)))])
    differences = np.concatenate([zero, np.cumsum(step.sum(axis=(1, 2, 3)))])
    return LineageCounts(c[0].copy(), changes, np.minimum(np.arange(len(c)), differences))


def bracket_curves(
    treatment: str,
    envs: int,
    lineage: LineageCounts,
    mutation: str | None = None,
    lineages: int = 2000,
    seed: int = 0,
    task: str = tasks.DEFAULT,
) -> tuple[np.ndarray, np.ndarray]:
    """Mean drift from the lineage's own start at the lower and at the upper count of every
    generation: the band a champion's compression curve is read against."""
    both = drift_curve(
        treatment, envs, lineage.start, np.concatenate([lineage.lower, lineage.upper]), mutation, lineages, seed, task
    )
    return both[: len(lineage.lower)], both[len(lineage.lower) :]


def verdict(end: float, lower: Drift, upper: Drift) -> str:
    """What a champion's compression `end` says against drift at the two ends of its bracket:
    a direction only where both agree, otherwise that drift alone can explain it."""
    if end < lower.low and end < upper.low:
        return "fell more than drift"
    if end > lower.high and end > upper.high:
        return "fell less than drift"
    return "within drift"
