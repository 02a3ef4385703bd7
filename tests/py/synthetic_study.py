"""A synthetic study with known answers for the analysis and report tests: three treatments at E = 2
whose run champions and generation tables are chosen so that every statistic is known."""

import csv
from pathlib import Path

import numpy as np

import devcomp
from devcomp import drift
from devcomp.analysis import Group, Results
from devcomp.study import Study

SHORT = devcomp.SimConfig(steps=20)


def synthetic_table(generations, per_generation, fitness_min, fitness_max, faults=0, developmental=False):
    dtype = [
        ("generation", "i8"),
        ("evaluations", "i8"),
        ("simulations", "i8"),
        ("fitness_min", "f8"),
        ("fitness_max", "f8"),
        ("compression", "f8"),
        ("faults", "i8"),
    ]
    g = np.arange(generations)
    t = np.zeros(generations, dtype=dtype)
    t["generation"], t["evaluations"] = g, (g + 1) * per_generation
    t["simulations"] = t["evaluations"] // (2 if developmental else 1)
    t["fitness_min"] = np.linspace(fitness_min / 2, fitness_min, generations)
    t["fitness_max"] = np.linspace(fitness_max / 2, fitness_max, generations)
    t["compression"] = np.linspace(3, 1, generations) if developmental else np.nan
    t["faults"][-1] = faults
    return t


def synthetic(tmp_path, blow_up=False, worst=None, name="synthetic", evaluations_scale=1) -> Results:
    """Three treatments at E = 2 with run champions chosen so every statistic is known:
    DC's worst-environment fitness is above every control and random run (Mann-Whitney U = 25).
    `worst` replaces those values (the same number of runs per treatment); `evaluations_scale` multiplies
    the evaluations of a generation (1: 160 a run, 3750: the paper's 600,000 at E = 2)."""
    worst = worst or {
        "dc": [0.11, 0.12, 0.13, 0.14, 0.15],
        "control": [0.05, 0.06, 0.07, 0.08, 0.09],
        "random": [0.055, 0.065, 0.075, 0.085, 0.095],
    }
    seeds = tuple(range(len(worst["dc"])))
    s = Study(("dc", "control", "random"), (2,), seeds, population=4, generations=20, sim=SHORT)
    groups = {}
    for t, values in worst.items():
        g = Group(t, 2, ("front", "back"))
        developmental = t == "dc"
        for seed, w in enumerate(values):
            best = 0.2 + seed / 100
            if blow_up and t == "control" and seed == 4:
                best = 1e4  # one flung robot
            g.seeds.append(seed)
            g.champion_fitness.append(np.array([best, w]))
            g.champion_faulted.append(t == "random" and seed == 0)
            g.tables.append(
                synthetic_table(
                    10 if developmental else 20,
                    (16 if developmental else 8) * evaluations_scale,
                    w,
                    best,
                    faults=3 if t == "random" else 0,
                    developmental=developmental,
                )
            )
            if developmental:  # a lineage taking one mutation a generation, a third of them seen
                start = np.random.default_rng(seed).uniform(-1, 1, (3, 5, 8))
                g.lineages.append(drift.LineageCounts(start, np.arange(10) // 3, np.arange(10)))
        groups[(t, 2)] = g
    log = [
        {"run": f"{t}-E2-seed{k}", "seconds": 2.0, "threads": 1, "simulations": 40, "action": "started"}
        for t in worst
        for k in seeds
    ]
    return Results(s, tmp_path / name, groups, {"finished": 15, "partial": 1, "new": 2}, log)


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def svg_text(path):
    return Path(path).read_text()
