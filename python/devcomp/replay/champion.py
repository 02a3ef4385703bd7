"""Replaying a run's champion: simulate it again and check every fitness against what the run recorded.

Each of the champion's simulations in the chosen environments is run again with its per-step
record (the quadruped's through devcomp.sim with record=True, any other task's through its
`Task.replay`); its fitness must equal the recorded one to the last bit, since the simulator is
deterministic.
A difference means the genome, the run's configuration or the simulator build changed, and is a
ReplayMismatch. `replay.pictures` draws a replay; the command is `python -m devcomp.replay` (`devcomp.cli.replay`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import runio, tasks
from ..runio import RunDirError
from ..sim import Evaluation, SimConfig, evaluate, weight_schedule
from ..treatments import Treatment


class ReplayMismatch(Exception):
    """A replayed simulation did not reproduce the fitness the run recorded."""


@dataclass(frozen=True)
class Replayed:
    """One of the champion's simulations, run again."""

    env: int
    developmental: bool
    label: str  # "static W0", "developing W0 -> W_front"
    recorded: float  # the fitness the run wrote down
    recorded_fault: bool | None  # None where the run did not record it (generation tables)
    evaluation: Evaluation | None  # the quadruped's replay with its per-step record; None on another task
    weights: np.ndarray | None = None  # (T, inputs, outputs) the developing weights as the core ran them
    record: tasks.Replay | None = None  # another task's replay (Task.replay); None on the quadruped
    task: tasks.Task = tasks.get(tasks.DEFAULT)

    @property
    def env_name(self) -> str:
        return self.task.env_names[self.env]

    @property
    def fitness(self) -> float:
        """The replayed fitness."""
        return self.evaluation.fitness if self.evaluation is not None else self._record.fitness

    @property
    def fault(self) -> str | None:
        """What stopped the replayed simulation, or None."""
        return self.evaluation.fault if self.evaluation is not None else self._record.fault

    @property
    def _record(self) -> tasks.Replay:
        assert self.record is not None, "a Replayed holds an evaluation or a record"
        return self.record

    @property
    def kind(self) -> str:
        return "developing" if self.developmental else "static"


@dataclass(frozen=True)
class RunChampion:
    """The genome to replay and what the run recorded about it."""

    treatment: Treatment
    config: SimConfig
    genome: np.ndarray  # (S, inputs, outputs): S sheets of the task's controller shape
    fitness: np.ndarray  # (n,) recorded, per simulation of the treatment
    faults: np.ndarray | None
    generation: int | None  # None: the run champion
    source: str  # where the recorded numbers come from, for messages


def load_run(run_dir) -> tuple:
    """(config.json as a dict, its Treatment, its SimConfig), checked (runio.read_config)."""
    config = runio.read_config(run_dir)
    return config.raw, config.treatment, config.sim


def run_champion(run_dir, generation: int | None = None) -> RunChampion:
    """The run champion (champion.npz), or the champion of `generation`
    (champions.npz, with the fitness recorded in that row of generations.csv).
    """
    run_dir = Path(run_dir)
    saved, treatment, config = load_run(run_dir)
    if generation is None:
        champion = runio.read_champion(run_dir)
        source = str(run_dir / runio.CHAMPION)
        if (
            (champion.treatment, champion.envs) != (treatment.name, treatment.envs)
            or champion.genome.shape != treatment.genome_shape
            or champion.fitness.shape != (len(treatment.simulations),)
        ):
            raise RunDirError(
                f"{source}: a {champion.treatment} E={champion.envs} champion of shape "
                f"{champion.genome.shape}, but {run_dir / runio.CONFIG} describes "
                f"{treatment.name} E={treatment.envs}"
            )
        return RunChampion(treatment, config, champion.genome, champion.fitness, champion.faults, None, source)

    table = runio.read_table(run_dir)
    genomes = runio.read_champions(run_dir)
    if len(genomes) != len(table) or genomes.shape[1:] != treatment.genome_shape:
        raise RunDirError(
            f"{run_dir / runio.CHAMPIONS}: {genomes.shape[0]} genomes of shape "
            f"{genomes.shape[1:]}, but {run_dir / runio.TABLE} has {len(table)} generations "
            f"of {treatment.name} E={treatment.envs}"
        )
    if not 0 <= generation < len(table):
        raise RunDirError(
            f"{run_dir / runio.TABLE}: generation {generation} is not recorded "
            f"(the run has generations 0 to {len(table) - 1})"
        )
    row = table[generation]
    names = treatment.env_names
    recorded = np.array(
        [row[("dev_fitness_" if s["developmental"] else "fitness_") + names[s["env"]]] for s in treatment.simulations]
    )
    source = f"{run_dir / runio.CHAMPIONS} and {run_dir / runio.TABLE}, generation {generation}"
    return RunChampion(treatment, config, genomes[generation], recorded, None, generation, source)


