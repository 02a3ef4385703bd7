"""A stop is prompt, and a signal lands only where it is safe (issue 36, rule 4).

SIGINT and SIGTERM (devcomp.interrupt) never interrupt a file half-way: one that arrives while a
file or an archive is written is raised once the write is whole. A native batch asks Python's
signal handlers while it runs, and a stop ends each running episode within 64 steps; the unfinished
generation is dropped and a resume continues from the last saved one, to the same files as a run
never stopped. A signal into a writer is sent by the process itself from inside it, so where it
lands does not depend on timing; one into a batch is sent a fixed delay after a batch starts that
lasts many times that delay on any machine.
"""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import devcomp
from devcomp import evolution, interrupt, runio, sim

HERE = Path(__file__).parent
RUN = dict(treatment="dc", envs=2, seed=3, population=6, generations=24, config=devcomp.SimConfig(steps=300))
ARGV = ["--treatment", "dc", "--envs", "2", "--seed", "3", "--population", "6", "--generations", "24"]
ARGV += ["--steps", "300", "--checkpoint-every", "1", "--quiet"]


@pytest.fixture
def handlers():
    """devcomp's SIGINT and SIGTERM handlers in this process for the test, pytest's again after."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    interrupt.interrupt_on_signals()
    yield
    for s, h in saved.items():
        signal.signal(s, h)


def test_a_signal_inside_a_file_write_is_raised_once_the_file_is_whole(tmp_path, monkeypatch, handlers):
    real = os.fsync
    sent = []

    def fsync(fd):
        if not sent:  # mid-write: the data is written, not yet synced nor renamed
            sent.append(1)
            os.kill(os.getpid(), signal.SIGTERM)
        return real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    path = tmp_path / "file.json"
    with pytest.raises(KeyboardInterrupt, match="SIGTERM"):
        runio.atomic_write(path, b"whole\n")
    assert path.read_bytes() == b"whole\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.json"]  # no temporary left


def test_a_signal_inside_an_archive_is_raised_once_the_archive_is_whole(handlers, monkeypatch):
    import zipfile

    real = zipfile._ZipWriteFile.__init__
    sent = []

    def opened(self, *args):
        real(self, *args)
        if not sent:  # a member's handle is open, before the `with` that would close it
            sent.append(1)
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(zipfile._ZipWriteFile, "__init__", opened)
    encoded = []
    with pytest.raises(KeyboardInterrupt, match="SIGINT"):
        encoded.append(runio.npz_bytes({"a": np.arange(3.0)}))
    assert sent and not encoded  # raised after the archive was built: nothing half-made was returned


# the command, its own archive writer sending SIGINT once zipfile has opened its Nth member (the
# handle open, before the `with` that closes it: a KeyboardInterrupt here left the archive unclosable)
SIGNAL_IN_WRITER = """
import os, signal, sys, zipfile
from devcomp.cli import experiment
real, calls = zipfile._ZipWriteFile.__init__, [0]
def opened(self, *args):
    real(self, *args)
    calls[0] += 1
    if calls[0] == int(sys.argv[1]):
        os.kill(os.getpid(), signal.SIGINT)
zipfile._ZipWriteFile.__init__ = opened
sys.exit(experiment.entry(sys.argv[2:]))
"""

# the command, SIGTERM sent 0.05 s into its Nth native batch. That batch is the real one repeated
# 50 times (its first copy returned), so it lasts long past 0.05 s however fast the machine is
SIGNAL_IN_BATCH = """
import os, signal, sys, threading, time
import numpy as np
from devcomp import _core, sim
from devcomp.cli import experiment
real, calls = _core.evaluate_batch, [0]
def evaluate_batch(bases, targets, envs, config, threads, timings):
    calls[0] += 1
    if calls[0] != int(sys.argv[1]):
        return real(bases, targets, envs, config, threads, timings)
    longer = lambda a: None if a is None else np.concatenate([a] * 50)
    threading.Thread(target=lambda: (time.sleep(0.05), os.kill(os.getpid(), signal.SIGTERM))).start()
    try:
        fitness, faults = real(longer(bases), longer(targets), longer(envs), config, threads, longer(timings))
    except KeyboardInterrupt:
        print("stopped inside the native batch", file=sys.stderr)
        raise
    return fitness[: len(bases)], faults[: len(bases)]
