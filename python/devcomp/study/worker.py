"""One run brought to completion in a worker process (a local pool's or a Dask worker's), on the
simulator threads it is given.

Runs are the unit of work: each is one call of `run_one` driving `devcomp.evolution`; nothing
here schedules within a run. A pool worker shares its pool's cores among the runs going
(`Cores`), and stops, saving its run's last generation, on SIGINT, SIGTERM or its parent's death.
"""

from __future__ import annotations

import os
import pickle
import signal
import socket
import threading
import time
from pathlib import Path
from typing import Any

from .. import evolution, runio, tasks
from ..interrupt import interrupt_on_signals, stopping
from ..runio import RunDirError
from . import simcache
from .model import Cell, RunStatus, Study, append_log, keeps_cache, run_dir, run_status

_pool_cores: tuple[int, Any] | None = None  # in a pool worker: (the pool's cores, its RunsGoing)


class RunsGoing:
    """The runs going in a local pool, shared by its workers: one count per worker slot, so that a
    run whose worker was killed stops counting when its slot gets a fresh worker (`clear`)."""

    def __init__(self, counts, slot: int):
        self.counts, self.slot = counts, slot  # counts: a multiprocessing Array("i", workers)

    @property
    def value(self) -> int:
        return sum(self.counts[:])

    def add(self, step: int) -> None:
        with self.counts.get_lock():
            self.counts[self.slot] += step

    def clear(self) -> None:
        with self.counts.get_lock():
            self.counts[self.slot] = 0


