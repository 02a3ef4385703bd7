"""python -m devcomp.study: many runs (treatments x E x seeds), on this machine or a Dask cluster.

    python -m devcomp.study run --preset repro-e2 --out studies/repro-e2
    python -m devcomp.study run --treatments dc control --envs 2 3 --seeds 20 \\
        --population 50 --generations 300 --out studies/mine --dask tcp://head:8786
    python -m devcomp.study analyze studies/repro-e2        # tables, tests, figures: STUDY_DIR/report/

A study directory holds `study.json` (the grid and the shared settings), one run
directory per cell under `runs/` in the experiment's own format, and `log.jsonl`
(one line per run attempt: how long it took, on how many threads). Running the
same study again skips finished runs and resumes interrupted ones from their
checkpoints. Runs are the unit of work: each is one process (a local pool
worker or a Dask task) driving `devcomp.evolution`; nothing here schedules.
See docs/study.md.
"""
from __future__ import annotations

import argparse
import fcntl
import json
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, NamedTuple, Optional

import numpy as np

from . import cluster, evolution, runio
from .runio import RunDirError
from .sim import ENVIRONMENTS, SimConfig, default_threads
from .treatments import TREATMENTS, make_treatment

PROG = "python -m devcomp.study"
STUDY_FORMAT = "devcomp-study-1"
STUDY_FILE = "study.json"
RUNS = "runs"
LOG = "log.jsonl"
LOCK = ".lock"
REPORT = "report"


class StudyPreset(NamedTuple):
    treatments: tuple
    envs: tuple
    seeds: int
    population: int
    generations: int  # control-equivalent budget, as in devcomp.evolution


#: `paper`: the published grid (a cluster job, see docs/study.md for its cost).
#: `repro-e2`: our reproduction on 2 cores in about an hour (docs/results/report.md).
#: `tiny`: a smoke test of the machinery in seconds (pair it with --steps).
PRESETS = {
    "paper": StudyPreset(("dc", "control", "random", "reverse-dc"), (2, 3, 4), 100, 200, 1500),
    "repro-e2": StudyPreset(("dc", "control", "random", "reverse-dc"), (2,), 10, 20, 120),
    "tiny": StudyPreset(("dc", "control"), (2,), 3, 4, 6),
}

#: The order treatments are listed in tables and figures.
TREATMENT_ORDER = ("dc", "reverse-dc", "control", "random")


# ---------------------------------------------------------------- the study definition

@dataclass(frozen=True)
class Study:
    """A grid of treatments x E x seeds with shared settings."""

    treatments: tuple
    envs: tuple
    seeds: tuple
    population: int
    generations: int          # control-equivalent budget
    sim: SimConfig = SimConfig()
    reuse: bool = True

    def __post_init__(self):
        for name in self.treatments:
            make_treatment(name, 1)  # raises ValueError naming a bad treatment
        for e in self.envs:
            make_treatment("control", e)  # and a bad E
        if not (self.treatments and self.envs and self.seeds):
            raise ValueError("a study needs at least one treatment, one E and one seed")
        for what in ("treatments", "envs", "seeds"):
            values = getattr(self, what)
            if len(set(values)) != len(values):
                raise ValueError(f"{what} repeat a value: {list(values)}")
        if min(self.seeds) < 0:
            raise ValueError(f"seeds must be non-negative, got {list(self.seeds)}")
        for what in ("population", "generations"):
            evolution.positive_integer(what, getattr(self, what))
        for name in self.treatments:
            if make_treatment(name, 1).generations(self.generations) < 1:
                raise ValueError(f"generations must be at least 2 for {name} (it runs half the "
                                 f"control-equivalent budget), got {self.generations}")

    def cells(self) -> List["Cell"]:
        """Every run, in grid order (treatment, E, seed)."""
        return [Cell(t, e, s) for t in self.treatments for e in self.envs for s in self.seeds]

    def settings(self) -> dict:
        """What every run shares; runs made with other settings do not belong to this study."""
        return {"population": self.population, "generations": self.generations,
                "sim": self.sim.to_dict(), "reuse": self.reuse}

    def to_dict(self) -> dict:
        return {"format": STUDY_FORMAT, "treatments": list(self.treatments), "envs": list(self.envs),
                "seeds": list(self.seeds), **self.settings()}

    @classmethod
    def from_dict(cls, d: dict) -> "Study":
        return cls(treatments=tuple(d["treatments"]), envs=tuple(d["envs"]), seeds=tuple(d["seeds"]),
                   population=d["population"], generations=d["generations"], sim=SimConfig(**d["sim"]),
                   reuse=d["reuse"])


