"""Running a study: `run_study` brings every run of a study to completion, under the study's lock,
after `prepare` (study.json) and `adopt` (finished runs copied in from other studies).

SIGINT and SIGTERM (devcomp.interrupt) save every running run's last generation; a rerun
skips finished runs and resumes interrupted ones. See docs/study.md.
"""

from __future__ import annotations

import os
import shutil
import time
from dataclasses import replace
from pathlib import Path
from typing import NamedTuple

from .. import cluster, evolution, loggers, runio, tasks
from ..evolution.contract import checked_available, checked_shape
from ..runio import RunDirError
from ..sim import default_threads
from .lock import StudyLock
from .model import (
    LOCK,
    LOG,
    RUNS,
    STUDY_FILE,
    Cell,
    RunStatus,
    Study,
    append_log,
    check_cells,
    check_growth,
    covering,
    load_study,
    read_log,
    run_dir,
    run_order,
    run_status,
    unextendable,
)
from .monitor import Monitor
from .runners import DaskRunner, PoolRunner
from .worker import RunFailed


def prepare(study: Study, study_dir) -> Study:
    """Write study.json and return the study as written; an existing study must pass `check_growth`.

    A study.json holding a setting its task does not take (`Task.check_config`) is refused.
    The grid may grow (more seeds, treatments, methods, E, a larger G): the new cells are added
    and the existing runs stay valid. A study that recorded its checkpoint_every keeps it. Every
    check comes before the write, and only the new cells' settings are checked (`check_cells`):
    cells a study already holds were accepted when added, and a later check never refuses them.
    """
    study_dir = Path(study_dir)
    path = study_dir / STUDY_FILE
    new_cells = study.cells()
    if path.exists():
        old = load_study(study_dir)
        try:
            # a setting its task does not take (say a hand-edited gravity in a cheetah study) would
            # fail every run, as the task checks its config at every simulation: refused here
            tasks.get(old.task).check_config(old.sim)
            check_growth(old, study)
        except ValueError as exc:
            raise RunDirError(f"{path}: {exc}") from None
        if study.checkpoint_every is None:
            study = replace(study, checkpoint_every=old.checkpoint_every)
        had = set(old.cells())
        new_cells = [c for c in new_cells if c not in had]
    check_cells(study, new_cells)
    (study_dir / RUNS).mkdir(parents=True, exist_ok=True)
    runio.atomic_write(path, runio.json_bytes(study.to_dict()))
    return study


class Summary(NamedTuple):
    done: list[dict]  # log records of this invocation (skipped, started, resumed)
    failed: dict[str, str]  # run name -> error
    interrupted: bool