class Cores:
    """The simulator threads of one run: a fixed count, or a share of a local pool's cores.

    A shared run asks before each batch of simulations, so when one run ends the runs still
    going take up its cores from their next generation (results do not depend on threads).
    It also measures the core-seconds given to the run, which the study log's cost counts.
    """

    def __init__(self, threads: int | None, clock=time.monotonic):
        if threads is not None:
            self.cores, self.running = threads, None
        elif _pool_cores is None:
            raise RuntimeError("threads=None shares a local pool's cores: give a count outside a pool worker")
        else:
            self.cores, self.running = _pool_cores
        self.clock = clock
        self.core_seconds = 0.0

    def __enter__(self):
        self._count(+1)
        self.started = self.since = self.clock()
        self.threads = self._share()
        return self

    def __call__(self) -> int:
        self._charge()
        self.threads = self._share()
        return self.threads

    def __exit__(self, *exc):
        self._charge()
        self._count(-1)

    @property
    def mean(self) -> float:
        """Threads on average so far: seconds x this is the core-seconds given."""
        elapsed = self.since - self.started
        return self.core_seconds / elapsed if elapsed > 0 else float(self.threads)

    def _share(self) -> int:
        if self.running is None:
            return self.cores
        return max(1, self.cores // max(1, self.running.value))

    def _count(self, step: int):
        if self.running is not None:
            self.running.add(step)

    def _charge(self):
        now = self.clock()
        self.core_seconds += (now - self.since) * self.threads
        self.since = now


def run_one(
    study_dict: dict, study_dir: str, cell: tuple, threads: int | None, checkpoint_every: int, log=None
) -> dict:
    """Bring one run to completion: start it, resume it, or see that it is done.

    The unit of work of both the local pool and Dask (a top-level function of
    plain arguments, so it pickles). Returns what the study log records.
    `threads`: a count, or None in a local pool worker: a share of the pool's cores. `log`: a
    tracker (logger, uri) the run is sent to, grouped under the study directory's name.
    """
    if stopping():
        # an interrupted pool worker may still be handed the call queued behind its run
        raise KeyboardInterrupt("interrupted before this run started")
    study, cell = Study.from_dict(study_dict), Cell(*cell)
    d = run_dir(study_dir, cell)
    damage = None
    try:
        status = run_status(study, study_dir, cell)
    except runio.DamagedFileError as exc:
        # a table or champion file is unreadable: the resume below rewrites it from the checkpoint
        # (byte for byte, as `experiment --resume` does), or fails naming the checkpoint
        damage = str(exc)
        status = RunStatus("partial", 0, study.treatment(cell.treatment, cell.envs).generations(study.generations))
    cores = Cores(threads)
    record = {
        "run": cell.name,
        "host": socket.gethostname(),
        "threads": threads or 1,
        "from_generation": status.completed,
        "generations": status.target,
    }
    if damage is not None:
        record["damage"] = damage
    if status.state == "finished":
        return {**record, "action": "skipped", "seconds": 0.0, "simulations": 0}
    before = int(runio.read_table(d)["simulations"][-1]) if status.completed else 0
    known = len(runio.read_provenance(d))  # attempts recorded before this one
    started = time.monotonic()
    # [generation, distinct genomes] at each checkpoint this attempt writes: whether a population has
    # collapsed to copies of one genome, checkable later (the run files keep only the last population)
    checkpoints: list[list[int]] = []

    def saved(generation: int, genomes) -> None:
        checkpoints.append([generation, evolution.distinct_genomes(genomes)])

    cache = _cache(study, study_dir, cell)
    evaluator = None if cache is None else cache.evaluator(study.treatment(cell.treatment, cell.envs).evaluate_batch)

    try:
        with cores:
            tracked = (log, Path(study_dir).name, cell.name)
            result = _run_or_resume(study, d, cell, status, cores, checkpoint_every, saved, evaluator, tracked)
    except KeyboardInterrupt:
        record["threads"] = cores.mean
        _record_provenance(record, d, known)
        if cache is not None:
            record["cached"] = cache.hits  # simulations answered from the cache, not run
        # the engine saved its last generation: log what this attempt cost, so a study's measured
        # core-hours count work done across interruptions too (the study process may be gone)
        try:
            done = int(runio.read_table(d)["simulations"][-1]) if (d / runio.TABLE).exists() else 0
        except RunDirError:
            done = 0  # unreadable: the next study run repairs it; the interrupt is what matters
        if done > before:
            try:
                append_log(
                    study_dir,
                    {
                        **record,
                        "action": "interrupted",
                        "seconds": time.monotonic() - started,
                        "simulations": done - before,
                        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                        "checkpoints": checkpoints,
                    },
                )
            except OSError:
                pass  # a full or read-only disk: only the cost goes uncounted; the interrupt is what matters
        raise
    seconds = time.monotonic() - started
    action = "started" if status.state == "new" else ("repaired" if damage else "resumed")
    if cache is not None:
        record["cached"] = cache.hits
    _record_provenance(record, d, known)
    return {
        **record,
        "threads": cores.mean,
        "action": action,
        "seconds": seconds,
        "simulations": int(result.table["simulations"][-1]) - before,
        "evaluations": int(result.table["evaluations"][-1]),
        "champion_min_fitness": result.champion.min_fitness,
        "checkpoints": checkpoints,
    }


def _record_provenance(record: dict, d: Path, known: int) -> None:
    """Put this attempt's provenance into its log record: the record the run's provenance.json got
    past the `known` it held before, if the attempt got as far as writing one."""
    attempts = runio.read_provenance(d)
    if len(attempts) > known:
        record["provenance"] = attempts[-1]


class RunFailed(Exception):
    """A run's failure, as one line naming its kind, standing in for an exception that could not
    travel back from a local pool's worker."""


class WorkerLost(RunFailed):
    """A run whose local pool worker died under it (a signal, as the kernel's OOM killer sends) in
    every attempt it was given."""


def serve_pool(conn, parent: int, cores: int, going: RunsGoing) -> None:
    """A local pool worker: runs handed over `conn` one at a time (`run_in_pool`'s arguments), each
    answered with ("done", record) or ("failed", exception); None or a closed pipe ends it.

    A worker of its own per slot, so that one worker's death is its own run's alone: the study
    process sees the pipe close with no answer and hands the run to a fresh worker.
    """
    init_pool_worker(parent, cores, going)
    while True:
        try:
            args = conn.recv()
        except (EOFError, OSError, KeyboardInterrupt):  # the study process is gone, or stops us idle
            return
        if args is None:
            return
        try:
            answer: tuple[str, Any] = ("done", run_in_pool(*args))
        except BaseException as exc:  # KeyboardInterrupt too: the study process re-raises it
            answer = ("failed", exc)
        try:
            conn.send(answer)
        except (EOFError, OSError, KeyboardInterrupt):
            return


def run_in_pool(*args) -> dict:
    """`run_one` in a local pool's worker, its failure made fit to send back.

    The pool pickles a worker's exception to its parent; one that cannot be rebuilt there breaks
    the pool and ends every run going with BrokenProcessPool, hiding the cause. Such a one is sent
    as RunFailed, its kind and message kept, so it stays its own run's failure.
    """
    try:
        return run_one(*args)
    except Exception as exc:
        if _travels(exc):
            raise
        failure = RunFailed(f"{type(exc).__name__}: {exc}")
    # raised out here, with no context: once Dask is imported (tblib), the context is pickled too
    raise failure


def _travels(exc: BaseException) -> bool:
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:
        return False
    return True


def _cache(study: Study, study_dir, cell: Cell) -> simcache.SimCache | None:
    """The run's simulation cache, where another run of the study can share its simulations."""
    if not keeps_cache(study, cell):
        return None
    folder = Path(study_dir) / simcache.FOLDER / f"seed{cell.seed}"
    return simcache.SimCache(folder, cell.name, tasks.get(study.task), cell.envs)


def _run_or_resume(
    study: Study,
    d: Path,
    cell: Cell,
    status: RunStatus,
    threads: evolution.Threads,
    checkpoint_every,
    on_save,
    evaluator=None,
    tracked=(None, None, None),
):
    log = dict(zip(("log", "log_group", "log_name"), tracked))
    if status.state == "new":
        return evolution.run(
            cell.treatment,
            cell.envs,
            cell.seed,
            study.population,
            study.generations,
            config=study.sim,
            threads=threads,
            reuse=study.reuse,
            out=d,
            checkpoint_every=checkpoint_every,
            selection=cell.variant.selection_name,
            mutation=cell.variant.mutation_name,
            on_save=on_save,
            task=study.task,
            evaluator=evaluator,
            **log,
        )
    return evolution.resume(
        d,
        generations=study.generations,
        threads=threads,
        checkpoint_every=checkpoint_every,
        on_save=on_save,
        evaluator=evaluator,
        **log,
    )


def init_pool_worker(parent: int, cores: int, running: RunsGoing) -> None:
    """Pool worker setup: share the pool's `cores` among its `running` runs (a shared
    count), and stop (saving the last generation) if the study process dies.

    An orphaned worker would go on writing a run that the next `study run` also
    resumes. SIGINT makes the engine save and exit; a few seconds later, exit anyway.
    """
    global _pool_cores
    _pool_cores = (cores, running)
    interrupt_on_signals()

    def watch():
        while os.getppid() == parent:
            time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(30.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()
