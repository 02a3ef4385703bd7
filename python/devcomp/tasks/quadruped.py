"""The published quadruped (docs/simulation.md) as the task `quadruped`, the default: its simulations
are devcomp.sim's, unchanged, and a run or study of it names no task, so its files are the simulator's to the byte."""

from __future__ import annotations

import numpy as np

from .. import sim
from ..sim import SimConfig
from .base import Replay, Task


class Quadruped(Task):
    name = "quadruped"
    label = "the published quadruped (ODE)"
    env_names = tuple(e.name for e in sim.ENVIRONMENTS)
    # its motor is the published servo; a faulted simulation scores fault_fitness, the least there is
    accepts = frozenset(SimConfig.__dataclass_fields__) - {"motor", "observations", "faults"}
    published = True

    def shape(self, envs: int) -> tuple[int, int]:
        return sim.WEIGHT_SHAPE

    def world_key(self, envs: int) -> str:
        return ""  # environment e's light is where it is at any E: a simulation does not depend on E

    def evaluate_batch(self, envs, bases, targets, env, config, threads=None, timings=None):
        return sim.evaluate_batch(bases, targets, env, config=config, threads=threads, timings=timings)

    def replay(self, envs, base, target, env, config, timing=None) -> Replay:
        e = sim.evaluate(base, target, env=env, config=config, record=True, timing=timing)
        arrays = e.recording()._asdict()
        return Replay(e.fitness, e.fault, len(arrays["light"]), arrays)

    def baseline(self, envs: int, config: SimConfig) -> np.ndarray:
        zero = np.zeros(sim.WEIGHT_SHAPE)
        return np.array([sim.evaluate(zero, env=e, config=config).fitness for e in range(envs)])


QUADRUPED = Quadruped()
