"""What a run is measured against without evolution: a zero controller (the quadruped stands still),
and what mutation alone (no selection) does to compression."""

from __future__ import annotations

import functools

import numpy as np

from .. import tasks
from ..drift import random_lineages
from ..sim import SimConfig


@functools.lru_cache(maxsize=32)
def neutral_compression(
    treatment: str,
    envs: int,
    generations: int,
    mutation: str | None = None,
    lineages: int = 2000,
    seed: int = 0,
    task: str = tasks.DEFAULT,
) -> np.ndarray:
    """What mutation alone does to compression: the mean over `lineages` independent lineages of the
    treatment's compression after 0, 1, ..., `generations` mutations, each lineage starting from the
    initial distribution and taking one mutation a generation from the run's operator (`mutation`;
    None: the treatment's own), with no selection at all. A champion's lineage takes at most one
    mutation a generation, so this is the furthest neutral drift can carry it. (The published operator,
    w <- clip(N(w, |w|), -1, 1), multiplies a weight by 1 + N(0, 1): E log|1 + Z| < 0, so weights
    shrink toward 0 and the distances between sheets with them.) The sheets have `task`'s shape.
    Read-only; cached."""
    t, steps = random_lineages(treatment, envs, generations, mutation, lineages, seed, task)
    curve = np.array([np.mean(t.compression(genomes)) for genomes in steps])
    curve.setflags(write=False)
    return curve


@functools.lru_cache(maxsize=32)
def zero_controller_fitness(config: SimConfig, envs: int, task: str = tasks.DEFAULT) -> tuple[float, ...]:
    """`task`'s zero controller (every weight 0, `Task.baseline`) in each of its first `envs`
    environments, simulated once. Cached: a report and a comparison of studies ask for it many times."""
    return tuple(float(x) for x in tasks.get(task).baseline(envs, config))


def stand_still_fitness(config: SimConfig, envs: int, task: str = tasks.DEFAULT) -> float:
    """Median over the environments of `task`'s zero controller (`zero_controller_fitness`): the
    quadruped holds its pose (paper: ~0.111). What the reports call standing still, and a
    specialist falls below."""
    return float(np.median(zero_controller_fitness(config, envs, task)))
