"""Where a study's runs go on Dask: the client, and the cluster when we start one.

    connect("local", workers=2)          # a LocalCluster of 2 single-threaded worker processes
    connect("tcp://head:8786")           # a running scheduler
    connect("/shared/sched.json")        # a scheduler file (`dask scheduler --scheduler-file F`)
    connect(JobQueue("slurm", jobs=4, cores=32, memory="64GB", walltime="24:00:00", queue="long"))

One idea, a Dask deployment made from a target: `devcomp.study` submits runs to what
this returns and waits; Dask (and, through dask-jobqueue, Slurm or PBS) decides
where they go; `study run`'s --dask and --slurm flags are read by devcomp.cli.study.
Dask and dask-jobqueue are the `cluster` extra: without them every entry point here
says so in one line. See docs/study.md.
"""

from __future__ import annotations

import importlib
import json
import logging
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

INSTALL = "pip install 'devcomp[cluster]'"
SYSTEMS = ("slurm", "pbs")
BATCH = {"slurm": ("Slurm", "sbatch"), "pbs": ("PBS", "qsub")}  # each system, and what dask-jobqueue submits with
CONNECT_TIMEOUT = 10.0  # seconds for a scheduler to accept and answer; never the wait for jobs to start


class ClusterError(Exception):
    """A Dask deployment that cannot be made; the message says why and what to do."""


class MissingDependency(ClusterError, ImportError):
    """Dask or dask-jobqueue is not installed."""


def _require(module: str, package: str, purpose: str):
    # dask_jobqueue, once imported, answers SIGINT with a bare sys.exit(): Ctrl-C of a study
    # would exit 0, saying nothing and saving nothing. Keep the handler we had (main thread only).
    main = threading.current_thread() is threading.main_thread()
    handler = signal.getsignal(signal.SIGINT) if main else None
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingDependency(f"{purpose} needs {package}, which is not installed: {INSTALL}") from None
    finally:
        if handler is not None and signal.getsignal(signal.SIGINT) is not handler:
            signal.signal(signal.SIGINT, handler)


