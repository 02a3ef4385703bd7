"""The numbers the report's figures draw from a study's runs: a generations.csv column over the
evaluation budget with a bootstrap band, the drift band a compression curve is read against, and
each variant's best run at each E."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import drift, stats, tasks
from ..study import model
from ..study.model import Cell, Variant
from .results import Group, Results

CURVE_POINTS = 300  # per curve: enough for the eye, and it bounds the bootstrap's cost
CURVE_RESAMPLES = 2000  # at most, per band: a band is drawn, not read to four digits
DRIFT_LINEAGES = 500  # per run in the compression figure's null band: its mean to about 0.2%


@dataclass(frozen=True)
class Curve:
    """One group's curve: at `evaluations`, the median (or mean) over runs and its 95% band."""

    evaluations: np.ndarray  # (points,) nominal simulations
    centre: np.ndarray
    low: np.ndarray
    high: np.ndarray


def thinned(n: int) -> np.ndarray:
    """The indices of at most `CURVE_POINTS` generations of `n`, evenly spread, first and last kept."""
    return np.unique(np.linspace(0, n - 1, min(n, CURVE_POINTS)).round().astype(int))


def curve(group: Group, column: str, rng: np.random.Generator, resamples: int, statistic: str = "median") -> Curve:
    """The median (or mean, `statistic`) over the group's runs of a generations.csv `column` over
    the evaluation budget, with a 95% bootstrap band of at most `CURVE_RESAMPLES` resamples drawn
    from `rng`, at `thinned` generations. The group must have runs."""
    x = group.tables[0]["evaluations"].astype(float)
    keep = thinned(len(x))
    b = stats.band(group.column(column)[:, keep], rng, statistic, min(resamples, CURVE_RESAMPLES))
    return Curve(x[keep], b.centre, b.low, b.high)


def drift_band(group: Group, task: str = tasks.DEFAULT) -> tuple[np.ndarray, np.ndarray] | None:
    """The null model of a developmental group's compression curve: each run's champion lineage
    drifting with no selection from its generation-0 champion, at the lower and at the upper count
    of the mutations it took by each generation (devcomp.drift), mean over runs of `DRIFT_LINEAGES`
    lineages each. None for a group without runs or without every run's lineage."""
    if not group.runs or len(group.lineages) != group.runs:
        return None
    v = group.variant
    curves = [
        drift.bracket_curves(v.treatment, group.envs, lineage, v.mutation, DRIFT_LINEAGES, seed, task)
        for seed, lineage in zip(group.seeds, group.lineages)
    ]
    return np.mean([c[0] for c in curves], axis=0), np.mean([c[1] for c in curves], axis=0)


@dataclass(frozen=True)
class BestRun:
    """A variant's best run at one E: the highest worst-environment fitness of its run champion."""

    variant: Variant
    envs: int
    seed: int
    run_dir: Path  # where its champion is replayed from (absent for results assembled in memory)

    @property
    def name(self) -> str:
        """Its figure's name in the report."""
        return f"best-{self.variant.name}-E{self.envs}"


def best_runs(results: Results) -> list[BestRun]:
    """Each variant's best run at each E with finished runs, in the order of `results.groups`
    (the first of equal ones)."""
    best = []
    for (v, e), g in results.groups.items():
        if not g.runs:
            continue
        seed = g.seeds[int(np.argmax(g.min_fitness))]
        run_dir = model.run_dir(results.study_dir, Cell(v.treatment, e, seed, v.selection, v.mutation))
        best.append(BestRun(v, e, seed, run_dir))
    return best
