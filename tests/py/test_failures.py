"""Nothing a user does corrupts a run: concurrent writers, full and read-only disks, signals,
bad input. Real processes and real (tiny) file systems; short simulations. See docs/failures.md."""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

import devcomp
from devcomp import evolution, runio, study
from devcomp.cli import experiment, replay as replay_cli, study as study_cli

STEPS = 50


def command(*args):
    return [sys.executable, "-m", "devcomp.experiment", *map(str, args)]


def fresh(out, treatment="control", seed=0, generations=30, every=1):
    return command(
        "--treatment",
        treatment,
        "--seed",
        seed,
        "--envs",
        1,
        "--population",
        4,
        "--generations",
        generations,
        "--steps",
        STEPS,
        "--checkpoint-every",
        every,
        "--quiet",
        "--out",
        out,
    )


def lone(out, treatment="control", seed=0, generations=30, every=1):
    """What the directory must end as: the same run, alone."""
    evolution.run(
        treatment, 1, seed, 4, generations, config=devcomp.SimConfig(steps=STEPS), out=out, checkpoint_every=every
    )
    return out


def rows(run_dir):
    try:
        return len((run_dir / runio.TABLE).read_text().splitlines()) - 1
    except FileNotFoundError:
        return 0


def one_error_line(stderr):
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


# ---------------------------------------------------------------- one writer per run directory


