"""Driving a run: `run` from generation 0 or `resume` from a checkpoint, writing the run directory
as it goes, so that a run stopped anywhere and resumed equals one that never stopped."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .. import loggers, runio, tasks
from ..interrupt import writing
from ..runio import DEFAULT_CHECKPOINT_EVERY, Champion, RunDirError, provenance
from ..sim import SimConfig
from ..treatments import Treatment, make_treatment
from .contract import checked_available
from .engine import Evaluator, Evolution, Threads, positive_integer, target_generations
from .memory import check_memory
from .progress import Progress


class Preset(NamedTuple):
    population: int
    generations: int  # control-equivalent budget


#: `paper` is the published budget; `quick` is sized for about two minutes of DC at E = 3 on 2 cores.
PRESETS = {"quick": Preset(population=30, generations=130), "paper": Preset(population=200, generations=1500)}


@dataclass(frozen=True, eq=False)
class RunResult:
    treatment: Treatment
    table: np.ndarray  # table_dtype(treatment), one row per completed generation
    champion: Champion  # the run champion
    genomes: np.ndarray  # the final population, best first
    scores: np.ndarray
    config: dict  # what config.json holds
    run_dir: Path | None
    complete: bool  # False when stopped early by stop_after


#: on_save(generation, genomes): told of each checkpoint written (`run`, `resume`).
OnSave = Callable[[int, np.ndarray], None]

#: log: (logger name, uri or None for the logger's default), a tracker the run is sent to (devcomp.loggers)
Log = tuple[str, str | None] | None


def _save(run_dir: Path, evo: Evolution, on_save: OnSave | None = None) -> None:
    # the checkpoint first: it is the truth the other files are derived from
    runio.atomic_write(run_dir / runio.CHECKPOINT, evo.checkpoint_bytes())
    runio.atomic_write(run_dir / runio.TABLE, runio.csv_bytes(evo.table()))
    runio.atomic_write(run_dir / runio.CHAMPIONS, runio.champions_bytes(evo.champion_genomes()))
    # the run champion last: a champion.npz that matches the table's last row marks a finished save
    runio.atomic_write(run_dir / runio.CHAMPION, runio.champion_bytes(evo.champion()))
    if on_save is not None:
        on_save(evo.current.generation, evo.current.genomes)


def _check_driving(checkpoint_every, progress, stop_after, log: Log = None) -> None:
    """Checked before anything is written, so a bad argument leaves no trace."""
    if log is not None:
        loggers.get(log[0]).check()
    positive_integer("checkpoint_every", checkpoint_every)
    if stop_after is not None:
        positive_integer("stop_after", stop_after)
    if progress not in (None, "bar", "log"):
        raise ValueError(f"progress must be None, 'bar' or 'log', got {progress!r}")


def run(
    treatment: str = "dc",
    envs: int = 2,
    seed: int = 0,
    population: int | None = None,
    generations: int | None = None,
    *,
    config: SimConfig | None = None,
    threads: Threads = None,
    evaluator: Evaluator | None = None,
    reuse: bool = True,
    out=None,
    checkpoint_every: int | None = DEFAULT_CHECKPOINT_EVERY,
    progress: str | None = None,
    stop_after: int | None = None,
    selection: str | None = None,
    mutation: str | None = None,
    on_save: OnSave | None = None,
    task: str = tasks.DEFAULT,
    log: Log = None,
    log_group: str | None = None,
    log_name: str | None = None,
) -> RunResult:
    """Run one experiment from generation 0.

    Every treatment gets generations * population * envs nominal simulations: DC and reverse DC
    run half as many generations as the budget. Files are written only when `out` is given; while
    it writes `out`, the run holds `out`/.lock, so a second writer is refused, and
    `out`/provenance.json records this attempt (runio.provenance). Every argument is checked
    before anything is written.

    Parameters
    ----------
    treatment : str
        A registered treatment (devcomp.treatments), e.g. "control", "dc", "random", "reverse-dc".
    envs : int
        E, the number of environments, from 1 to the task's count.
    seed : int
        The one seed of the whole run (`make_rng`).
    population : int or None
        P, the population size; None: the `quick` preset's.
    generations : int or None
        The control-equivalent budget in generations; None: the `quick` preset's.
    config : SimConfig or None
        The simulator's settings; None: the published robot's. The treatment may fix some (a schedule).
    threads : int, callable or None
        Simulator threads: a count, None for every core, or a function asked before each batch (a
        study pool shares its cores this way). Results do not depend on it.
    evaluator : callable or None
        Runs a batch of simulations in place of the treatment's own `evaluate_batch` (tests use a
        fake one); None: the task's simulator.
    reuse : bool
        Whether a child reuses its parent's results for the simulations its mutation cannot have
        changed (the same run either way, fewer simulations with it).
    out : str, path or None
        The run directory to write; None: nothing is written.
    checkpoint_every : int or None
        Checkpoint every this many generations (None: `runio.DEFAULT_CHECKPOINT_EVERY`).
    progress : {None, "bar", "log"}
        What the run shows while it goes: nothing, a tqdm bar or log lines.
    stop_after : int or None
        Stop once that many generations are complete (resume later); None: run to the budget.
    selection : str or None
        A registered selection method (devcomp.selection); None: the treatment's own (the
        published truncation for the paper's four).
    mutation : str or None
        A registered mutation operator (devcomp.mutation); None: the treatment's own (the
        published one-weight mutation for the paper's four).
    on_save : callable or None
        ``on_save(generation, genomes)``, called after each checkpoint is written (a study logs the
        population's distinct genomes with it); it sees the state, never changes it.
    task : str
        The body (devcomp.tasks): the published quadruped unless given.
    log : (str, str or None) or None
        A tracker the run is sent to (devcomp.loggers): (logger name, uri or None for the logger's
        default), e.g. ("mlflow", "http://127.0.0.1:5000"). It is told, never asked: the run and its
        files are the same with and without it; a tracker that fails is one warning.
    log_group, log_name : str or None
        The group the run belongs to in the tracker (a study's) and its name there.

    Returns
    -------
    RunResult
        The table (one row per completed generation), the run champion, the final population and
        its scores, the run's config and directory, and whether the budget was reached.

    Raises
    ------
    ValueError
        If an argument is out of range or names nothing registered, the config sets a field the
        task does not take, or the run would need more memory than the machine has.
    devcomp.tasks.TaskUnavailable
        If the task needs software that is not installed (a ValueError naming the install).
    devcomp.runio.RunDirError
        If `out` is not a directory, already holds a run, is locked by another writer, or cannot
        be written (`runio.WriteError`).
    KeyboardInterrupt
        On Ctrl-C (or SIGTERM through devcomp.interrupt), after saving the last completed generation.
    """
    checkpoint_every = DEFAULT_CHECKPOINT_EVERY if checkpoint_every is None else checkpoint_every
    _check_driving(checkpoint_every, progress, stop_after, log)
    checked_available(tasks.get(task))
    t = make_treatment(treatment, envs, task)
    population = PRESETS["quick"].population if population is None else population
    budget = PRESETS["quick"].generations if generations is None else generations
    target = target_generations(t, budget)
    if config is None:  # the task's settings for a new run (a MuJoCo task's servo and scaling)
        config = t.task.new_run_config(SimConfig())
    if isinstance(config, SimConfig):  # (Evolution names any other type)
        t.check_config(config)  # when a run is made, never on resume
    evo = Evolution(t, population, seed, config, evaluator, threads, reuse, selection=selection, mutation=mutation)
    check_memory(evo.population, t.genome_shape, len(t.simulations), target)
    config_bytes = runio.config_bytes(evo.identity(), t, budget, checkpoint_every)
    if out is None:
        drive = (checkpoint_every, progress, stop_after, on_save, (log, log_group, log_name))
        return _drive(evo, target, json.loads(config_bytes), None, *drive)
    run_dir = Path(out)
    if run_dir.exists() and not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: exists and is not a directory")
    with runio.RunLock(run_dir):
        existing = runio.existing_results(run_dir)
        if existing:
            raise RunDirError(
                f"{run_dir} already holds a run ({', '.join(existing)}): resume it "
                f"(--resume {runio.quote(run_dir)}) or choose another output directory"
            )
        runio.atomic_write(run_dir / runio.CONFIG, config_bytes)
        runio.append_attempt(run_dir, provenance.attempt("started"))
        drive = (checkpoint_every, progress, stop_after, on_save, (log, log_group, log_name))
        return _drive(evo, target, json.loads(config_bytes), run_dir, *drive)


def resume(
    run_dir,
    *,
    generations: int | None = None,
    threads: Threads = None,
    evaluator: Evaluator | None = None,
    checkpoint_every: int | None = None,
    progress: str | None = None,
    stop_after: int | None = None,
    selection: str | None = None,
    mutation: str | None = None,
    on_save: OnSave | None = None,
    log: Log = None,
    log_group: str | None = None,
    log_name: str | None = None,
) -> RunResult:
    """Continue the run in `run_dir` from its checkpoint; the result equals an uninterrupted run.

    Everything is checked, under the run's lock, before any file is touched; provenance.json then
    gets this attempt's record. A run stopped before its first checkpoint starts again from
    generation 0 (the run is deterministic).

    Parameters
    ----------
    run_dir : str or path
        The run directory `run(..., out=run_dir)` wrote.
    generations : int or None
        A control-equivalent budget that may extend the run; None: its config.json's.
    threads : int, callable or None
        As in `run`; results do not depend on it.
    evaluator : callable or None
        As in `run`.
    checkpoint_every : int or None
        Checkpoint every this many generations; None: what the run was started with.
    progress : {None, "bar", "log"}
        As in `run`.
    stop_after : int or None
        Stop once that many generations are complete in all; None: run to the budget.
    selection : str or None
        If given, must be the run's selection method (a different one is refused, naming both).
    mutation : str or None
        If given, must be the run's mutation operator (a different one is refused, naming both).
    on_save : callable or None
        As in `run`.
    log, log_group, log_name
        As in `run`; the tracker's run that an earlier attempt started is continued (its id is
        kept in the run directory's `loggers.TRACKING`).

    Returns
    -------
    RunResult
        As `run` returns it, for the whole run from generation 0.

    Raises
    ------
    ValueError
        If an argument is out of range, or the run would need more memory than the machine has.
    devcomp.runio.RunDirError
        If `run_dir` holds no run, a file of it is damaged (`runio.DamagedFileError`), the
        selection or mutation given is not the run's, the run is already past `generations`, it is
        locked by another writer, or it cannot be written (`runio.WriteError`).
    KeyboardInterrupt
        On Ctrl-C (or SIGTERM through devcomp.interrupt), after saving the last completed generation.
    """
    _check_driving(
        DEFAULT_CHECKPOINT_EVERY if checkpoint_every is None else checkpoint_every, progress, stop_after, log
    )
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunDirError(f"{run_dir / runio.CONFIG}: no such file")
    with runio.RunLock(run_dir):
        saved = runio.read_config(run_dir)
        for what, given, theirs in (("selection", selection, saved.selection), ("mutation", mutation, saved.mutation)):
            if given is not None and given != theirs:
                raise RunDirError(
                    f"{run_dir / runio.CONFIG}: the run uses {what} {theirs!r}, not {given!r}; "
                    f"a run keeps its {what} (start a new run for another)"
                )
        if checkpoint_every is None:
            checkpoint_every = positive_integer("checkpoint_every", saved.checkpoint_every or DEFAULT_CHECKPOINT_EVERY)
        t = saved.treatment
        evo = Evolution(
            t,
            saved.population,
            saved.seed,
            saved.sim,
            evaluator,
            threads,
            saved.reuse,
            selection=saved.selection,
            mutation=saved.mutation,
        )
        budget = saved.budget if generations is None else generations
        target = target_generations(t, budget)
        check_memory(evo.population, t.genome_shape, len(t.simulations), target)
        checkpoint = run_dir / runio.CHECKPOINT
        if checkpoint.exists():
            evo.restore(checkpoint)
            if evo.completed > target:
                raise RunDirError(f"{checkpoint}: {_past_budget(t, evo.completed, budget)}")
        # else: stopped before its first checkpoint; the run is deterministic, so start again
        config_bytes = runio.config_bytes(evo.identity(), t, budget, checkpoint_every)
        runio.atomic_write(run_dir / runio.CONFIG, config_bytes)
        runio.append_attempt(run_dir, provenance.attempt("resumed"))
        drive = (checkpoint_every, progress, stop_after, on_save, (log, log_group, log_name))
        return _drive(evo, target, json.loads(config_bytes), run_dir, *drive)


def _past_budget(t: Treatment, completed: int, budget: int) -> str:
    """Why a budget is too small for a run, in control-equivalent generations as the user gives them."""
    per = len(t.simulations) // t.envs  # simulations per environment: 2 for dc and reverse-dc
    if per == 1:
        return (
            f"already at {completed} generations, past --generations {budget}; give at least "
            f"{completed}, or leave --generations out"
        )
    return (
        f"already at {completed} of its generations ({completed * per} control-equivalent), past "
        f"--generations {budget} ({t.generations(budget)} {t.name} generations); give at least "
        f"{completed * per}, or leave --generations out"
    )


def _drive(
    evo: Evolution,
    target: int,
    run_config: dict,
    run_dir: Path | None,
    checkpoint_every: int,
    progress: str | None,
    stop_after: int | None,
    on_save: OnSave | None = None,
    log: tuple[Log, str | None, str | None] = (None, None, None),
) -> RunResult:
    stop = target if stop_after is None else min(target, stop_after)
    report = Progress(progress, evo, target)
    # the tracker is told each row and the end, off the engine's path; it never changes the run
    tracking = loggers.track(log[0], run_config, run_dir, log[1], log[2])
    saved = None  # the generation last written to run_dir in this call
    try:
        while evo.completed < stop:
            evo.step()
            report.update(evo)
            if tracking is not None:
                tracking.generation(evo.current.table[-1])
            if run_dir is not None and evo.current.generation % checkpoint_every == 0:
                with writing():  # a generation's files are written as one: a stop waits for them
                    _save(run_dir, evo, on_save)
                    saved = evo.completed
    except KeyboardInterrupt:
        # keep the last completed generation, so --resume loses nothing
        if run_dir is not None and evo.state is not None and saved != evo.completed:
            _save(run_dir, evo, on_save)
        _end_tracking(tracking, evo, target)
        raise
    finally:
        report.close()
    if run_dir is not None and saved != evo.completed:
        _save(run_dir, evo, on_save)
    _end_tracking(tracking, evo, target)
    s = evo.current
    return RunResult(
        treatment=evo.treatment,
        table=evo.table(),
        champion=evo.champion(),
        genomes=s.genomes,
        scores=s.scores,
        config=run_config,
        run_dir=run_dir,
        complete=evo.completed >= target,
    )


def _end_tracking(tracking: loggers.Tracking | None, evo: Evolution, target: int) -> None:
    """The tracker's end of the run: the champion and the files just saved."""
    if tracking is not None:
        tracking.close(evo.champion() if evo.state is not None else None, evo.completed >= target)