@dataclass(frozen=True)
class JobQueue:
    """Dask workers started as batch jobs by dask-jobqueue (`SLURMCluster`, `PBSCluster`).

    Per job: `cores` CPUs and `memory` (dask-jobqueue's meaning: the whole job's),
    run as `cores // threads` worker processes of one thread each, so that each
    worker holds one run at a time on `threads` simulator threads. A field left
    None is taken from dask's own configuration (`jobqueue.slurm.*` or
    `jobqueue.pbs.*`, e.g. in ~/.config/dask/jobqueue.yaml), then from the
    fallbacks here (1 core, 1 GB per core; walltime: dask-jobqueue's default).
    The jobs are kept at `jobs`: one lost to its walltime is submitted again.
    """

    system: str
    jobs: int
    cores: int | None = None
    memory: str | None = None
    walltime: str | None = None
    queue: str | None = None  # Slurm's partition, PBS's queue
    account: str | None = None
    threads: int = 1  # simulator threads per run
    log_directory: str | None = None  # the jobs' stdout and stderr
    python: str | None = None  # default: this interpreter (same devcomp build)

    def __post_init__(self):
        if self.system not in SYSTEMS:
            raise ValueError(f"JobQueue.system must be one of {SYSTEMS}, got {self.system!r}")
        for name in ("jobs", "threads") + (("cores",) if self.cores is not None else ()):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"JobQueue.{name} must be a positive integer, got {value!r}")
        if self.cores is not None and self.cores < self.threads:
            raise ValueError(
                f"JobQueue.cores ({self.cores}) is less than the simulator threads per "
                f"run ({self.threads}): no run would fit in a job"
            )

    def settings(self) -> dict:
        """cores, memory and walltime as they will be used: ours, else dask's config, else fallbacks."""
        import dask.config

        configured = dask.config.get(f"jobqueue.{self.system}", default={}) or {}
        cores = self.cores or configured.get("cores") or 1
        memory = self.memory or configured.get("memory") or f"{cores}GB"
        walltime = self.walltime or configured.get("walltime")
        return {"cores": int(cores), "memory": memory, "walltime": walltime}

    def processes(self) -> int:
        """Worker processes per job: one per run the job's cores hold."""
        return max(1, self.settings()["cores"] // self.threads)

    def slots(self) -> int:
        return self.jobs * self.processes()

    def make_cluster(self):
        """The dask-jobqueue cluster object (its scheduler runs in this process); no jobs yet."""
        _require("distributed", "dask[distributed]", f"--{self.system}")
        jobqueue = _require("dask_jobqueue", "dask-jobqueue", f"--{self.system}")
        s = self.settings()
        processes = self.processes()
        kwargs = dict(
            cores=processes,
            processes=processes,
            memory=s["memory"],
            queue=self.queue,
            account=self.account,
            python=self.python or sys.executable,
            log_directory=self.log_directory,
        )
        if s["walltime"] is not None:
            kwargs["walltime"] = s["walltime"]
        # A worker holds one run of `threads` simulator threads: Dask counts one thread per
        # worker process, the batch system must book all `cores`.
        if self.system == "slurm":
            kwargs["job_cpu"] = s["cores"]
            cls = jobqueue.SLURMCluster
        else:
            kwargs["resource_spec"] = f"select=1:ncpus={s['cores']}:mem={s['memory']}"
            cls = jobqueue.PBSCluster
        try:
            return cls(**{k: v for k, v in kwargs.items() if v is not None})
        except ValueError as exc:
            raise ClusterError(f"dask-jobqueue refused the {self.system} settings: {exc}") from None


class Deployment:
    """A Dask client, and the cluster behind it when we made it (closed with it)."""

    def __init__(self, client, cluster=None, expected_slots: int = 0, description: str = ""):
        self.client, self.cluster = client, cluster
        self.expected_slots, self.description = expected_slots, description

    def slots(self) -> int:
        """Runs at once: the workers' threads, or what batch jobs will bring once they start."""
        return max(1, self.expected_slots, sum(self.client.nthreads().values()))

    def close(self) -> None:
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                try:
                    self.cluster.close()  # a LocalCluster's processes; dask-jobqueue cancels its jobs
                except AssertionError:
                    pass  # dask-jobqueue asserts on closing a job that never started: nothing to cancel

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def connect(target: str | JobQueue, workers: int = 1, timeout: float = CONNECT_TIMEOUT) -> Deployment:
    """A Dask client for `target`:

    - "local": a LocalCluster of `workers` worker processes, one thread each;
    - a path ending in .json: the scheduler file `dask scheduler --scheduler-file` wrote;
    - an address ("tcp://host:8786", "host:8786"): a running scheduler;
    - a JobQueue: a dask-jobqueue cluster (Slurm, PBS), its jobs submitted now.

    `timeout` bounds connecting to a scheduler and its answer (not the wait for batch jobs to
    start, which may take hours). Raises MissingDependency (one line naming the fix) without
    Dask, ClusterError, in one line saying what was tried and how to check it, for a scheduler
    that is not there or does not answer, a missing scheduler file or a missing batch system.
    """
    if isinstance(target, JobQueue):
        purpose = f"--{target.system}"
    else:
        purpose = f"--dask {target}"
    distributed = _require("distributed", "dask[distributed]", purpose)
    if isinstance(target, JobQueue):
        name, submit = BATCH[target.system]
        if shutil.which(submit) is None:
            # dask-jobqueue would only log it, again and again, while the study waits for its jobs
            raise ClusterError(
                f"--{target.system} submits its jobs with {submit}, which is not on PATH here: run the study "
                f"where {name} is installed (a login node of the cluster: `{submit} --version` works there)"
            )
        # dask-jobqueue creates the jobs' log directory: a refused connection takes it back
        logs = Path(target.log_directory) if target.log_directory else None
        made = [] if logs is None else [p for p in [logs, *logs.parents] if not p.exists()]
        try:
            cluster = target.make_cluster()
            try:
                if target.system == "slurm":
                    _test_submission(cluster, timeout)
                # adapt, not scale: a job that ends (walltime, pre-emption) is replaced
                cluster.adapt(minimum_jobs=target.jobs, maximum_jobs=target.jobs)
                client = _client(distributed, cluster, timeout, f"--{target.system}: its scheduler, in this process")
            except BaseException:
                cluster.close()
                raise
        except BaseException:
            _remove_empty(made)
            raise
        return Deployment(
            client, cluster, target.slots(), f"{target.jobs} {target.system} job(s) of {target.processes()} worker(s)"
        )
    if not isinstance(target, str) or not target:
        raise ValueError(f"a Dask target is 'local', a scheduler address or a scheduler file, got {target!r}")
    if target == "local":
        # Processes, one thread each: the simulator threads inside a run are its own. No fixed
        # port (8787 may be taken: a warning, not an error) and no dashboard. Logs at ERROR: on
        # Ctrl-C a worker busy in a run cannot stop, and its nanny's "still alive... killing" and
        # the cancelled tasks' warnings are expected (the run keeps its last checkpoint). The
        # worker processes inherit SIGINT ignored: a terminal's Ctrl-C reaches the whole process
        # group, and they would die mid-start-up with a traceback; this process stops them.
        main = threading.current_thread() is threading.main_thread()  # signal.signal works there only
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
        try:
            cluster = distributed.LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                scheduler_kwargs={"dashboard": False},
                silence_logs=logging.ERROR,
            )
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)
        try:
            client = distributed.Client(cluster)
        except BaseException:
            cluster.close()
            raise
        return Deployment(client, cluster, description=f"a LocalCluster of {workers} worker(s)")
    if target.endswith(".json"):
        address = _scheduler_file_address(target)
        tried = f"--dask {target}: the scheduler it names, at {address}"
        return Deployment(_client(distributed, address, timeout, tried), description=f"the scheduler of {target}")
    client = _client(distributed, target, timeout, f"--dask {target}")
    return Deployment(client, description=f"the scheduler at {target}")


