"""Plug-in tasks that break the engine's contract, one way each, for tests/py/test_task_checks.py (in
process, and by `--plugin misbehaving_tasks` on the command lines). Each is tests/py/toy_task.py's
point on a line with one thing wrong; importing this module registers them all (`unregister_all`
takes them out again).

`TASKS` gives, for each name, what the one-line error must say (a regular expression).
"""

from __future__ import annotations

import numpy as np

from devcomp import sim, tasks
from toy_task import PointLine


class Spoilt(PointLine):
    """The toy task, its fitness then spoilt by `spoil`."""

    def spoil(self, fitness: np.ndarray):
        return fitness

    def evaluate_batch(self, envs, bases, targets, env, config, threads=None, timings=None):
        result = super().evaluate_batch(envs, bases, targets, env, config, threads, timings)
        return sim.BatchResult(self.spoil(result.fitness), result.faults)


class NotANumber(Spoilt):
    def spoil(self, fitness):
        fitness[-1] = np.nan
        return fitness


class Infinite(Spoilt):
    def spoil(self, fitness):
        fitness[0] = np.inf
        return fitness


class Complex(Spoilt):
    def spoil(self, fitness):
        return fitness + 1j


class Text(Spoilt):
    def spoil(self, fitness):
        return fitness.astype(str)


class Short(Spoilt):
    def spoil(self, fitness):
        return fitness[:-1]


class ReturnsNone(PointLine):
    def evaluate_batch(self, envs, bases, targets, env, config, threads=None, timings=None):
        return None


class Raises(PointLine):
    def evaluate_batch(self, envs, bases, targets, env, config, threads=None, timings=None):
        raise RuntimeError("the body fell apart")


class FaultsNotBool(Spoilt):
    def evaluate_batch(self, envs, bases, targets, env, config, threads=None, timings=None):
        result = super().evaluate_batch(envs, bases, targets, env, config, threads, timings)
        return sim.BatchResult(result.fitness, np.full(len(result.fitness), 0.5))


class NoInputs(PointLine):
    def shape(self, envs):
        return (0, 1)


class FractionalInputs(PointLine):
    def shape(self, envs):
        return (2.5, 1)


class ShapeRaises(PointLine):
    def shape(self, envs):
        raise KeyError(envs)


class UnavailableRaises(PointLine):
    def check_available(self):
        raise ImportError("No module named 'nothing_here'")


#: name: (class, what the one-line error says)
TASKS = {
    "bad-task-nan": (
        NotANumber,
        r"task 'bad-task-nan' returned fitness nan \(simulation \d+ of \d+\); a fitness must be",
    ),
    "bad-task-inf": (Infinite, r"task 'bad-task-inf' returned fitness inf \(simulation 0 of \d+\); a fitness must be"),
    "bad-task-complex": (Complex, r"task 'bad-task-complex' returned fitness of dtype complex128; it must be real"),
    "bad-task-text": (Text, r"task 'bad-task-text' returned fitness of dtype <U\d+; it must be real"),
    "bad-task-short": (Short, r"task 'bad-task-short' returned fitness of shape \(\d+,\) for \d+ simulations"),
    "bad-task-none": (ReturnsNone, r"task 'bad-task-none' returned None from evaluate_batch\(\); it must return"),
    "bad-task-raises": (
        Raises,
        r"task 'bad-task-raises' raised RuntimeError in evaluate_batch\(\): the body fell apart$",
    ),
    "bad-task-faults": (FaultsNotBool, r"task 'bad-task-faults' returned faults of dtype float64; they must be bool"),
    "bad-task-no-inputs": (NoInputs, r"task 'bad-task-no-inputs' declares a controller shape \(0, 1\) at E=2; it must"),
    "bad-task-fraction": (
        FractionalInputs,
        r"task 'bad-task-fraction' declares a controller shape \(2.5, 1\) at E=2; it must",
    ),
    "bad-task-shape-raises": (ShapeRaises, r"task 'bad-task-shape-raises' raised KeyError in shape\(\): 2$"),
    "bad-task-unavailable": (
        UnavailableRaises,
        r"task 'bad-task-unavailable' raised ImportError in check_available\(\): No module named 'nothing_here'$",
    ),
}


def register_all() -> None:
    for name, (kind, _) in TASKS.items():
        if name not in tasks.names():
            tasks.register(type(kind.__name__, (kind,), {"name": name})())


def unregister_all() -> None:
    for name in TASKS:
        if name in tasks.names():
            tasks.unregister(name)


register_all()