class Cell(NamedTuple):
    treatment: str
    envs: int
    seed: int

    @property
    def name(self) -> str:
        return f"{self.treatment}-E{self.envs}-seed{self.seed}"


def expected_share(treatment: str, envs: int) -> float:
    """Share of the nominal simulations a run actually simulates (docs/evolution.md), for planning."""
    if treatment in ("dc", "reverse-dc"):
        return 3 / (2 * (envs + 1))
    return 1.0


def cell_cost(study: Study, cell: Cell) -> float:
    """Expected simulations of one run: what the ETA and the longest-first order go by."""
    t = make_treatment(cell.treatment, cell.envs)
    generations = t.generations(study.generations)
    per_generation = study.population * len(t.simulations)
    # generation 0 simulates everything; later ones only what a mutation changed
    return per_generation * (1 + (generations - 1) * expected_share(cell.treatment, cell.envs))


def load_study(study_dir) -> Study:
    path = Path(study_dir) / STUDY_FILE
    d = runio.read_json(path)
    if d.get("format") != STUDY_FORMAT:
        raise RunDirError(f"{path}: format {d.get('format')!r}, expected {STUDY_FORMAT!r}")
    try:
        return Study.from_dict(d)
    except (KeyError, TypeError, ValueError) as exc:
        raise RunDirError(f"{path}: not a usable study definition ({exc!r})") from None


def run_dir(study_dir, cell: Cell) -> Path:
    return Path(study_dir) / RUNS / cell.name


# ---------------------------------------------------------------- the state of one run

class RunStatus(NamedTuple):
    state: str        # "new", "partial" or "finished"
    completed: int    # generations in its generations.csv
    target: int       # generations the study asks of it


def run_status(study: Study, study_dir, cell: Cell) -> RunStatus:
    """Where a run stands, from its files; a run of other settings is a RunDirError.

    Finished means: the table and champions.npz hold every generation and
    champion.npz is the champion of the table's last row. (The engine writes
    checkpoint, table, champions, champion in that order, so a run killed
    between two of them has stale files, which its resume rewrites.)
    """
    d = run_dir(study_dir, cell)
    target = make_treatment(cell.treatment, cell.envs).generations(study.generations)
    if not (d / runio.CONFIG).exists():
        return RunStatus("new", 0, target)
    config = runio.read_json(d / runio.CONFIG)
    theirs = {"treatment": config.get("treatment"), "envs": config.get("envs"), "seed": config.get("seed"),
              "population": config.get("population"), "generations": config.get("budget_generations"),
              "sim": config.get("sim"), "reuse": config.get("reuse")}
    ours = {"treatment": cell.treatment, "envs": cell.envs, "seed": cell.seed, **study.settings()}
    if theirs != ours:
        diff = "; ".join(f"{k} {theirs[k]!r}, the study's {ours[k]!r}" for k in ours if theirs[k] != ours[k])
        raise RunDirError(f"{d}: a run of other settings ({diff})")
    if not (d / runio.TABLE).exists():
        return RunStatus("partial", 0, target)
    table = evolution.load_table(d)
    if len(table) == target and (d / runio.CHAMPION).exists() and (d / runio.CHAMPIONS).exists() \
            and len(evolution.load_champion_genomes(d)) == target:
        champion = evolution.load_champion(d)
        if champion.score == table["score"][-1] and champion.min_fitness == table["fitness_min"][-1]:
            return RunStatus("finished", target, target)
    return RunStatus("partial", len(table), target)