def _remove_empty(made: list[Path]) -> None:
    """The directories a refused connection made (deepest first), each only if empty."""
    for p in made:
        try:
            p.rmdir()
        except OSError:
            return


def _test_submission(cluster, timeout: float) -> None:
    """Ask Slurm whether it would take the job script (`sbatch --test-only`: nothing is submitted),
    within `timeout` seconds. dask-jobqueue only logs a refused submission, and tries again and
    again, while the study would wait for jobs that never come."""
    with tempfile.NamedTemporaryFile("w", suffix=".sh", prefix="devcomp-job-") as script:
        script.write(cluster.job_script())
        script.flush()
        try:
            done = subprocess.run(
                ["sbatch", "--test-only", script.name], capture_output=True, text=True, timeout=timeout
            )
        except subprocess.TimeoutExpired:
            raise ClusterError(
                f"--slurm: sbatch gave no answer within {timeout:g} s: check that Slurm's controller answers "
                f"(`sinfo`), or give a longer --connect-timeout"
            ) from None
    if done.returncode != 0:
        said = (done.stderr.strip() or done.stdout.strip() or f"exit status {done.returncode}").splitlines()[-1]
        raise ClusterError(
            f"--slurm: Slurm would not take the job ({said}): check the partition, account and limits "
            f"with `sinfo` and `sbatch --test-only`"
        )


def _scheduler_file_address(path: str) -> str:
    # Dask's client would wait forever for a file that is not there
    if not Path(path).is_file():
        raise ClusterError(
            f"scheduler file {path} does not exist (written by `dask scheduler "
            f"--scheduler-file {path}` once the scheduler is up)"
        )
    try:
        address = json.loads(Path(path).read_text())["address"]
        if not isinstance(address, str):
            raise TypeError(address)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ClusterError(
            f"scheduler file {path} is not one `dask scheduler --scheduler-file` wrote (no address: {exc!r})"
        ) from None
    return address


def _client(distributed, address, timeout: float, tried: str):
    """A client of the scheduler at `address` (or of a cluster object's), connected and answered
    within `timeout` seconds, or a ClusterError that says what was tried and how to check it.

    Dask bounds the TCP connect but not the handshake after it: a server that accepts and stays
    silent would hold the client forever, and one that speaks another protocol (an SSH banner)
    is read as a frame length of exabytes. So the port is probed first (a refused one fails at
    once, not after Dask's retries), then the client's whole start is bounded too."""
    check = "check that `dask scheduler` runs there and that this is the address it logs ('Scheduler at:')"
    slow = f"; on a slow network give a longer --connect-timeout than {timeout:g} s"
    scheme, location = distributed.comm.parse_address(address) if isinstance(address, str) else (None, "")
    if scheme in ("tcp", "tls"):
        try:
            host, port = distributed.comm.parse_host_port(location)
            socket.create_connection((host, port), timeout=timeout).close()
        except (OSError, ValueError) as exc:
            if isinstance(exc, TimeoutError):
                raise ClusterError(f"{tried}: no connection within {timeout:g} s: {check}{slow}") from None
            why = getattr(exc, "strerror", None) or str(exc)
            raise ClusterError(f"{tried}: cannot connect ({why}): {check}") from None

    class BoundedClient(distributed.Client):
        def start(self, **kwargs):
            try:
                super().start(callback_timeout=timeout, **kwargs)
            except BaseException:
                self.close()  # the event loop thread it started
                raise

    try:
        return BoundedClient(address, timeout=timeout)
    except TimeoutError:
        raise ClusterError(f"{tried}: connected, but no answer within {timeout:g} s: {check}{slow}") from None
    except Exception:
        raise ClusterError(f"{tried}: what answered does not speak Dask's protocol: {check}") from None