sim._core.evaluate_batch = evaluate_batch
sys.exit(experiment.entry(sys.argv[2:]))
"""


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory, tree):
    out = tmp_path_factory.mktemp("uninterrupted") / "run"
    evolution.run(out=out, checkpoint_every=1, **RUN)
    return tree(out)


@pytest.mark.parametrize(("script", "nth"), [(SIGNAL_IN_WRITER, 40), (SIGNAL_IN_BATCH, 5)], ids=["writer", "batch"])
def test_a_signal_inside_the_writer_or_a_batch_saves_exits_130_and_resumes_to_the_same_files(
    tmp_path, uninterrupted, tree, script, nth
):
    out = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, "-c", script, str(nth), *ARGV, "--out", str(out)],
        cwd=HERE,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 130, done.stderr
    assert script is SIGNAL_IN_WRITER or "stopped inside the native batch" in done.stderr
    assert "Traceback" not in done.stderr and f"--resume {out}" in done.stderr
    table = runio.read_table(out)  # whole: every file reads back
    assert 0 < len(table) < 12
    assert evolution.resume(out, checkpoint_every=1).complete
    assert tree(out) == uninterrupted


def test_sigterm_stops_a_long_native_batch_within_a_simulation(handlers):
    n, config = 48, devcomp.SimConfig(steps=3000)
    bases = np.random.default_rng(0).uniform(-1, 1, (n, 5, 8))
    envs = np.zeros(n, dtype=np.int32)
    start = time.monotonic()
    sim.evaluate_batch(bases[:2], bases[:2], envs[:2], config, threads=2)
    pair = time.monotonic() - start  # one simulation on each thread: the most a stop may wait
    threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGTERM)).start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt, match="SIGTERM"):
        sim.evaluate_batch(bases, bases, envs, config, threads=2)
    stopped = time.monotonic() - start
    # the whole batch would take about n / 2 * pair (24 pairs); a stop waits at most one
    assert stopped < 0.3 + 2 * pair + 0.5, (stopped, pair)


def _quadruped_batch(n, steps):
    bases = np.random.default_rng(1).uniform(-1, 1, (n, 5, 8))
    config = devcomp.SimConfig(steps=steps)
    return lambda: sim.evaluate_batch(bases, bases, np.zeros(n, dtype=np.int32), config, threads=2)


def _cheetah_batch(n, steps):
    pytest.importorskip("mujoco", reason="the MuJoCo tasks need the tasks extra: pip install 'devcomp[tasks]'")
    from devcomp import tasks

    task = tasks.get("cheetah-dir")
    bases = np.random.default_rng(1).uniform(-0.1, 0.1, (n, *task.shape(2)))
    config = devcomp.SimConfig(steps=steps, motor="servo", observations="scaled")
    return lambda: task.evaluate_batch(2, bases, bases, np.zeros(n, dtype=np.int32), config, threads=2)


@pytest.mark.parametrize("batch", [_quadruped_batch, _cheetah_batch], ids=["quadruped", "cheetah"])
def test_sigterm_ends_even_the_episode_each_thread_is_in(handlers, batch):
    """A stop does not wait for the current episodes: each asks every 64 steps (docs/failures.md)."""
    short, long = batch(2, 2000), batch(2, 100000)
    start = time.monotonic()
    short()
    pair = time.monotonic() - start  # a pair of 2000-step episodes; the long pair is 50 of these
    threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGTERM)).start()
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt, match="SIGTERM"):
        long()
    stopped = time.monotonic() - start
    assert stopped < 0.3 + 4 * pair + 0.3, (stopped, pair)
