"""Where a study's runs go: a local pool of processes, or Dask tasks (a LocalCluster, a scheduler,
Slurm or PBS through devcomp.cluster). Both hand out `worker.run_one` (the pool through
`worker.serve_pool`), one run per call, and answer the same calls: slots, submit, wait,
interrupt and close.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import time
from collections.abc import Callable
from concurrent.futures import Future
from multiprocessing import connection

from .. import cluster
from .model import Cell
from .worker import RunsGoing, WorkerLost, run_one, serve_pool

ALLOWED_FAILURES = 3  # retries of a run whose worker died, as Dask's distributed.scheduler.allowed-failures


class _Job:
    def __init__(self, args: tuple):
        self.args = args
        self.future: Future = Future()
        self.deaths: list[str] = []  # "pid N killed by SIGKILL", one per attempt lost

    @property
    def name(self) -> str:
        return Cell(*self.args[2]).name


class _Worker:
    """One spawned process of the pool (a fresh interpreter: no forked threads or ODE state) and the
    pipe its runs go over, one at a time."""

    def __init__(self, context, slot: int, going: RunsGoing, cores: int):
        self.slot, self.going = slot, going
        self.conn, theirs = context.Pipe()
        self.process = context.Process(target=serve_pool, args=(theirs, os.getpid(), cores, going))
        self.process.start()
        theirs.close()
        self.job: _Job | None = None


class PoolRunner:
    """A local pool of spawned processes, one run at a time each.

    A worker that dies (SIGKILL, as the kernel's OOM killer sends; a crash) is that run's alone: the
    others go on, its slot gets a fresh worker, and the run is handed to it again, resuming from its
    checkpoint, up to ALLOWED_FAILURES times, as Dask does with a lost worker. A run whose worker
    dies in every attempt fails as WorkerLost, naming the signal. `on_lost(run, text)` is told of
    each death that is retried.
    """

    def __init__(self, workers: int, cores: int, on_lost: Callable[[str, str], None] | None = None):
        self.context = multiprocessing.get_context("spawn")
        self.cores, self.on_lost = cores, on_lost
        counts = self.context.Array("i", workers)
        self.pool = [_Worker(self.context, slot, RunsGoing(counts, slot), cores) for slot in range(workers)]

    def slots(self) -> int:
        return len(self.pool)

    def submit(self, *args) -> Future:
        job = _Job(args)
        self._hand(job, next(w for w in self.pool if w.job is None))
        return job.future

    def _hand(self, job: _Job, worker: _Worker) -> None:
        worker.job = job
        try:
            worker.conn.send(job.args)
        except OSError:  # it died idle: the pipe is closed; the next wait finds its death
            pass

    def wait(self, futures, timeout):
        busy = [w for w in self.pool if w.job is not None]
        ready = set(connection.wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout))
        done = set()
        for w in busy:
            if w.conn in ready or w.process.sentinel in ready:
                future = self._collect(w)
                if future is not None:
                    done.add(future)
        return done

    def _collect(self, worker: _Worker) -> Future | None:
        """The future of the worker's job once it is answered, or failed for good; None if retried."""
        job = worker.job
        assert job is not None
        try:
            if worker.conn.poll():
                kind, value = worker.conn.recv()
                worker.job = None
                if kind == "done":
                    job.future.set_result(value)
                else:
                    job.future.set_exception(value)
                return job.future
        except (EOFError, OSError):
            pass  # the pipe closed with no answer: the worker is gone
        worker.process.join()
        code = worker.process.exitcode
        how = f"killed by {signal.Signals(-code).name}" if code is not None and code < 0 else f"exit status {code}"
        job.deaths.append(f"pid {worker.process.pid} {how}")
        fresh = self._replace(worker)
        if len(job.deaths) <= ALLOWED_FAILURES:
            if self.on_lost is not None:
                self.on_lost(
                    job.name,
                    f"its worker process (pid {worker.process.pid}) was {how}; attempt {len(job.deaths) + 1} "
                    "resumes it from its last checkpoint on a fresh worker",
                )
            self._hand(job, fresh)
            return None
        job.future.set_exception(
            WorkerLost(
                f"its worker process died in each of its {len(job.deaths)} attempts ({', '.join(job.deaths)}), "
                "as the kernel's OOM killer does when memory runs out (dmesg names it); the run keeps its last "
                "checkpoint"
            )
        )
        return job.future

    def _replace(self, worker: _Worker) -> _Worker:
        worker.conn.close()
        worker.going.clear()  # the dead worker's run no longer takes a share of the cores
        fresh = _Worker(self.context, worker.slot, worker.going, self.cores)
        self.pool[worker.slot] = fresh
        return fresh

    def interrupt(self):
        # Ctrl-C in a terminal reaches the workers too; a `kill -INT` of this process
        # alone does not, so pass it on: each running run saves its last generation.
        for w in self.pool:
            try:
                os.kill(w.process.pid, signal.SIGINT)
            except ProcessLookupError:
                pass

    def close(self):
        # a busy worker answers its run first (on interrupt: after saving it), then reads the None
        for w in self.pool:
            try:
                w.conn.send(None)
            except OSError:
                pass
        for w in self.pool:
            while w.process.is_alive():
                try:
                    if w.conn.poll(0.2):
                        w.conn.recv()  # an answer no one waits for now: read, so its send never blocks
                except (EOFError, OSError):
                    break
            w.process.join()
            w.conn.close()


class DaskRunner:
    """Runs as Dask tasks, wherever devcomp.cluster.connect puts them (LocalCluster, scheduler, Slurm, PBS)."""

    def __init__(self, target: str | cluster.JobQueue, workers: int, connect_timeout: float = cluster.CONNECT_TIMEOUT):
        self.deployment = cluster.connect(target, workers=workers, timeout=connect_timeout)
        self.client = self.deployment.client

    def slots(self) -> int:
        return self.deployment.slots()

    def submit(self, study_dict, study_dir, cell, threads, checkpoint_every, log=None):
        # pure=False: a rerun of the same cell is new work (it may resume further on);
        # absolute: a worker's working directory is its own
        return self.client.submit(
            run_one,
            study_dict,
            os.path.abspath(study_dir),
            cell,
            threads,
            checkpoint_every,
            log,
            pure=False,
            key=f"devcomp-{Cell(*cell).name}-{time.time_ns()}",
        )

    def wait(self, futures, timeout):
        from dask.distributed import TimeoutError as DaskTimeout, wait as dask_wait

        try:
            return dask_wait(futures, timeout=timeout, return_when="FIRST_COMPLETED").done
        except (DaskTimeout, TimeoutError):
            return set()

    def interrupt(self):
        # close() cancels; a killed task loses at most the generations since its checkpoint.
        # A LocalCluster's shutdown races with its busy workers: nothing it logs then is news.
        if self.deployment.cluster is not None:
            logging.getLogger("distributed").setLevel(logging.CRITICAL)

    def close(self):
        self.deployment.close()