def run_study(
    study: Study,
    study_dir,
    *,
    workers: int | None = None,
    threads: int | None = None,
    dask: str | cluster.JobQueue | None = None,
    checkpoint_every: int | None = None,
    progress: str | None = None,
    adopt_from: tuple = (),
    connect_timeout: float = cluster.CONNECT_TIMEOUT,
    log: tuple[str, str | None] | None = None,
) -> Summary:
    """Run every unfinished cell of `study` into `study_dir`, in `run_order`, as many at once as
    the runner has slots; a run the simulation cache covers starts once the run covering it is done
    (`model.covering`).

    Finished runs are skipped and interrupted ones resumed from their checkpoints. A run that fails
    does not stop the others: it is listed in the summary. A refused `study run` leaves no trace.

    Parameters
    ----------
    study : Study
        The grid and the settings every run shares (`Study`, `PRESETS`); written as study.json, or
        checked against the study.json already there (`prepare`).
    study_dir : str or path
        The study directory, created if missing.
    workers : int or None
        Local pool: worker processes (None: one per core, at most one per run); with `dask`, the
        LocalCluster's processes or the slots asked for (None: one per core).
    threads : int or None
        Simulator threads of each run; None: the cores shared out among the runs going at the
        time (local pool), 1 on Dask.
    dask : str, cluster.JobQueue or None
        None: a local pool. Otherwise a scheduler address or file, "local" for a LocalCluster of
        `workers` single-threaded processes, or a `cluster.JobQueue` (Slurm, PBS); see
        devcomp.cluster.connect.
    checkpoint_every : int or None
        Checkpoint interval of every run; None: the study's, else 10 for a new run and what a
        resumed run was started with.
    progress : {None, "bar", "log"}
        What the command shows while the runs go.
    adopt_from : tuple of str or path
        Other study directories whose finished runs of the same cells are copied in first
        (`adopt`) rather than run again.
    connect_timeout : float
        Seconds to wait for a Dask scheduler (`cluster.connect`).
    log : (str, str or None) or None
        A tracker every run is sent to, as `evolution.run`'s `log`: (logger name, uri), the runs
        grouped under the study directory's name.

    Returns
    -------
    Summary
        The log records of this invocation (skipped, adopted, finished), the failed runs with
        their errors, and whether it was interrupted (Ctrl-C or SIGTERM: the runs going saved
        their last generation).

    Raises
    ------
    ValueError
        If an argument contradicts the study (`checkpoint_every`), the runs would need more memory
        than the machine has, the grid cannot grow as asked, or a study to adopt from is this one.
    devcomp.tasks.TaskUnavailable
        If the study's task needs software that is not installed.
    devcomp.runio.RunDirError
        If another `study run` holds the study's lock, its study.json or a run directory cannot
        be read, or the directory cannot be written (`runio.WriteError`).
    """
    study_dir = Path(study_dir)
    checked_available(tasks.get(study.task))  # a MuJoCo task without Gymnasium: the install, before anything
    if log is not None:  # the logger checked, and its uri the same in every worker's directory
        logger = loggers.get(log[0])
        logger.check()
        log = (log[0], logger.resolve(log[1]))
    if checkpoint_every is not None:
        if study.checkpoint_every not in (None, checkpoint_every):
            raise ValueError(f"checkpoint_every {checkpoint_every} contradicts the study's {study.checkpoint_every}")
        study = replace(study, checkpoint_every=checkpoint_every)
    for v in study.variants():
        for e in study.envs:
            t = study.treatment(v.treatment, e)
            genome = (t.sheets, *checked_shape(t.task, e))  # the task's controller shape, checked
            evolution.check_memory(study.population, genome, len(t.simulations), t.generations(study.generations))
    # nothing is written before the lock is held, and what is written before the first run starts
    # is taken back if the command fails by then: a refused `study run` leaves no trace
    had = (study_dir.is_dir(), (study_dir / LOCK).exists())
    try:
        study_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise runio.WriteError(exc.filename or study_dir, exc, "create") from None
    lock = StudyLock(study_dir)
    trace = _Trace(study_dir, *had)  # under the lock: what the study holds is then ours to restore
    try:
        study = prepare(study, study_dir)
        adopted = adopt(study, study_dir, adopt_from)
        statuses = {c: _status_or_retry(study, study_dir, c) for c in study.cells()}
        todo = run_order(study, statuses)
        finished = [c for c in study.cells() if statuses[c].state == "finished"]
        monitor = Monitor(study, study_dir, statuses, progress)
        # an adopted run is listed as such; a shorter one is then also resumed to this study's G
        done = [{"run": c.name, "action": "adopted"} for c in adopted]
        done += [{"run": c.name, "action": "skipped"} for c in finished if c not in adopted]
        failed: dict[str, str] = {}
        if not todo:
            monitor.close()
            return Summary(done, failed, False)
        cores = default_threads()
        try:
            if dask is None:
                workers = workers or max(1, min(cores, len(todo)))
                runner: PoolRunner | DaskRunner = PoolRunner(workers, cores, on_lost=monitor.lost)
            else:
                workers = workers or cores
                threads = threads or 1
                runner = DaskRunner(dask, workers, connect_timeout)
        except KeyboardInterrupt:  # while connecting: no run has started, so nothing is kept
            monitor.close()
            lock.release()
            trace.undo_unless_kept()
            return Summary(done, failed, True)
        trace.kept = True  # from here on, what is written is the study's
        sharing = f"{threads} simulator thread(s) each" if threads else f"{cores} cores shared among the runs going"
        monitor.start(runner.slots(), sharing)
        interrupted = False
        try:
            pending: dict = {}  # future -> cell: the runs handed to the runner
            waiting = list(todo)  # the rest, in run order
            waits_for = {c: covering(study, c) for c in todo}  # a covered run waits for the one covering it

            def hand_out() -> None:
                # as many runs as the runner has slots (read each time: a cluster may grow), each
                # the first in order whose run to wait for (if any) is done
                unfinished = set(pending.values()) | set(waiting)
                while waiting and len(pending) < runner.slots():
                    cell = next((c for c in waiting if waits_for[c] not in unfinished), None)
                    if cell is None:
                        return
                    waiting.remove(cell)
                    args = (study.to_dict(), str(study_dir), tuple(cell), threads, study.checkpoint_every, log)
                    pending[runner.submit(*args)] = cell

            hand_out()
            while pending:
                finished_now = runner.wait(list(pending), timeout=monitor.interval)
                for future in finished_now:
                    cell = pending.pop(future)
                    try:
                        record = future.result()
                    except KeyboardInterrupt:
                        raise
                    except BaseException as exc:  # one broken run must not stop the others
                        failed[cell.name] = str(exc) if isinstance(exc, RunFailed) else f"{type(exc).__name__}: {exc}"
                        monitor.failed(cell, failed[cell.name])
                        continue
                    record["finished_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
                    try:
                        append_log(study_dir, record)
                    except OSError as exc:  # the run is whole; only its cost is not counted
                        failed[cell.name] = f"finished, but log.jsonl lost its record: {runio.describe_os_error(exc)}"
                        monitor.failed(cell, failed[cell.name])
                        continue
                    done.append(record)
                    monitor.finished(cell, record)
                hand_out()
                monitor.update(len(pending), len(waiting))
        except KeyboardInterrupt:
            interrupted = True
            runner.interrupt()
        finally:
            runner.close()
            monitor.close()
        return Summary(done, failed, interrupted)
    except BaseException:
        lock.release()  # first: its file is then this command's to take back
        trace.undo_unless_kept()
        raise
    finally:
        lock.release()


class _Trace:
    """What a study directory holds before a `study run` writes to it, so that a command that fails
    before its first run starts (other settings, a study it cannot adopt from, a cluster it cannot
    reach, Ctrl-C) takes back what it wrote: study.json, adopted runs and their log lines, runs/,
    the lock and the directory itself when it made them."""

    def __init__(self, study_dir: Path, had_dir: bool, had_lock: bool):
        self.dir = study_dir
        self.kept = False
        self.had_dir, self.had_lock = had_dir, had_lock
        study_file, log, runs = study_dir / STUDY_FILE, study_dir / LOG, study_dir / RUNS
        self.study_json = study_file.read_bytes() if study_file.is_file() else None
        self.log_size = log.stat().st_size if log.is_file() else None
        self.runs = set(os.listdir(runs)) if runs.is_dir() else None

    def undo_unless_kept(self) -> None:
        """Called with the lock released, on failure. Best effort: the failure itself is what to report."""
        if self.kept or not self.dir.is_dir():
            return
        try:
            self._undo()
        except OSError:
            pass

    def _undo(self) -> None:
        d = self.dir
        if self.study_json is None:
            (d / STUDY_FILE).unlink(missing_ok=True)
        elif (d / STUDY_FILE).read_bytes() != self.study_json:
            runio.atomic_write(d / STUDY_FILE, self.study_json)
        if self.log_size is None:
            (d / LOG).unlink(missing_ok=True)
        elif (d / LOG).stat().st_size != self.log_size:
            os.truncate(d / LOG, self.log_size)
        if (d / RUNS).is_dir():
            for name in set(os.listdir(d / RUNS)) - (self.runs or set()):
                shutil.rmtree(d / RUNS / name, ignore_errors=True)  # runs adopted by this command
            if self.runs is None:
                (d / RUNS).rmdir()
        if not self.had_lock:
            (d / LOCK).unlink(missing_ok=True)
        if not self.had_dir and not os.listdir(d):
            d.rmdir()


def adopt(study: Study, study_dir: Path, sources) -> list[Cell]:
    """Copy into `study_dir` every finished run of another study that is one of this study's cells
    and not started here: the same treatment, E, seed, methods, P and simulator, and a budget G up
    to this study's (a shorter run is then extended: the same bytes as running the longer budget
    from the start, as `evolution.resume` guarantees). Its log lines come along, marked
    `adopted_from`, so the cost tables still count what it took. Call under the lock."""
    adopted = []
    studies = [(source, _adoptable(study, study_dir, source)) for source in map(Path, sources)]  # all, first
    for source, theirs in studies:
        records = read_log(source)
        for cell in study.cells():
            if cell in adopted or run_status(study, study_dir, cell).state != "new":
                continue
            try:
                if run_status(theirs, source, cell).state != "finished":
                    continue
            except RunDirError:
                continue  # damaged there: not worth copying
            target = run_dir(study_dir, cell)
            staging = target.with_name(target.name + ".adopting")
            shutil.rmtree(staging, ignore_errors=True)
            shutil.copytree(run_dir(source, cell), staging)
            os.replace(staging, target)  # a run directory appears whole or not at all
            for r in records:
                if r.get("run") == cell.name:
                    append_log(study_dir, {**r, "adopted_from": str(source)})
            adopted.append(cell)
    return adopted


def _adoptable(study: Study, study_dir: Path, source: Path) -> Study:
    """The study at `source`, if its runs can be this study's: the same task and settings but for a
    shorter budget; a RunDirError naming what differs otherwise."""
    if source.resolve() == Path(study_dir).resolve():
        raise ValueError(f"{source}: a study cannot adopt runs from itself")
    theirs = load_study(source)  # a study directory, or a RunDirError naming it
    if theirs.task != study.task:
        raise RunDirError(
            f"{source}: its runs are of task {theirs.task}, this study's of task {study.task}, so none can be adopted"
        )
    there, here = theirs.settings(), study.settings()
    differ = unextendable(there, here)
    if differ:
        raise RunDirError(
            f"{source}: its runs are not this study's ("
            + "; ".join(f"{k} {there[k]!r} there, {here[k]!r} here" for k in differ)
            + "), so none can be adopted"
        )
    return theirs


def _status_or_retry(study: Study, study_dir: Path, cell: Cell) -> RunStatus:
    """A run whose files cannot be read is still handed to a worker: it meets the same
    error there and is reported as failed by name, while the other runs go on."""
    try:
        return run_status(study, study_dir, cell)
    except RunDirError:
        target = study.treatment(cell.treatment, cell.envs).generations(study.generations)
        return RunStatus("partial", 0, target)