def _stopped_while_writing(argv, out, past):
    """Start a writer and freeze it (SIGSTOP) once its table has more than `past` rows: it holds
    the run's lock, mid-run, for as long as the test needs."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while rows(out) <= past:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.005)
    proc.send_signal(signal.SIGSTOP)
    assert proc.poll() is None, "the first writer finished before it could be caught mid-run"
    return proc


CASES = {
    # first writer, second writer, the run the directory must end as
    "control-then-random": (lambda d: fresh(d), lambda d: fresh(d, "random", 1), {}),
    "random-then-control": (lambda d: fresh(d, "random", 1), lambda d: fresh(d), dict(treatment="random", seed=1)),
    "run-then-resume": (
        lambda d: fresh(d, generations=60),
        lambda d: command("--resume", d, "--generations", 30, "--quiet"),
        dict(generations=60),
    ),
    "resume-then-resume": (
        lambda d: command("--resume", d, "--quiet"),
        lambda d: command("--resume", d, "--generations", 80, "--quiet"),
        dict(generations=60),
    ),
}


@pytest.mark.parametrize("case", CASES)
def test_a_second_writer_is_refused_at_once_and_the_run_ends_as_if_alone(tmp_path, case, tree):
    first, second, run = CASES[case]
    out = tmp_path / "race"
    if case.startswith("resume"):
        # a run stopped after generation 1, which the first writer resumes
        evolution.run(
            "control", 1, 0, 4, 60, config=devcomp.SimConfig(steps=STEPS), out=out, checkpoint_every=1, stop_after=2
        )
    writer = _stopped_while_writing(first(out), out, past=2)
    try:
        started = time.monotonic()
        refused = subprocess.run(second(out), capture_output=True, text=True, timeout=60)
        assert refused.returncode == 2, refused
        assert f"error: another process (pid {writer.pid}) is writing {out}" in one_error_line(refused.stderr)
        assert time.monotonic() - started < 30  # at once: it does not wait for the lock
    finally:
        writer.send_signal(signal.SIGCONT)
    stdout, stderr = writer.communicate(timeout=120)
    assert writer.returncode == 0, stderr
    assert tree(out) == tree(lone(tmp_path / "alone", **run))


def test_two_writers_started_together_one_proceeds(tmp_path, tree):
    out = tmp_path / "race"
    procs = [
        subprocess.Popen(fresh(out, *who), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for who in (("control", 0), ("random", 1))
    ]
    results = [(p.wait(timeout=120), *p.communicate()) for p in procs]
    assert sorted(code for code, _, _ in results) == [0, 2], results
    winner = [code for code, _, _ in results].index(0)
    refusal = one_error_line(results[1 - winner][2])
    # normally "another process is writing"; "already holds a run" if the winner was done first
    assert "another process" in refusal or "already holds a run" in refusal, refusal
    assert tree(out) == tree(lone(tmp_path / "alone", *(("control", 0), ("random", 1))[winner]))
    assert not [name for name in os.listdir(out) if name.endswith(".tmp")]


def test_temporaries_cannot_collide_and_those_a_killed_writer_left_are_removed(tmp_path, tree):
    out = tmp_path / "run"
    evolution.run("dc", 1, 0, 4, 6, config=devcomp.SimConfig(steps=20), out=out, stop_after=1)
    before = tree(out)
    # what writers killed mid-write leave: today's names (any pid) and the old fixed ones
    for name in (f".{runio.CHECKPOINT}.123-abcd0123.tmp", f".{runio.CONFIG}.tmp"):
        (out / name).write_bytes(b"half a file")
    evolution.resume(out)
    assert sorted(tree(out)) == sorted(before)
    names = {runio.files._temporary(out / runio.CONFIG).name for _ in range(100)}
    assert len(names) == 100 and all(str(os.getpid()) in n for n in names)


def test_the_lock_is_released_when_its_holder_is_killed(tmp_path, tree):
    out = tmp_path / "run"
    writer = _stopped_while_writing(fresh(out, generations=60), out, past=1)
    writer.kill()
    writer.communicate(timeout=30)
    assert (out / runio.LOCK).exists()  # a stale file, but no stale lock
    assert evolution.resume(out).complete
    assert tree(out) == tree(lone(tmp_path / "alone", generations=60))


# ---------------------------------------------------------------- full and read-only disks


def test_a_full_disk_is_one_line_and_the_resumed_run_is_byte_identical(tmpfs, tmp_path, capsys, tree):
    disk = tmpfs("300k")
    out = disk / "run"
    args = [
        "--treatment",
        "control",
        "--envs",
        1,
        "--population",
        4,
        "--generations",
        120,
        "--steps",
        STEPS,
        "--checkpoint-every",
        1,
        "--out",
        out,
    ]
    # leave room for a few dozen generations of the growing checkpoint, table and champions
    filler = disk / "filler"
    filler.write_bytes(b"x" * (240 * 1024))
    assert experiment.main([str(a) for a in args]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert f"error: cannot write {out}/" in err and "No space left on device" in err, err
    assert f"the last checkpoint is intact; free space and run {experiment.PROG} --resume {out}" in err
    kept = rows(out)
    assert 0 < kept < 120, "the disk should fill mid-run"
    assert not [name for name in os.listdir(out) if name.endswith(".tmp")]
    filler.unlink()
    assert experiment.main(["--resume", str(out), "--quiet"]) == 0
    assert tree(out) == tree(lone(tmp_path / "alone", generations=120))


def test_a_read_only_directory_is_one_line_leaves_no_trace_and_resumes(tmpfs, tmp_path, capsys, tree):
    disk = tmpfs("1m")
    out = disk / "run"
    evolution.run(
        "control", 1, 0, 4, 30, config=devcomp.SimConfig(steps=STEPS), out=out, checkpoint_every=1, stop_after=3
    )
    before = tree(out)
    subprocess.run(["mount", "-o", "remount,ro", str(disk)], check=True)
    try:
        assert experiment.main(["--resume", str(out), "--quiet"]) == 2
        err = one_error_line(capsys.readouterr().err)
        assert (
            f"cannot write {out}/.lock: Read-only file system; the last checkpoint is intact; make the "
            f"directory writable and run {experiment.PROG} --resume {out}" in err
        ), err
        assert experiment.main(["--treatment", "dc", "--steps", str(STEPS), "--out", str(disk / "new")]) == 2
        err = one_error_line(capsys.readouterr().err)
        assert f"cannot create {disk / 'new'}: Read-only file system; nothing was written" in err, err
    finally:
        subprocess.run(["mount", "-o", "remount,rw", str(disk)], check=True)
    assert tree(out) == before and not (disk / "new").exists()
    assert experiment.main(["--resume", str(out), "--quiet"]) == 0
    assert tree(out) == tree(lone(tmp_path / "alone"))


@pytest.mark.parametrize(
    "where, says",
    [
        ("file/run", "cannot create {tmp}/file/run: Not a directory"),
        ("file", "{tmp}/file: exists and is not a directory"),
        ("/proc/devcomp-run", "cannot create /proc/devcomp-run: No such file or directory"),
    ],
)
def test_an_unusable_out_is_one_line(tmp_path, capsys, where, says):
    (tmp_path / "file").write_text("mine")
    out = where if where.startswith("/") else tmp_path / where
    assert experiment.main(["--treatment", "dc", "--steps", str(STEPS), "--out", str(out)]) == 2
    assert says.format(tmp=tmp_path) in one_error_line(capsys.readouterr().err)
    assert (tmp_path / "file").read_text() == "mine"


# ---------------------------------------------------------------- refused commands leave no trace


def test_an_impossible_population_is_refused_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "big"
    argv = ["--treatment", "dc", "--envs", "2", "--population", "100000000000", "--steps", "20", "--out", str(out)]
    assert experiment.main(argv) == 2
    err = one_error_line(capsys.readouterr().err)
    assert "population 100000000000 over 65 generations needs about" in err and "more than this machine's" in err
    assert not out.exists()
    argv[argv.index("--population") + 1] = "3"
    assert experiment.main(argv[:-2] + ["--generations", "4", "--quiet", "--out", str(out)]) == 0  # the corrected rerun


def test_a_refused_study_run_leaves_no_trace(tmp_path, capsys):
    tiny = ["--preset", "tiny", "--steps", "20", "--quiet", "--out", str(tmp_path / "s")]
    assert study_cli.main(["run", "--population", "100000000000", *tiny]) == 2
    assert "needs about" in one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "s").exists()
    # a second `study run` while one holds the directory does not touch study.json
    s = study.Study(("dc",), (2,), (0,), population=4, generations=6, sim=devcomp.SimConfig(steps=20))
    study.prepare(s, tmp_path / "s")
    before = (tmp_path / "s" / "study.json").read_bytes()
    lock = study.lock.StudyLock(tmp_path / "s")
    try:
        assert study_cli.main(["run", "--seeds", "5", *tiny]) == 2
        assert "another `study run` is working on it" in one_error_line(capsys.readouterr().err)
    finally:
        lock.release()
    assert (tmp_path / "s" / "study.json").read_bytes() == before


@pytest.mark.parametrize(
    "argv, named",
    [
        (["--treatment", "dc", "--steps", "1"], "argument --steps: must be an integer at least 2, got 1"),
        (["--treatment", "dc", "--steps", "100000000000"], "argument --steps: must be an integer at most 2147483647"),
        (
            ["--treatment", "dc", "--threads", "100000000000"],
            "argument --threads: must be an integer at most 2147483647",
        ),
        (["--treatment", "dc", "--out", ""], "argument --out: must not be empty"),
        (["--resume", ""], "argument --resume: must not be empty"),
    ],
)
def test_the_experiment_checks_its_inputs_first(capsys, argv, named):
    with pytest.raises(SystemExit) as exit_:
        experiment.main(argv)
    assert exit_.value.code == 2 and named in one_error_line(capsys.readouterr().err.splitlines()[-1])


@pytest.mark.parametrize(
    "argv, named",
    [
        (["run", "--seeds", "100000000000", "--out", "x"], "argument --seeds: must be an integer at most 10000"),
        (["run", "--steps", "1", "--out", "x"], "argument --steps: must be an integer at least 2, got 1"),
        (["run", "--out", ""], "argument --out: must not be empty"),
        (["analyze", ""], "argument STUDY_DIR: must not be empty"),
    ],
)
def test_the_study_checks_its_inputs_first(capsys, argv, named):
    with pytest.raises(SystemExit) as exit_:
        study_cli.main(argv)
    assert exit_.value.code == 2 and named in capsys.readouterr().err.strip().splitlines()[-1]


# ---------------------------------------------------------------- interrupts and resume


def test_an_interrupt_during_generation_0_does_not_claim_a_kept_generation(tmp_path, capsys, monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(devcomp.sim, "evaluate_batch", interrupted)
    out = tmp_path / "run"
    assert experiment.main(["--treatment", "dc", "--steps", "20", "--quiet", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "last completed generation" not in err and "no generation was completed" in err, err
    assert f"{experiment.PROG} --resume {out} starts it again from generation 0" in err
    assert sorted(p.name for p in out.iterdir()) == [".lock", "config.json", "provenance.json"]


def test_hints_are_shell_quoted(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(devcomp.sim, "evaluate_batch", lambda *a, **k: (_ for _ in ()).throw(KeyboardInterrupt))
    out = tmp_path / "my runs" / "it's here"
    assert experiment.main(["--treatment", "dc", "--steps", "20", "--quiet", "--out", str(out)]) == 130
    hint = capsys.readouterr().err.split(" --resume ", 1)[1].split(" starts")[0]
    assert subprocess.run(["sh", "-c", f"printf %s {hint}"], capture_output=True, text=True).stdout == str(out)


class Crash(Exception):
    pass


def crash_at(call):
    """An evaluator that fails (not an interrupt: nothing is saved) on its `call`-th call."""
    calls = []

    def evaluate(*args, **kwargs):
        calls.append(1)
        if len(calls) == call:
            raise Crash
        return devcomp.evaluate_batch(*args, **kwargs)

    return evaluate


def test_resume_keeps_checkpoint_every_unless_told_otherwise(tmp_path, tree):
    out = tmp_path / "run"
    kwargs = dict(config=devcomp.SimConfig(steps=20))
    evolution.run("control", 1, 0, 4, 40, out=out, checkpoint_every=3, stop_after=2, **kwargs)
    assert json.loads((out / runio.CONFIG).read_text())["checkpoint_every"] == 3
    # resumed at generation 2 without saying K, then crashed in generation 8: the last
    # checkpoint is generation 6 (K = 3), not generation 1 (what K = 10 would have kept)
    with pytest.raises(Crash):
        evolution.resume(out, evaluator=crash_at(7))
    assert rows(out) == 7
    assert json.loads((out / runio.CONFIG).read_text())["checkpoint_every"] == 3
    # the command too: no --checkpoint-every on --resume keeps 3; a given one replaces it
    assert experiment.main(["--resume", str(out), "--quiet"]) == 0
    assert json.loads((out / runio.CONFIG).read_text())["checkpoint_every"] == 3
    assert evolution.resume(out, checkpoint_every=10).complete
    # the default is not written down, so default runs keep the bytes they always had
    config = json.loads((out / runio.CONFIG).read_text())
    assert "checkpoint_every" not in config
    assert list(config) == [
        "format",
        "devcomp_version",
        "numpy_version",
        "treatment",
        "envs",
        "environments",
        "seed",
        "population",
        "budget_generations",
        "generations",
        "evaluations_per_generation",
        "reuse",
        "sheets",
        "simulations",
        "sim",
    ]
    # and it is not part of the run's identity: the results are the same bytes whatever K was
    evolution.run("control", 1, 0, 4, 40, out=tmp_path / "default", **kwargs)
    assert tree(out) == tree(tmp_path / "default")


@pytest.mark.slow
def test_sigint_stops_a_command_started_with_sigint_ignored(tmp_path, tree):
    """`cmd &` from a script (or nohup) starts the command with SIGINT ignored."""
    out = tmp_path / "run"
    argv = fresh(out, generations=200, every=10)
    proc = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    deadline = time.monotonic() + 60
    while rows(out) < 11:  # its second checkpoint: mid-run
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "are kept in" in stderr and f"--resume {out}" in stderr and "Traceback" not in stderr
    assert 11 <= rows(out) < 200
    assert evolution.resume(out).complete
    assert tree(out) == tree(lone(tmp_path / "alone", generations=200, every=10))


# ---------------------------------------------------------------- analysis


def test_analyze_without_a_finished_run_fails_in_one_line(tmp_path, capsys):
    s = study.Study(("dc",), (2,), (0, 1), population=4, generations=6, sim=devcomp.SimConfig(steps=20))
    study.prepare(s, tmp_path)
    evolution.run("dc", 2, 0, 4, 6, config=s.sim, out=study.run_dir(tmp_path, study.Cell("dc", 2, 0)), stop_after=1)
    assert study_cli.main(["analyze", str(tmp_path)]) == 1
    err = one_error_line(capsys.readouterr().err)
    assert f"{tmp_path}: no finished run to analyze (1 partial, 1 new)" in err
    assert not (tmp_path / "report").exists()


def test_analyze_names_unreadable_runs_on_the_console(tmp_path, capsys):
    s = study.Study(("dc",), (2,), (0, 1), population=4, generations=6, sim=devcomp.SimConfig(steps=20))
    study.run_study(s, tmp_path, workers=1)
    (study.run_dir(tmp_path, study.Cell("dc", 2, 1)) / runio.CHAMPION).write_bytes(b"garbage")
    assert study_cli.main(["analyze", str(tmp_path), "--resamples", "100"]) == 0
    err = capsys.readouterr().err
    assert "warning: cannot read a run, left out: " in err and "dc-E2-seed1/champion.npz: corrupt" in err


def test_analyze_into_an_unwritable_place_is_one_line(tmp_path, capsys):
    s = study.Study(("dc",), (2,), (0,), population=4, generations=6, sim=devcomp.SimConfig(steps=20))
    study.run_study(s, tmp_path, workers=1)
    (tmp_path / "file").write_text("mine")
    assert study_cli.main(["analyze", str(tmp_path), "--resamples", "100", "--out", str(tmp_path / "file")]) == 2
    assert "file" in one_error_line(capsys.readouterr().err)


def test_a_replay_onto_a_full_disk_is_one_line(tmpfs, tmp_path, capsys, tree):
    run = tmp_path / "run"
    evolution.run("dc", 2, 0, 4, 4, config=devcomp.SimConfig(steps=60), out=run)
    before = tree(run)
    out = tmpfs("100k") / "pictures"
    assert replay_cli.main([str(run), "--out", str(out)]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert f"error: cannot write {out}/" in err and "No space left on device; the run directory is only read" in err
    assert tree(run) == before


# ---------------------------------------------------------------- one run's failure is that run's alone


@pytest.fixture
def mounts():
    """mount(*options, where): `mount OPTIONS WHERE`, undone (last first) after the test; skipped
    where mounting is not permitted."""
    mounted = []

    def mount(*options, where):
        done = subprocess.run(["mount", *map(str, options), str(where)], capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"mounting is not permitted here ({done.stderr.strip() or done.returncode})")
        if "remount" not in " ".join(map(str, options)):
            mounted.append(where)

    yield mount
    for where in reversed(mounted):
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


def test_in_the_local_pool_a_run_that_cannot_write_fails_alone_with_its_own_error(tmp_path, mounts):
    """A full disk, a read-only directory and a run directory deleted mid-run, each under one run of
    a local-pool study: each of those runs is named with its OS error, the other one finishes, exit 1;
    once the cause is fixed the same command continues the study to its end."""
    out = tmp_path / "s"
    full, read_only, deleted = (out / "runs" / name for name in ("dc-E1-seed0", "control-E1-seed0", "control-E1-seed1"))
    for d, size in ((full, "64k"), (read_only, "4m")):  # 64k: room for a few generations of dc
        d.mkdir(parents=True)
        mounts("-t", "tmpfs", "-o", f"size={size}", "tmpfs", where=d)
    mounts("-o", "remount,ro", where=read_only)
    argv = [sys.executable, "-m", "devcomp.study", "run", "--treatments", "dc", "control", "--envs", "1"]
    argv += ["--seeds", "2", "--population", "4", "--generations", "40", "--steps", STEPS, "--checkpoint-every", "1"]
    argv = [*map(str, argv), "--workers", "2", "--quiet", "--out", str(out)]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while rows(deleted) < 2:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline
            time.sleep(0.005)
        os.rename(deleted, tmp_path / "gone")  # rm -rf, in one step: the run cannot finish its deletion's race
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 1, stdout + stderr
    assert "runs: 1 started, 0 resumed, 0 already finished, 3 failed" in stdout, stdout
    assert "BrokenProcessPool" not in stdout + stderr and "Traceback" not in stderr, stderr
    named = [line.strip().split(": ", 1) for line in stderr.splitlines() if line.startswith("  ") and ": " in line]
    failures = dict(named)
    assert f"cannot write {full}/" in failures["dc-E1-seed0"] and "No space left on device" in failures["dc-E1-seed0"]
    assert f"cannot write {read_only}/" in failures["control-E1-seed0"], failures
    assert "Read-only file system" in failures["control-E1-seed0"], failures
    assert f"{deleted}/" in failures["control-E1-seed1"] and "No such file or directory" in failures["control-E1-seed1"]
    assert f"continue with\n  {study_cli.PROG} run --out {out}" in stderr
    assert study.run_status(study.load_study(out), out, study.Cell("dc", 1, 1)).state == "finished"
    # fixed: space freed, the directory writable again, the deleted one simply gone
    mounts("-o", "remount,size=4m", where=full)
    mounts("-o", "remount,rw", where=read_only)
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "runs: 2 started, 1 resumed, 1 already finished, 0 failed" in done.stdout, done.stdout


class Unpicklable(Exception):
    """A plug-in's own error holding what cannot be pickled (also once Dask, imported, makes
    exceptions with their own __init__ picklable through tblib)."""

    def __init__(self, path, why):
        super().__init__(f"{path}: {why}")
        self.held = threading.Lock()


@pytest.mark.parametrize("with_dask", [False, True], ids=["plain", "dask-imported"])
def test_a_failure_that_cannot_travel_back_from_a_pool_worker_keeps_its_kind_and_message(monkeypatch, with_dask):
    import pickle

    if with_dask:
        pytest.importorskip("distributed")  # installs tblib's pickling of exceptions, with their context

    from devcomp.study import worker

    error = runio.WriteError("/r/x.npz", OSError(28, "No space left on device"), "create")
    again = pickle.loads(pickle.dumps(error))
    assert (str(again), again.errno, again.path, again.verb) == (str(error), 28, error.path, "create")

    def fails(*args):
        raise Unpicklable("/r", "a plug-in's own error")

    monkeypatch.setattr(worker, "run_one", fails)
    with pytest.raises(worker.RunFailed) as caught:
        worker.run_in_pool()
    assert str(pickle.loads(pickle.dumps(caught.value))) == "Unpicklable: /r: a plug-in's own error"