def _label(treatment: Treatment, sim) -> str:
    base, target = treatment.sheet_names[sim["base"]], treatment.sheet_names[sim["target"]]
    return f"developing {base} -> {target}" if sim["developmental"] else f"static {base}"


def check_envs(treatment: Treatment, envs: Sequence[int] | None) -> list[int]:
    """The environment indices to replay (default: all of the run's), each checked."""
    envs = list(range(treatment.envs)) if envs is None else [int(e) for e in envs]
    for e in envs:
        if not 0 <= e < treatment.envs:
            raise ValueError(
                f"environment {e} is not in this run, which uses 0 to {treatment.envs - 1} "
                f"({', '.join(treatment.env_names)})"
            )
    return envs


def replay_champion(champion: RunChampion, envs: Sequence[int] | None = None) -> list[Replayed]:
    """Re-simulate the champion in `envs` (default: all of the run's) and check every fitness.

    Raises ReplayMismatch naming each simulation whose fitness (or fault) differs.
    Per environment the static simulation comes first, then the developing one.
    """
    t = champion.treatment
    envs = check_envs(t, envs)
    replayed, mismatches = [], []
    for e in envs:
        for j in (t.static_simulation[e], t.developing_simulation[e]):
            if j < 0:
                continue
            sim = t.simulations[j]
            arguments = t.evaluate_arguments(champion.genome, j, champion.config)
            fault = None if champion.faults is None else bool(champion.faults[j])
            first = (e, bool(sim["developmental"]), _label(t, sim), float(champion.fitness[j]), fault)
            if t.task.name == tasks.DEFAULT:
                evaluation = evaluate(**arguments, record=True)
                weights = (
                    weight_schedule(**{k: v for k, v in arguments.items() if k != "env"})
                    if sim["developmental"]
                    else None
                )
                r = Replayed(*first, evaluation, weights)
            else:
                base, target, config = arguments["base"], arguments["target"], arguments["config"]
                timing = arguments.get("timing")
                record = t.task.replay(t.envs, base, target, e, config, timing)
                # a task whose schedule can be read back (the MuJoCo ones) shows its developing weights
                schedule = getattr(t.task, "weight_schedule", None)
                weights = schedule(t.envs, base, target, config, timing) if schedule and sim["developmental"] else None
                r = Replayed(*first, None, weights, record=record, task=t.task)
            replayed.append(r)
            if r.fitness != r.recorded or (fault is not None and fault != (r.fault is not None)):
                mismatches.append(
                    f"{r.env_name}, {r.label}: replayed fitness {r.fitness!r}"
                    f"{' (fault)' if r.fault else ''}, recorded {r.recorded!r}"
                    f"{' (fault)' if fault else ''}"
                )
    if mismatches:
        raise ReplayMismatch(
            f"replay does not reproduce {champion.source}:\n  "
            + "\n  ".join(mismatches)
            + "\nthe genome, the run's configuration or the simulator build has changed "
            "since the run was made"
        )
    return replayed