_stopping = False  # set once this process was told to stop


def run_one(study_dict: dict, study_dir: str, cell: tuple, threads: int, checkpoint_every: int) -> dict:
    """Bring one run to completion: start it, resume it, or see that it is done.

    The unit of work of both the local pool and Dask (a top-level function of
    plain arguments, so it pickles). Returns what the study log records.
    """
    if _stopping:
        # an interrupted pool worker may still be handed the call queued behind its run
        raise KeyboardInterrupt("interrupted before this run started")
    study, cell = Study.from_dict(study_dict), Cell(*cell)
    d = run_dir(study_dir, cell)
    status = run_status(study, study_dir, cell)
    record = {"run": cell.name, "host": socket.gethostname(), "threads": threads,
              "from_generation": status.completed, "generations": status.target}
    if status.state == "finished":
        return {**record, "action": "skipped", "seconds": 0.0, "simulations": 0}
    before = int(evolution.load_table(d)["simulations"][-1]) if status.completed else 0
    started = time.monotonic()
    if status.state == "new":
        result = evolution.run(cell.treatment, cell.envs, cell.seed, study.population, study.generations,
                               config=study.sim, threads=threads, reuse=study.reuse, out=d,
                               checkpoint_every=checkpoint_every)
    else:
        result = evolution.resume(d, threads=threads, checkpoint_every=checkpoint_every)
    seconds = time.monotonic() - started
    return {**record, "action": "started" if status.state == "new" else "resumed", "seconds": seconds,
            "simulations": int(result.table["simulations"][-1]) - before,
            "evaluations": int(result.table["evaluations"][-1]),
            "champion_min_fitness": result.champion.min_fitness}


# ---------------------------------------------------------------- running a study

def prepare(study: Study, study_dir) -> None:
    """Write study.json; an existing study must have the same shared settings.

    The grid may change (more seeds, another E): the new cells are added and the
    existing runs stay valid. Other settings would make the runs incomparable.
    """
    study_dir = Path(study_dir)
    path = study_dir / STUDY_FILE
    if path.exists():
        old = load_study(study_dir)
        if old.settings() != study.settings():
            diff = "; ".join(f"{k} {old.settings()[k]!r} there, {study.settings()[k]!r} here"
                             for k in study.settings() if old.settings()[k] != study.settings()[k])
            raise RunDirError(f"{path}: the study was made with other settings ({diff})")
    (study_dir / RUNS).mkdir(parents=True, exist_ok=True)
    runio.atomic_write(path, runio.json_bytes(study.to_dict()))


class _Lock:
    """One `study run` per study directory at a time (two would write the same runs)."""

    def __init__(self, study_dir: Path):
        self.file = open(study_dir / LOCK, "a")
        try:
            fcntl.flock(self.file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.file.close()
            raise RunDirError(f"{study_dir}: another `study run` is working on it") from None

    def release(self):
        self.file.close()


def _append_log(study_dir: Path, record: dict) -> None:
    with open(study_dir / LOG, "a") as f:
        f.write(json.dumps(record, sort_keys=True) + "\n")
        f.flush()
        os.fsync(f.fileno())


def read_log(study_dir) -> List[dict]:
    path = Path(study_dir) / LOG
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            pass  # a line cut by a crash; the run itself is in its directory
    return records


def interrupt_on_signals() -> None:
    """SIGINT and SIGTERM raise KeyboardInterrupt, which makes the engine save its last generation.

    Set explicitly: a process started in the background by a non-interactive shell
    (`nohup ... &`) inherits SIGINT ignored, and SIGTERM would otherwise kill at once.
    """
    def stop(signum, frame):
        global _stopping
        _stopping = True
        raise KeyboardInterrupt(signal.Signals(signum).name)
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)


def _worker_init(parent: int) -> None:
    """Pool worker initializer: stop (saving the last generation) if the study process dies.

    An orphaned worker would go on writing a run that the next `study run` also
    resumes. SIGINT makes the engine save and exit; a few seconds later, exit anyway.
    """
    interrupt_on_signals()

    def watch():
        while os.getppid() == parent:
            time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(30.0)
        os._exit(1)
    threading.Thread(target=watch, daemon=True).start()


