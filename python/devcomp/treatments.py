"""The four treatments of the paper as data: genome shape and the simulations each individual gets.

A genome is S sheets of 5x8 weights. A treatment says, per environment e, which
simulations an individual runs: (base sheet, target sheet, environment,
developmental). The individual's score is the plain mean over all of them; the
static (non-developmental) ones are the fitness the paper reports.
See docs/evolution.md and shared/spec/evolution.md sections 1-3.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Tuple

import numpy as np

from .sim import ENVIRONMENTS, WEIGHT_SHAPE

TREATMENTS = ("control", "dc", "random", "reverse-dc")

#: numpy dtype of one row of a treatment's simulation table.
SIMULATION_DTYPE = np.dtype([("base", np.int64), ("target", np.int64), ("env", np.int64),
                             ("developmental", np.bool_)])


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Treatment:
    """One treatment at one number of environments E."""

    name: str
    envs: int
    sheet_names: Tuple[str, ...]
    simulations: np.ndarray  # SIMULATION_DTYPE, one row per simulation of one individual
    heredity: bool           # False for random search: children are fresh draws

    @property
    def sheets(self) -> int:
        return len(self.sheet_names)

    @property
    def genome_shape(self) -> tuple:
        return (self.sheets,) + WEIGHT_SHAPE

    @property
    def developmental(self) -> bool:
        return bool(self.simulations["developmental"].any())

    @property
    def env_names(self) -> Tuple[str, ...]:
        return tuple(ENVIRONMENTS[e].name for e in range(self.envs))

    @cached_property
    def static_simulation(self) -> np.ndarray:
        """(E,) index of the non-developmental simulation of each environment."""
        return self._per_env(False)

    @cached_property
    def developing_simulation(self) -> np.ndarray:
        """(E,) index of the developing simulation of each environment, -1 if none."""
        return self._per_env(True)

    def _per_env(self, developmental: bool) -> np.ndarray:
        index = np.full(self.envs, -1, dtype=np.int64)
        for j, sim in enumerate(self.simulations):
            if bool(sim["developmental"]) == developmental:
                index[sim["env"]] = j
        return _readonly(index)

    @cached_property
    def uses(self) -> np.ndarray:
        """(S, n_simulations) bool: does simulation j read sheet s? A mutation of s re-runs those."""
        uses = np.zeros((self.sheets, len(self.simulations)), dtype=bool)
        for j, sim in enumerate(self.simulations):
            uses[sim["base"], j] = uses[sim["target"], j] = True
        return _readonly(uses)

    def generations(self, budget: int) -> int:
        """Generations that spend the control-equivalent budget of `budget` generations.

        Control runs E simulations per individual, DC and reverse DC 2E, so they
        get half (rounded down) for the same number of nominal simulations.
        """
        per_individual = len(self.simulations) // self.envs
        return budget // per_individual

    def compression(self, genome: np.ndarray) -> float:
        """Mean Euclidean distance between the two ends of each developing simulation.

        DC: between W0 and each We; reverse DC: between each Be and T. NaN without development.
        """
        developing = self.simulations[self.simulations["developmental"]]
        if len(developing) == 0:
            return float("nan")
        diff = genome[developing["base"]] - genome[developing["target"]]
        return float(np.mean(np.sqrt(np.sum(diff * diff, axis=(1, 2)))))


def check_envs(envs) -> int:
    if isinstance(envs, (bool, np.bool_)) or not isinstance(envs, (int, np.integer)) \
            or not 1 <= envs <= len(ENVIRONMENTS):
        raise ValueError(f"envs must be an integer from 1 to {len(ENVIRONMENTS)}, got {envs!r}")
    return int(envs)


def make_treatment(name: str, envs: int) -> Treatment:
    """The treatment `name` (one of TREATMENTS) over environments 0..envs-1."""
    envs = check_envs(envs)
    names = [ENVIRONMENTS[e].name for e in range(envs)]
    if name in ("control", "random"):
        sheet_names = ("W",)
        rows = [(0, 0, e, False) for e in range(envs)]
    elif name == "dc":
        # sheet 0 = base W0, sheet 1+e = target We
        sheet_names = ("W0",) + tuple(f"W_{n}" for n in names)
        rows = [row for e in range(envs) for row in ((0, 1 + e, e, True), (0, 0, e, False))]
    elif name == "reverse-dc":
        # sheets 0..E-1 = bases Be, sheet E = the shared target T (the final network)
        sheet_names = tuple(f"B_{n}" for n in names) + ("T",)
        rows = [row for e in range(envs) for row in ((e, envs, e, True), (envs, envs, e, False))]
    else:
        raise ValueError(f"treatment must be one of {', '.join(TREATMENTS)}, got {name!r}")
    return Treatment(name=name, envs=envs, sheet_names=sheet_names,
                     simulations=_readonly(np.array(rows, dtype=SIMULATION_DTYPE)),
                     heredity=name != "random")
