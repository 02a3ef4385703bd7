"""Studies on real Dask deployments: a `dask scheduler` and `dask worker` processes over TCP, as a
cluster's job scripts start them, and Slurm through dask-jobqueue where a Slurm is running.

Every study here must give run directories byte-identical to the local pool's.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from devcomp import cluster, runio, study
from devcomp.cli import study as study_cli

pytest.importorskip("distributed", reason="Dask is the cluster extra: pip install 'devcomp[cluster]'")

REPO = Path(__file__).resolve().parents[2]
GRID = ["--treatments", "dc", "control", "--envs", "2", "--seeds", "2", "--population", "4", "--steps", "50"]
SMALL = [*GRID, "--generations", "8"]
# long enough (control about 6 s, dc 3 s) to kill a worker in the middle of a run
LONG = [*GRID, "--generations", "160", "--checkpoint-every", "2"]


def study_command(out, settings, *extra):
    return [sys.executable, "-m", "devcomp.study", "run", *settings, "--quiet", "--out", str(out), *extra]


def run_study_cli(out, settings, *extra, timeout=300):
    done = subprocess.run(study_command(out, settings, *extra), capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, done.stdout + done.stderr
    return done


def stop(proc, grace=10.0):
    """End a process we started, and its process group (a worker's nanny and its child)."""
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        try:
            proc.wait(grace)
        except subprocess.TimeoutExpired:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait(grace)
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()


class DaskProcesses:
    """`dask scheduler --scheduler-file F` and `dask worker` processes on 127.0.0.1, each in its own
    process group, as separate batch jobs would start them."""

    def __init__(self, root: Path, workers: int):
        self.root = root
        self.scheduler_file = root / "scheduler.json"
        self.logs = []
        self.scheduler = self._start(
            "scheduler",
            [
                "scheduler",
                "--scheduler-file",
                str(self.scheduler_file),
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
            ],
        )
        self.workers = {}
        try:
            deadline = time.monotonic() + 60
            while not self.scheduler_file.exists():
                assert self.scheduler.poll() is None, "the scheduler exited: " + self.log("scheduler")
                assert time.monotonic() < deadline, "no scheduler file after 60 s: " + self.log("scheduler")
                time.sleep(0.05)
            time.sleep(0.2)  # the scheduler writes the file once, then it is complete
            self.address = json.loads(self.scheduler_file.read_text())["address"]
            for k in range(workers):
                name = f"worker{k}"
                self.workers[name] = self._start(
                    name,
                    [
                        "worker",
                        "--scheduler-file",
                        str(self.scheduler_file),
                        "--name",
                        name,
                        "--nthreads",
                        "1",
                        "--nworkers",
                        "1",
                        "--host",
                        "127.0.0.1",
                        "--no-dashboard",
                        "--local-directory",
                        str(root / name),
                    ],
                )
            self.client = cluster.connect(str(self.scheduler_file)).client
            self.client.wait_for_workers(workers, timeout=60)
        except BaseException:
            self.close()
            raise

    def _start(self, name, args):
        log = open(self.root / f"{name}.log", "w")
        self.logs.append(log)
        return subprocess.Popen(
            [sys.executable, "-m", "dask", *args],
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            cwd=self.root,
        )

    def log(self, name):
        return (self.root / f"{name}.log").read_text()

    def worker_running(self, run_name):
        """The name of the worker processing that run's task, or None."""
        names = {addr: w["name"] for addr, w in self.client.scheduler_info()["workers"].items()}
        for address, keys in self.client.processing().items():
            if any(str(k).startswith(f"devcomp-{run_name}-") for k in keys):
                return names.get(address)
        return None

    def close(self):
        if getattr(self, "client", None) is not None:
            self.client.close()
            self.client = None
        for proc in list(self.workers.values()) + [self.scheduler]:
            stop(proc)
        for log in self.logs:
            log.close()


@pytest.fixture
def dask_processes(tmp_path):
    made = []

    def start(workers=2):
        root = tmp_path / f"dask{len(made)}"
        root.mkdir()
        made.append(DaskProcesses(root, workers))
        return made[-1]

    yield start
    for processes in made:
        processes.close()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small study on the local pool: what every deployment must reproduce."""
    out = tmp_path_factory.mktemp("pool") / "study"
    run_study_cli(out, SMALL)
    return out


def test_scheduler_file_and_tcp_address_give_the_pools_bytes(reference, dask_processes, tmp_path, tree):
    processes = dask_processes()
    by_file, by_address = tmp_path / "by-file", tmp_path / "by-address"
    run_study_cli(by_file, SMALL, "--dask", str(processes.scheduler_file))
    assert processes.address.startswith("tcp://127.0.0.1:")
    run_study_cli(by_address, SMALL, "--dask", processes.address)
    expected = tree(reference / "runs")
    assert len(expected) == 4 * 6  # 4 runs of config, table, champion, champions, checkpoint and the run lock
    assert tree(by_file / "runs") == expected
    assert tree(by_address / "runs") == expected
    # both real workers took runs, on this host
    log = study.read_log(by_file)
    assert sorted(r["run"] for r in log) == sorted(p.name for p in (reference / "runs").iterdir())
    assert {r["action"] for r in log} == {"started"}
    # a relative --out reaches the workers, whose working directory is elsewhere
    run_study_cli(os.path.relpath(tmp_path / "relative", Path.cwd()), SMALL, "--dask", processes.address)
    assert tree(tmp_path / "relative" / "runs") == expected


def test_a_killed_worker_loses_nothing_finished(dask_processes, tmp_path, tree, stamps):
    """SIGKILL of one of two workers (its nanny too: the node died) while it holds a run that has a
    checkpoint: the study finishes on the other worker, byte-identical to the pool, and what had
    finished is not run again."""
    pool = tmp_path / "pool"
    run_study_cli(pool, LONG)
    processes = dask_processes()
    out = tmp_path / "dask"
    proc = subprocess.Popen(
        study_command(out, LONG, "--dask", str(processes.scheduler_file)),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        victim = None
        while victim is None:
            assert proc.poll() is None, "the study ended before a worker could be killed:\n" + proc.stdout.read()
            assert time.monotonic() < deadline, "no run with a checkpoint on a worker within 2 minutes"
            time.sleep(0.05)
            logged = {r["run"] for r in study.read_log(out)}
            if not logged:
                continue  # wait for a first finished run, so there is something not to redo
            grid = study.load_study(out)
            for cell in grid.cells():
                if cell.name in logged or not (study.run_dir(out, cell) / "checkpoint.npz").exists():
                    continue
                # past a checkpoint after generation 0, and well before its end (so that it cannot
                # finish before the kill lands)
                status = study.run_status(grid, out, cell)
                if status.state == "partial" and 3 <= status.completed < status.target // 2:
                    victim = processes.worker_running(cell.name)
                    if victim is not None:
                        victim_run = cell.name
                        break
        finished = {c.name for c in grid.cells() if study.run_status(grid, out, c).state == "finished"}
        before = {name: stamps(out / "runs" / name) for name in finished}
        checkpointed = runio.read_table(out / "runs" / victim_run)
        os.killpg(processes.workers[victim].pid, signal.SIGKILL)
        output = proc.communicate(timeout=180)[0]
    finally:
        stop(proc)
    assert proc.returncode == 0, output
    assert tree(out / "runs") == tree(pool / "runs")
    for name in finished:
        assert stamps(out / "runs" / name) == before[name], f"{name} finished before the kill, was rewritten"
    log = study.read_log(out)
    assert sorted(r["run"] for r in log) == sorted(d.name for d in (pool / "runs").iterdir()), log
    actions = {r["run"]: (r["action"], r["from_generation"]) for r in log}
    action, start = actions[victim_run]
    assert action == "resumed" and start >= len(checkpointed) > 0, (victim_run, actions)
    assert all(a == "started" for run, (a, _) in actions.items() if run != victim_run), actions


def test_missing_dask_is_one_line_naming_the_fix(tmp_path):
    """Without Dask, --dask and --slurm say what to install, and no traceback."""
    blocked = tmp_path / "blocked"
    blocked.mkdir()
    for name in ("dask", "distributed", "dask_jobqueue"):
        (blocked / f"{name}.py").write_text("raise ImportError('hidden by the test')\n")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(blocked), os.environ.get("PYTHONPATH", "")])}
    for target in (["--dask", "local"], ["--dask", "tcp://127.0.0.1:9"], ["--slurm", "1"]):
        done = subprocess.run(
            study_command(tmp_path / "s", ["--preset", "tiny", "--steps", "20"], *target),
            capture_output=True,
            text=True,
            timeout=60,
            env=env,
        )
        assert done.returncode == 2, done.stderr
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and "pip install 'devcomp[cluster]'" in lines[0], done.stderr


def test_missing_dask_in_the_api_is_an_import_error_naming_the_fix(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed now raises ImportError
    with pytest.raises(cluster.MissingDependency, match=r"pip install 'devcomp\[cluster\]'"):
        cluster.connect("local")
    with pytest.raises(ImportError):
        cluster.connect(cluster.JobQueue("slurm", jobs=1))


@pytest.mark.parametrize(
    "system, booking",
    [
        ("slurm", ["#SBATCH -p long", "#SBATCH --cpus-per-task=4", "#SBATCH --mem=8G", "#SBATCH -t 01:00:00"]),
        ("pbs", ["#PBS -q long", "#PBS -l select=1:ncpus=4:mem=8GB", "#PBS -l walltime=01:00:00"]),
    ],
)
def test_job_scripts_book_every_core_and_run_one_run_per_worker(system, booking):
    """4 cores and 2 simulator threads per run: 2 single-threaded workers, all 4 cores booked."""
    pytest.importorskip("dask_jobqueue", reason="dask-jobqueue is the cluster extra")
    queue = cluster.JobQueue(system, jobs=3, cores=4, threads=2, memory="8GB", walltime="01:00:00", queue="long")
    assert queue.processes() == 2 and queue.slots() == 6
    made = queue.make_cluster()
    try:
        script = made.job_script()
    finally:
        made.close()
    for line in booking:
        assert line in script.splitlines(), script
    assert "--nthreads 1" in script and "--nworkers 2" in script and sys.executable in script


@pytest.mark.parametrize(
    "kwargs, named",
    [
        (dict(system="sge", jobs=1), "system"),
        (dict(system="slurm", jobs=0), "jobs"),
        (dict(system="slurm", jobs=1, cores=2, threads=4), "cores"),
    ],
)
def test_bad_job_queues_name_the_field(kwargs, named):
    with pytest.raises(ValueError, match=named):
        cluster.JobQueue(**kwargs)


def test_a_scheduler_file_that_is_not_there_is_named(tmp_path):
    with pytest.raises(cluster.ClusterError, match="nope.json does not exist"):
        cluster.connect(str(tmp_path / "nope.json"))


# ---------------------------------------------------------------- Slurm, through dask-jobqueue


def _slurm_partition():
    """The default partition of a Slurm whose node is up, or a reason to skip."""
    if shutil.which("sinfo") is None or shutil.which("sbatch") is None:
        return None, "Slurm is not installed (apt-get install slurm-wlm munge; bash scripts/slurm-local.sh)"
    try:
        info = subprocess.run(["sinfo", "-h", "-o", "%P %T"], capture_output=True, text=True, timeout=30)
    except subprocess.TimeoutExpired:
        return None, "sinfo did not answer in 30 s (is slurmctld running? bash scripts/slurm-local.sh)"
    rows = [line.split() for line in info.stdout.splitlines() if len(line.split()) == 2]
    up = [p for p, state in rows if state.startswith(("idle", "mixed"))]
    if info.returncode != 0 or not up:
        return None, (
            f"Slurm is installed but has no idle node (bash scripts/slurm-local.sh starts one): "
            f"{info.stderr.strip() or info.stdout.strip()}"
        )
    default = [p for p in up if p.endswith("*")]
    return (default or up)[0].rstrip("*"), None


@pytest.fixture
def slurm_partition():
    partition, reason = _slurm_partition()
    if reason:
        pytest.skip(reason)
    return partition


def test_slurm_jobs_through_dask_jobqueue_give_the_pools_bytes(slurm_partition, reference, tmp_path, tree):
    partition = slurm_partition
    out = tmp_path / "slurm"
    started = time.monotonic()
    done = run_study_cli(
        out,
        SMALL,
        "--slurm",
        "2",
        "--slurm-partition",
        partition,
        "--slurm-cores",
        "1",
        "--slurm-memory",
        "1GB",
        "--slurm-walltime",
        "00:10:00",
        timeout=600,
    )
    seconds = time.monotonic() - started
    assert tree(out / "runs") == tree(reference / "runs")
    assert "on 2 slots" in done.stdout
    # the workers ran as Slurm jobs: dask-jobqueue names their output by Slurm's job id
    logs = sorted((out / "jobs").glob("dask-worker-*.err"))
    assert logs, f"no job output in {out / 'jobs'}"
    job_ids = [p.name.split("-")[-1].split(".")[0] for p in logs]
    assert any("Registered to" in p.read_text() for p in logs), logs[0].read_text()
    # and the study cancelled them when it was done
    deadline = time.monotonic() + 60
    while True:
        queue = subprocess.run(["squeue", "-h", "-o", "%i"], capture_output=True, text=True, timeout=30).stdout
        if not set(queue.split()) & set(job_ids) or time.monotonic() > deadline:
            break
        time.sleep(0.5)
    assert not set(queue.split()) & set(job_ids), f"jobs {job_ids} still queued: {queue}"
    print(f"slurm study: {seconds:.1f} s, jobs {job_ids}")


# ---------------------------------------------------------------- a cluster that is not there


class Listener:
    """A TCP server on 127.0.0.1 that accepts and then says `banner` (or nothing), like a port
    mistaken for a scheduler's; or, `listening=False`, a port taken but refusing connections."""

    def __init__(self, banner: bytes = b"", listening: bool = True):
        import socket
        import threading

        self.socket = socket.socket()
        self.socket.bind(("127.0.0.1", 0))
        self.address = f"tcp://127.0.0.1:{self.socket.getsockname()[1]}"
        self.accepted: list = []
        if listening:
            self.socket.listen(8)
            threading.Thread(target=self._serve, args=(banner,), daemon=True).start()

    def _serve(self, banner):
        while True:
            try:
                conn, _ = self.socket.accept()
            except OSError:
                return  # closed
            self.accepted.append(conn)
            conn.sendall(banner)

    def close(self):
        for conn in self.accepted:
            conn.close()
        self.socket.close()


@pytest.mark.parametrize(
    "listener, says",
    [
        (dict(), "connected, but no answer within 1 s"),
        (dict(banner=b"SSH-2.0-OpenSSH_9.2p1 Debian-2+deb12u3\r\n"), "what answered does not speak Dask's protocol"),
        (dict(listening=False), "cannot connect (Connection refused)"),
    ],
    ids=["silent", "ssh-banner", "refused"],
)
def test_a_scheduler_that_is_not_there_is_one_line_within_the_connect_timeout(tmp_path, capsys, listener, says):
    server = Listener(**listener)
    try:
        started = time.monotonic()
        argv = ["run", "--preset", "tiny", "--steps", "20", "--quiet", "--out", str(tmp_path / "s")]
        assert study_cli.main([*argv, "--dask", server.address, "--connect-timeout", "1"]) == 2
        took = time.monotonic() - started
    finally:
        server.close()
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"error: --dask {server.address}: {says}" in lines[0], lines[0]
    assert "check that `dask scheduler` runs there" in lines[0]
    assert took < 5, f"{took:.1f} s for a 1 s --connect-timeout"


def test_ctrl_c_while_connecting_exits_130_with_the_usual_message(tmp_path):
    server = Listener()
    try:
        argv = study_command(tmp_path / "s", ["--preset", "tiny", "--steps", "20"], "--dask", server.address)
        proc = subprocess.Popen([*argv, "--connect-timeout", "60"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 60
        while len(server.accepted) < 2:  # devcomp's probe, then Dask's connection: in its handshake
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
        out, err = (stream.decode() for stream in proc.communicate(timeout=30))
    finally:
        server.close()
    assert proc.returncode == 130, out + err
    assert "Traceback" not in err and "interrupted: every run keeps its last checkpoint; continue with" in err, err


def test_slurm_without_sbatch_is_one_line_at_once(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # a PATH with no sbatch on it
    started = time.monotonic()
    argv = ["run", "--preset", "tiny", "--steps", "20", "--quiet", "--out", str(tmp_path / "s"), "--slurm", "2"]
    assert study_cli.main(argv) == 2
    assert time.monotonic() - started < 5
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert "--slurm submits its jobs with sbatch, which is not on PATH here" in lines[0], lines[0]


@pytest.mark.parametrize(
    "sbatch, says",
    [
        (
            "echo 'sbatch: error: Unable to contact slurm controller (connect failure)' >&2; exit 1",
            "--slurm: Slurm would not take the job (sbatch: error: Unable to contact slurm controller",
        ),
        ("exec sleep 30", "--slurm: sbatch gave no answer within 1 s"),
    ],
    ids=["refused", "silent"],
)
def test_a_slurm_that_refuses_or_does_not_answer_is_one_line(tmp_path, capsys, monkeypatch, sbatch, says):
    """dask-jobqueue only logs a failed sbatch and tries again, forever: `sbatch --test-only` asks first."""
    pytest.importorskip("dask_jobqueue", reason="dask-jobqueue is the cluster extra")
    fake = tmp_path / "bin" / "sbatch"
    fake.parent.mkdir()
    fake.write_text(f"#!/bin/sh\n{sbatch}\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
    started = time.monotonic()
    argv = ["run", "--preset", "tiny", "--steps", "20", "--quiet", "--out", str(tmp_path / "s"), "--slurm", "1"]
    assert study_cli.main([*argv, "--connect-timeout", "1"]) == 2
    assert time.monotonic() - started < 10
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert f"error: {says}" in lines[0], lines[0]


def test_connect_timeout_without_a_scheduler_to_connect_to_is_refused(tmp_path, capsys):
    for target in ([], ["--dask", "local"]):
        with pytest.raises(SystemExit) as exit:
            study_cli.main(["run", "--preset", "tiny", "--out", str(tmp_path / "s"), "--connect-timeout", "5", *target])
        assert exit.value.code == 2
        assert "--connect-timeout bounds connecting to --dask ADDRESS or FILE, or --slurm" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_importing_dask_jobqueue_keeps_our_sigint_handler():
    """dask_jobqueue's import sets SIGINT to a bare sys.exit(): a Slurm study's Ctrl-C exited 0, saying nothing."""
    pytest.importorskip("dask_jobqueue", reason="dask-jobqueue is the cluster extra")
    code = (
        "import signal; from devcomp import cluster, interrupt; interrupt.interrupt_on_signals(); "
        "cluster._require('dask_jobqueue', 'dask-jobqueue', '--slurm'); "
        "print(signal.getsignal(signal.SIGINT) is interrupt._interrupt)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "True", done.stdout + done.stderr