class Summary(NamedTuple):
    done: List[dict]        # log records of this invocation (skipped, started, resumed)
    failed: Dict[str, str]  # run name -> error
    interrupted: bool


def run_study(study: Study, study_dir, *, workers: Optional[int] = None, threads: Optional[int] = None,
              dask: Optional[str] = None, checkpoint_every: int = 10,
              progress: Optional[str] = None) -> Summary:
    """Run every unfinished cell of `study` into `study_dir`, longest first.

    Local pool by default: `workers` processes (default: one per core, at most one
    per run), each run's simulations on `threads` threads (default: the cores
    shared out among the workers). `dask`: a scheduler address or file, "local" for a
    LocalCluster of `workers` single-threaded processes, or a `cluster.JobQueue`
    (Slurm, PBS); see devcomp.cluster.connect. `progress`: None, "bar", "log".
    """
    study_dir = Path(study_dir)
    prepare(study, study_dir)
    lock = _Lock(study_dir)
    try:
        statuses = {c: _status_or_retry(study, study_dir, c) for c in study.cells()}
        todo = sorted((c for c in study.cells() if statuses[c].state != "finished"),
                      key=lambda c: -cell_cost(study, c))
        finished = [c for c in study.cells() if statuses[c].state == "finished"]
        monitor = _Monitor(study, study_dir, statuses, progress)
        done = [{"run": c.name, "action": "skipped"} for c in finished]
        failed: Dict[str, str] = {}
        if not todo:
            monitor.close()
            return Summary(done, failed, False)
        cores = default_threads()
        if dask is None:
            workers = workers or max(1, min(cores, len(todo)))
            threads = threads or max(1, cores // workers)
            runner = _PoolRunner(workers)
        else:
            workers = workers or cores
            threads = threads or 1
            runner = _DaskRunner(dask, workers)
        monitor.start(runner.slots(), threads)
        interrupted = False
        try:
            pending = {runner.submit(study.to_dict(), str(study_dir), tuple(c), threads, checkpoint_every): c
                       for c in todo}
            while pending:
                finished_now = runner.wait(list(pending), timeout=monitor.interval)
                for future in finished_now:
                    cell = pending.pop(future)
                    try:
                        record = future.result()
                    except KeyboardInterrupt:
                        raise
                    except BaseException as exc:  # one broken run must not stop the others
                        failed[cell.name] = f"{type(exc).__name__}: {exc}"
                        monitor.failed(cell, failed[cell.name])
                        continue
                    record["finished_at"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
                    _append_log(study_dir, record)
                    done.append(record)
                    monitor.finished(cell, record)
                monitor.update(len(pending))
        except KeyboardInterrupt:
            interrupted = True
            runner.interrupt()
        finally:
            runner.close()
            monitor.close()
        return Summary(done, failed, interrupted)
    finally:
        lock.release()


def _status_or_retry(study: Study, study_dir: Path, cell: Cell) -> RunStatus:
    """A run whose files cannot be read is still handed to a worker: it meets the same
    error there and is reported as failed by name, while the other runs go on."""
    try:
        return run_status(study, study_dir, cell)
    except RunDirError:
        target = make_treatment(cell.treatment, cell.envs).generations(study.generations)
        return RunStatus("partial", 0, target)


class _PoolRunner:
    """A local pool of spawned processes (a fresh interpreter: no forked threads or ODE state)."""

    def __init__(self, workers: int):
        self.workers = workers
        self.pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                        initializer=_worker_init, initargs=(os.getpid(),))

    def slots(self) -> int:
        return self.workers

    def submit(self, *args):
        return self.pool.submit(run_one, *args)

    def wait(self, futures, timeout):
        return wait(futures, timeout=timeout, return_when=FIRST_COMPLETED).done

    def interrupt(self):
        # Ctrl-C in a terminal reaches the workers too; a `kill -INT` of this process
        # alone does not, so pass it on: each running run saves its last generation.
        for child in multiprocessing.active_children():
            try:
                os.kill(child.pid, signal.SIGINT)
            except ProcessLookupError:
                pass

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


class _DaskRunner:
    """Runs as Dask tasks, wherever devcomp.cluster.connect puts them (LocalCluster, scheduler, Slurm, PBS)."""

    def __init__(self, address, workers: int):
        self.deployment = cluster.connect(address, workers=workers)
        self.client = self.deployment.client

    def slots(self) -> int:
        return self.deployment.slots()

    def submit(self, study_dict, study_dir, cell, threads, checkpoint_every):
        # pure=False: a rerun of the same cell is new work (it may resume further on)
        # absolute: a worker's working directory is its own
        study_dir = os.path.abspath(study_dir)
        return self.client.submit(run_one, study_dict, study_dir, cell, threads, checkpoint_every,
                                  pure=False, key=f"devcomp-{Cell(*cell).name}-{time.time_ns()}")

    def wait(self, futures, timeout):
        from dask.distributed import wait as dask_wait
        from dask.distributed import TimeoutError as DaskTimeout
        try:
            return dask_wait(futures, timeout=timeout, return_when="FIRST_COMPLETED").done
        except (DaskTimeout, TimeoutError):
            return set()

    def interrupt(self):
        pass  # close() cancels; a killed task loses at most the generations since its checkpoint

    def close(self):
        self.deployment.close()


class _Monitor:
    """Runs done, running and left, and an ETA from the work done in this invocation.

    Work is counted in expected simulations (`cell_cost`); a running run's share
    is read from the rows of its generations.csv (written at each checkpoint).
    """

    interval = 5.0

    def __init__(self, study: Study, study_dir: Path, statuses: Dict[Cell, RunStatus], mode: Optional[str]):
        self.study, self.study_dir, self.mode = study, study_dir, mode
        self.cost = {c: cell_cost(study, c) for c in statuses}
        self.target = {c: s.target for c, s in statuses.items()}
        self.completed = {c: s.completed for c, s in statuses.items()}
        self.finished_cells = {c for c, s in statuses.items() if s.state == "finished"}
        self.failed_cells = set()
        self.total = sum(self.cost.values())
        self.start_work = self._work()
        self.started = time.monotonic()
        self.last_log = 0.0
        self.slots, self.bar = 1, None
        self._mtimes: Dict[Cell, int] = {}

    def start(self, slots: int, threads: int) -> None:
        self.slots = slots
        left = len(self.cost) - len(self.finished_cells)
        self._say(f"study {self.study_dir}: {len(self.cost)} runs, {len(self.finished_cells)} finished, "
                  f"{left} to run on {slots} slots x {threads} simulator thread(s)")
        if self.mode == "bar":
            from tqdm import tqdm
            self.bar = tqdm(total=round(self.total), initial=round(self.start_work), unit="sim",
                            unit_scale=True, file=sys.stderr, dynamic_ncols=True,
                            bar_format="{l_bar}{bar}| {elapsed}<{remaining} {postfix}")
        self.update(left)

    def _work(self) -> float:
        return sum(self.cost[c] * min(1.0, self.completed[c] / self.target[c]) for c in self.cost)

    def _refresh(self) -> None:
        for c in self.cost:
            if c in self.finished_cells:
                continue
            path = run_dir(self.study_dir, c) / runio.TABLE
            try:
                mtime = path.stat().st_mtime_ns
            except FileNotFoundError:
                continue
            if self._mtimes.get(c) != mtime:
                self._mtimes[c] = mtime
                try:
                    self.completed[c] = max(0, len(path.read_text().splitlines()) - 1)
                except OSError:
                    pass

    def finished(self, cell: Cell, record: dict) -> None:
        self.finished_cells.add(cell)
        self.completed[cell] = self.target[cell]
        if self.mode == "log":
            self._say(f"{cell.name}: {record['action']}, {record['seconds']:.0f} s, "
                      f"champion worst environment {record.get('champion_min_fitness', float('nan')):.4f}")

    def failed(self, cell: Cell, error: str) -> None:
        self.failed_cells.add(cell)
        self._say(f"{cell.name}: FAILED: {error}")

    def update(self, pending: int) -> None:
        if self.mode is None:
            return
        self._refresh()
        work = self._work()
        done = len(self.finished_cells)
        running = min(self.slots, pending)
        left = pending - running
        elapsed = time.monotonic() - self.started
        rate = (work - self.start_work) / elapsed if elapsed > 0 else 0.0
        eta = (self.total - work) / rate if rate > 0 else float("nan")
        status = f"runs done {done}, running {running}, left {left}" + \
                 (f", failed {len(self.failed_cells)}" if self.failed_cells else "")
        if self.bar is not None:
            self.bar.set_postfix_str(status, refresh=False)
            self.bar.update(round(work) - self.bar.n)
        elif time.monotonic() - self.last_log >= 60 or pending == 0:
            self.last_log = time.monotonic()
            self._say(f"{status}; {work / self.total:.0%} of the work, elapsed {_duration(elapsed)}, "
                      f"eta {_duration(eta)}")

    def _say(self, text: str) -> None:
        if self.mode is None:
            return
        line = f"[{time.strftime('%H:%M:%S')}] {text}"
        if self.bar is not None:
            self.bar.write(line, file=sys.stderr)
        else:
            print(line, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _duration(seconds: float) -> str:
    if seconds != seconds:
        return "unknown"
    seconds = int(round(seconds))
    return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m" if seconds >= 3600 else \
        f"{seconds // 60}m{seconds % 60:02d}s"


# ---------------------------------------------------------------- the command

def _integer(minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer at least {minimum}, got {value}")
        return value
    return parse


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description="Studies: many runs of the GECCO 2018 experiment "
                                "(treatments x E x seeds), run locally or on Dask, and their analysis.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run (or continue) a study",
                       description="Run every unfinished run of the study into STUDY_DIR/runs/. Run it "
                                   "again to continue: finished runs are skipped, interrupted ones resumed.")
    presets = ", ".join(f"{k}: {' '.join(v.treatments)} x E {' '.join(map(str, v.envs))} x {v.seeds} seeds, "
                        f"P={v.population}, G={v.generations}" for k, v in PRESETS.items())
    r.add_argument("--preset", choices=sorted(PRESETS), help=f"the grid and budget ({presets}); the flags "
                   "below override it (default: repro-e2; on a rerun: the study's own study.json)")
    r.add_argument("--treatments", nargs="+", choices=TREATMENTS, metavar="T",
                   help=f"treatments, from {', '.join(TREATMENTS)}")
    r.add_argument("--envs", nargs="+", type=_integer(1), metavar="E",
                   help=f"values of E, 1-{len(ENVIRONMENTS)}")
    r.add_argument("--seeds", type=_integer(1), metavar="N", help="seeds 0..N-1 per treatment and E")
    r.add_argument("--population", type=_integer(1), metavar="P")
    r.add_argument("--generations", type=_integer(1), metavar="G",
                   help="control-equivalent budget; dc and reverse-dc run G/2 generations")
    r.add_argument("--steps", type=_integer(1), metavar="T",
                   help="simulation length (default 1000, the published robot; shorter is for smoke tests)")
    r.add_argument("--out", type=Path, required=True, metavar="STUDY_DIR")
    r.add_argument("--workers", type=_integer(1), metavar="N",
                   help="runs at once (default: one per core; with --dask local, its worker processes)")
    r.add_argument("--threads", type=_integer(1), metavar="N",
                   help="simulator threads per run (default: cores / workers locally, 1 on Dask)")
    r.add_argument("--dask", metavar="ADDRESS",
                   help="run on a Dask scheduler: its address (tcp://host:8786), a scheduler file "
                        "(written by `dask scheduler --scheduler-file FILE.json`), or 'local' for a "
                        "LocalCluster of --workers processes")
    # ---- Slurm through dask-jobqueue (devcomp.cluster.JobQueue; unset: dask's jobqueue.slurm config)
    s = r.add_argument_group("Slurm", "run on Dask workers submitted as Slurm jobs by dask-jobqueue's "
                             "SLURMCluster (docs/study.md); its scheduler runs in this process")
    s.add_argument("--slurm", type=_integer(1), metavar="JOBS", help="batch jobs to keep running")
    s.add_argument("--slurm-partition", metavar="NAME", help="partition (dask-jobqueue's queue)")
    s.add_argument("--slurm-account", metavar="NAME")
    s.add_argument("--slurm-cores", type=_integer(1), metavar="N",
                   help="CPUs per job, shared out as one worker per run (default 1)")
    s.add_argument("--slurm-memory", metavar="SIZE", help="memory per job, e.g. 4GB (default 1GB per core)")
    s.add_argument("--slurm-walltime", metavar="HH:MM:SS", help="per job (default 00:30:00)")
    s.add_argument("--slurm-log-directory", type=Path, metavar="DIR", help="jobs' output (default STUDY_DIR/jobs)")
    # ---- end of Slurm
    r.add_argument("--checkpoint-every", type=_integer(1), default=10, metavar="K")
    r.add_argument("--quiet", action="store_true", help="plain log lines instead of a progress bar "
                   "(also the default when stderr is not a terminal)")
    a = sub.add_parser("analyze", help="the paper's table, tests and figures into STUDY_DIR/report/")
    a.add_argument("study_dir", type=Path, metavar="STUDY_DIR")
    a.add_argument("--out", type=Path, metavar="DIR", help="default: STUDY_DIR/report")
    a.add_argument("--resamples", type=_integer(100), default=10000, metavar="N",
                   help="bootstrap resamples for the table (default: 10000)")
    a.add_argument("--seed", type=_integer(0), default=0, help="bootstrap seed (default: 0)")
    return p


def _study_from_args(parser, args) -> Study:
    given_preset = args.preset is not None
    existing = (args.out / STUDY_FILE).exists()
    if existing and not given_preset:
        base = load_study(args.out)
        preset = StudyPreset(base.treatments, base.envs, len(base.seeds), base.population, base.generations)
        sim = base.sim
    else:
        preset = PRESETS[args.preset or "repro-e2"]
        sim = SimConfig()
    if args.steps is not None:
        sim = SimConfig(**{**sim.to_dict(), "steps": args.steps})
    try:
        return Study(treatments=tuple(args.treatments or preset.treatments),
                     envs=tuple(args.envs or preset.envs),
                     seeds=tuple(range(args.seeds or preset.seeds)),
                     population=args.population or preset.population,
                     generations=args.generations or preset.generations, sim=sim)
    except ValueError as exc:
        parser.error(str(exc))


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "analyze":
            from . import report
            written = report.analyze(args.study_dir, out=args.out, resamples=args.resamples, seed=args.seed)
            print(f"report in {written}/: report.md, tables (CSV and Markdown), figures (PNG and SVG)")
            return 0
        study = _study_from_args(parser, args)
        interrupt_on_signals()
        mode = "log" if args.quiet or not sys.stderr.isatty() else "bar"
        dask = cluster.from_args(parser, args)  # --dask ADDRESS, or a JobQueue from --slurm
        summary = run_study(study, args.out, workers=args.workers, threads=args.threads, dask=dask,
                            checkpoint_every=args.checkpoint_every, progress=mode)
    except (RunDirError, ValueError, OSError, cluster.ClusterError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    counts = {a: sum(r["action"] == a for r in summary.done) for a in ("skipped", "started", "resumed")}
    print(f"runs: {counts['started']} started, {counts['resumed']} resumed, {counts['skipped']} already "
          f"finished, {len(summary.failed)} failed", flush=True)
    for name, error in summary.failed.items():
        print(f"  {name}: {error}", file=sys.stderr)
    if summary.interrupted:
        print(f"interrupted: every run keeps its last checkpoint; continue with\n  {PROG} run --out {args.out}",
              file=sys.stderr)
        return 130
    if summary.failed:
        return 1
    print(f"analyse it with\n  {PROG} analyze {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
