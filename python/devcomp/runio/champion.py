"""champion.npz, the run champion with every simulation result, and champions.npz, every
generation's champion genome (what a replay of any generation needs)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..treatments import SIMULATION_DTYPE
from .errors import RunDirError
from .files import CHAMPION, CHAMPIONS, npz_bytes, read_npz


@dataclass(frozen=True, eq=False)
class Champion:
    """One individual with all its simulation results (what champion.npz holds)."""

    treatment: str
    envs: int
    sheet_names: tuple
    genome: np.ndarray  # (S, inputs, outputs): S sheets of the task's shape
    simulations: np.ndarray  # SIMULATION_DTYPE: what fitness[j] is
    fitness: np.ndarray  # (n,) per simulation
    faults: np.ndarray  # (n,) bool
    score: float  # mean of fitness
    env_fitness: np.ndarray  # (E,) non-developmental fitness per environment
    dev_fitness: np.ndarray  # (E,) developing simulation per environment, NaN without development
    compression: float
    generation: int  # the generation it was born in

    @property
    def min_fitness(self) -> float:
        """Worst-environment non-developmental fitness: the paper's table statistic."""
        return float(self.env_fitness.min())


_CHAMPION_ARRAYS = (
    "treatment",
    "envs",
    "sheet_names",
    "genome",
    "simulations",
    "fitness",
    "faults",
    "score",
    "env_fitness",
    "dev_fitness",
    "compression",
    "generation",
)


def champion_bytes(c: Champion) -> bytes:
    return npz_bytes(
        {
            "treatment": np.array(c.treatment),
            "envs": np.int64(c.envs),
            "sheet_names": np.array(c.sheet_names),
            "genome": c.genome,
            "simulations": c.simulations,
            "fitness": c.fitness,
            "faults": c.faults,
            "score": np.float64(c.score),
            "env_fitness": c.env_fitness,
            "dev_fitness": c.dev_fitness,
            "compression": np.float64(c.compression),
            "generation": np.int64(c.generation),
        }
    )


def read_champion(run_dir) -> Champion:
    """The run champion saved in `run_dir` (its champion.npz)."""
    path = Path(run_dir) / CHAMPION
    a = read_npz(path, _CHAMPION_ARRAYS)
    if a["simulations"].dtype != SIMULATION_DTYPE:
        raise RunDirError(f"{path}: simulations have dtype {a['simulations'].dtype}")
    return Champion(
        treatment=str(a["treatment"]),
        envs=int(a["envs"]),
        sheet_names=tuple(str(s) for s in a["sheet_names"]),
        genome=a["genome"],
        simulations=a["simulations"],
        fitness=a["fitness"],
        faults=a["faults"],
        score=float(a["score"]),
        env_fitness=a["env_fitness"],
        dev_fitness=a["dev_fitness"],
        compression=float(a["compression"]),
        generation=int(a["generation"]),
    )


def champions_bytes(genomes: np.ndarray) -> bytes:
    return npz_bytes({"genomes": genomes})


def read_champions(run_dir) -> np.ndarray:
    """(generations, S, inputs, outputs): every generation's champion genome (champions.npz)."""
    return read_npz(Path(run_dir) / CHAMPIONS, ["genomes"])["genomes"]
