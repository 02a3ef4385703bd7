"""What a task is: the body, its environments and its controller's shape, and how one simulation runs.

A task turns a genome's (base, target) sheets, an environment and a developmental schedule into a
fitness. The published quadruped (`devcomp.tasks.quadruped`) is one; the MuJoCo bodies
(`devcomp.tasks.mujoco`) are others. Everything above the simulator (treatments, evolution,
studies, reports, replay) asks the run's task, never the quadruped, for these facts.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any, NamedTuple

import numpy as np

from ..sim import BODY_FIELDS, BatchResult, SimConfig


class TaskUnavailable(ValueError):
    """The task needs software that is not installed; the message names the install."""


class Replay(NamedTuple):
    """One simulation re-run with its per-step record (`Task.replay`)."""

    fitness: float
    fault: str | None
    steps: int  # the steps taken (fewer than config.steps when an episode ends early)
    arrays: dict[str, np.ndarray]  # per-step arrays, by name; each task says which


class Task:
    """A task. Subclass it and register an instance (`devcomp.tasks.register`).

    A subclass sets the attributes and implements `shape`, `evaluate_batch` and `replay`; the
    rest (`world_key`, `baseline`, `check_config`, `describe`) has defaults. The constructor takes
    no parameters: a task is its class's attributes and methods.

    Attributes
    ----------
    name : str
        Its registry key and the `--task` of the command lines.
    label : str
        How reports name it.
    env_names : tuple of str
        All its environments in order; E environments use the first E.
    accepts : frozenset of str
        The SimConfig fields a run may set away from their defaults (the others are the
        quadruped's body and are refused by `check_config`).
    published : bool
        Whether a run's report sets the paper's numbers beside it (only the published robot).
    """

    name: str = ""
    label: str = ""
    env_names: tuple[str, ...] = ()
    accepts: frozenset[str] = frozenset()
    #: whether a run's report sets the paper's numbers beside it (only the published robot)
    published: bool = False

    @property
    def max_envs(self) -> int:
        return len(self.env_names)

    def check_available(self) -> None:
        """Raise TaskUnavailable (naming the install) when the task cannot run here."""

    def shape(self, envs: int) -> tuple[int, int]:
        """One genome sheet's shape: the controller's (inputs, outputs) at E = `envs`.

        Parameters
        ----------
        envs : int
            E, from 1 to `max_envs`.

        Returns
        -------
        tuple of (int, int)
            (inputs, outputs).

        Raises
        ------
        NotImplementedError
            In `Task` itself; every task implements it.
        """
        raise NotImplementedError

    def world_key(self, envs: int) -> str:
        """What, beyond the environment index, the settings and the weights, a simulation at E =
        `envs` depends on: runs whose keys agree share simulations (`devcomp.study.simcache`).
        By default E itself (an environment may look different at another E); a task whose
        environments are the same at every E returns a constant."""
        return f"E={envs}"

    def evaluate_batch(
        self, envs: int, bases, targets, env, config: SimConfig, threads: int | None = None, timings=None
    ) -> BatchResult:
        """N simulations at E = `envs`, bit-identical to N single simulations whatever `threads` is.

        Parameters
        ----------
        envs : int
            E, from 1 to `max_envs`.
        bases : array_like, (N, inputs, outputs)
            Each simulation's weights at the first step.
        targets : array_like, (N, inputs, outputs), or None
            Each simulation's weights at the last step; None: static weights.
        env : int or array_like of int, (N,)
            One environment index for all, or one per simulation, each below `envs`.
        config : SimConfig
            The simulator's settings (`check_config` says which fields the task takes).
        threads : int or None
            Native threads; None: every core.
        timings : array_like, (N, inputs, outputs), or None
            Per-synapse onsets for SimConfig(schedule="timed"), else None.

        Returns
        -------
        devcomp.sim.BatchResult
            `fitness` ((N,) float64) and `faults` ((N,) bool).

        Raises
        ------
        ValueError
            If a shape, an environment index, `threads` or a setting is out of range (one line
            naming the value).
        NotImplementedError
            In `Task` itself; every task implements it.
        """
        raise NotImplementedError

    def replay(self, envs: int, base, target, env: int, config: SimConfig, timing=None) -> Replay:
        """One simulation with its per-step record, its fitness bit-identical to `evaluate_batch`'s.

        Parameters
        ----------
        envs : int
            E, from 1 to `max_envs`.
        base : array_like, (inputs, outputs)
            The weights at the first step.
        target : array_like, (inputs, outputs), or None
            The weights at the last step; None: static weights.
        env : int
            The environment index, below `envs`.
        config : SimConfig
            The simulator's settings.
        timing : array_like, (inputs, outputs), or None
            Per-synapse onsets for SimConfig(schedule="timed"), else None.

        Returns
        -------
        Replay
            The fitness, the fault, the steps taken and per-step arrays of the task's choosing.

        Raises
        ------
        ValueError
            As `evaluate_batch`.
        NotImplementedError
            In `Task` itself; every task implements it.
        """
        raise NotImplementedError

    def baseline(self, envs: int, config: SimConfig) -> np.ndarray:
        """(E,) the fitness of a zero controller (every weight 0) in each environment: the
        standing-still score that reports measure specialists and generalists against."""
        zero = np.zeros((envs,) + self.shape(envs))
        return np.asarray(self.evaluate_batch(envs, zero, None, np.arange(envs), config, threads=1).fitness)

    def new_run_config(self, config: SimConfig) -> SimConfig:
        """What a new run on this task records: `config` with the settings it leaves unstated
        (None) set to this task's defaults for new runs. A config read from a run is taken as
        written, never through this. The quadruped has no such settings: `config` itself."""
        return config

    def check_config(self, config: SimConfig, named: Collection[str] = ()) -> None:
        """Refuse a SimConfig field this task does not take, set off its default or named on a
        command line: a one-line ValueError naming the field and the fields it takes."""
        default = SimConfig()
        for field in SimConfig.__dataclass_fields__:
            if field in self.accepts:
                continue
            if field in named or getattr(config, field) != getattr(default, field):
                takes = ", ".join(sorted(self.accepts)) or "none"
                whose = " (it belongs to the quadruped's body)" if field in BODY_FIELDS else ""
                raise ValueError(
                    f"task {self.name} does not take SimConfig.{field}{whose}; the fields it takes: {takes}"
                )

    def describe(self) -> dict[str, Any]:
        """What `--list-tasks` and the docs show."""
        return {"name": self.name, "label": self.label, "environments": list(self.env_names)}
