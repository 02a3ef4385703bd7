"""What the study's simulation cache costs and saves (docs/performance.md).

    python bench/bench_simcache.py [--population 40] [--generations 3] [--rounds 5] [--steps 1000]

Random search's draws of seed 0 at E = 4 (the genomes a run draws, through the engine's own
generator), evaluated on one thread in three ways, round after round in one process: `plain`,
the batch evaluator alone; `miss`, the same through a fresh cache (every simulation runs, keyed
and appended: the cost of keeping the cache), the two taking turns to go first; and `hit`,
E = 3's simulations of the same genomes through a cache that holds E = 4's (what random search
at E = 3 then costs). Printed: the median ratios miss / plain and hit / plain, and the results
checked bit for bit.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from devcomp import evolution, tasks
from devcomp.sim import SimConfig
from devcomp.study.simcache import SimCache
from devcomp.treatments import make_treatment


def draws(population: int, generations: int, envs: int):
    """(bases, targets, env) of every simulation of random search's first generations, seed 0."""
    rng = evolution.make_rng(0)
    genomes = np.concatenate([evolution.initial_genomes(rng, population, 1)[:, 0] for _ in range(generations)])
    w = np.repeat(genomes, envs, axis=0)
    return w, w, np.tile(np.arange(envs, dtype=np.int32), len(genomes))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=40)
    parser.add_argument("--generations", type=int, default=3)
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--steps", type=int, default=1000)
    a = parser.parse_args()
    config = SimConfig(steps=a.steps)
    quadruped = tasks.get("quadruped")
    inner = make_treatment("random", 4).evaluate_batch
    four = draws(a.population, a.generations, 4)
    three = draws(a.population, a.generations, 3)
    ratios: dict[str, list[float]] = {"miss": [], "hit": []}
    for r in range(a.rounds):
        folder = Path(tempfile.mkdtemp(prefix="bench-simcache-"))
        try:
            # plain and miss alternate which goes first, round by round
            fresh = SimCache(folder, "random-E4-seed0", quadruped, 4)
            if r % 2:
                t0 = time.perf_counter()
                cached = fresh.evaluate(inner, *four, config, threads=1)
                t1 = time.perf_counter()
                plain = inner(*four, config, threads=1)
                t2 = time.perf_counter()
                plain_s, miss_s = t2 - t1, t1 - t0
            else:
                t0 = time.perf_counter()
                plain = inner(*four, config, threads=1)
                t1 = time.perf_counter()
                cached = fresh.evaluate(inner, *four, config, threads=1)
                t2 = time.perf_counter()
                plain_s, miss_s = t1 - t0, t2 - t1
            hits = SimCache(folder, "random-E3-seed0", quadruped, 3)
            again = hits.evaluate(inner, *three, config, threads=1)
            t3 = time.perf_counter()
        finally:
            shutil.rmtree(folder)
        assert cached.fitness.tobytes() == plain.fitness.tobytes()
        # E = 3's environments 0-2 are E = 4's: the same bits
        assert again.fitness.tobytes() == plain.fitness.reshape(-1, 4)[:, :3].ravel().tobytes()
        ratios["miss"].append(miss_s / plain_s)
        ratios["hit"].append((t3 - t2) / plain_s * 4 / 3)  # per simulation, as plain's
        print(
            f"round {r}: plain {plain_s:.2f} s, miss / plain {ratios['miss'][-1]:.4f}, "
            f"hit / plain {ratios['hit'][-1]:.4f} ({hits.hits} of {len(three[0])} from the cache)"
        )
    # the cache's own work per simulation (keys, lookups, records), around a simulator that costs
    # nothing: the part of `miss` that is not simulation, far below the wall clock's noise above
    instant = lambda bases, *_, **__: (plain.fitness[: len(bases)], plain.faults[: len(bases)])  # noqa: E731
    folder = Path(tempfile.mkdtemp(prefix="bench-simcache-"))
    try:
        t0 = time.perf_counter()
        SimCache(folder, "random-E4-seed0", quadruped, 4).evaluate(instant, *four, config)
        own = (time.perf_counter() - t0) / len(four[0])
    finally:
        shutil.rmtree(folder)
    per_simulation = plain_s / len(four[0])
    print(f"the cache's own work: {own * 1e6:.1f} us a simulation, {own / per_simulation:.2e} of one simulation")
    n = len(four[0])
    print(
        f"{n} simulations of {a.steps} steps a round; median miss / plain {np.median(ratios['miss']):.4f}, "
        f"hit / plain (per simulation) {np.median(ratios['hit']):.5f}"
    )


if __name__ == "__main__":
    main()
