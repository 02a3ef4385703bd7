"""The experiment command and the engine on the real simulator (short simulations, tiny budgets)."""

import csv
import fcntl
import json
import os
import pty
import signal
import struct
import subprocess
import sys
import termios
import time

import numpy as np
import pytest

import devcomp
from devcomp import evolution, runio
from devcomp.cli.experiment import main

SHORT = devcomp.SimConfig(steps=40)


def cli(*args):
    return main([str(a) for a in args])


@pytest.mark.parametrize("treatment", devcomp.TREATMENTS)  # every built-in: test_treatments.py
def test_cli_runs_each_treatment(tmp_path, capsys, treatment):
    out = tmp_path / "run"
    assert (
        cli(
            "--treatment",
            treatment,
            "--envs",
            2,
            "--population",
            4,
            "--generations",
            6,
            "--steps",
            20,
            "--threads",
            2,
            "--quiet",
            "--out",
            out,
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert f"results in {out}" in printed and "scaled down from the paper" in printed
    assert "--steps 20" in printed
    assert sorted(p.name for p in out.iterdir()) == [
        ".lock",
        "champion.npz",
        "champions.npz",
        "checkpoint.npz",
        "config.json",
        "generations.csv",
        "provenance.json",
    ]
    with open(out / "generations.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == [
        "generation",
        "evaluations",
        "simulations",
        "score",
        "fitness_front",
        "fitness_back",
        "fitness_min",
        "fitness_max",
        "dev_fitness_front",
        "dev_fitness_back",
        "compression",
        "median_score",
        "faults",
    ]
    developmental = treatment in ("dc", "reverse-dc")
    assert len(rows) == (3 if developmental else 6)
    assert rows[-1]["evaluations"] == str(6 * 4 * 2)
    assert all((r["compression"] != "") == developmental for r in rows)
    assert all((r["dev_fitness_back"] != "") == developmental for r in rows)
    for r in rows:
        assert float(r["fitness_min"]) == min(float(r["fitness_front"]), float(r["fitness_back"]))
    config = json.loads((out / "config.json").read_text())
    assert config["treatment"] == treatment and config["sim"]["steps"] == 20
    assert config["devcomp_version"] == devcomp.__version__
    champion = runio.read_champion(out)
    assert champion.genome.shape == ((3 if developmental else 1), 5, 8)
    assert champion.min_fitness == float(rows[-1]["fitness_min"])


def test_the_module_runs_as_a_command(tmp_path):
    command = [
        sys.executable,
        "-m",
        "devcomp.experiment",
        "--treatment",
        "dc",
        "--envs",
        "1",
        "--population",
        "3",
        "--generations",
        "4",
        "--steps",
        "10",
    ]
    out = tmp_path / "run"
    done = subprocess.run(command + ["--out", str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"results in {out}" in done.stdout
    # stderr is not a terminal: plain lines, no bar drawn into a log file
    assert "generation 2/2" in done.stdout and done.stderr == ""
    assert "nominal simulations (the paper's budget count)" in done.stdout
    assert "score" in done.stdout and "(the mean fitness of its 2 simulations)" in done.stdout
    # on a terminal, the tqdm bar
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a 0x0 terminal draws no bar
    with os.fdopen(leader, "rb", buffering=0) as terminal:
        proc = subprocess.Popen(command + ["--out", str(tmp_path / "bar")], stdout=subprocess.DEVNULL, stderr=follower)
        os.close(follower)
        drawn = b""
        while True:
            try:
                chunk = terminal.read(4096)
            except OSError:  # EIO: the child closed its end
                break
            if not chunk:
                break
            drawn += chunk
        assert proc.wait(timeout=120) == 0
    assert b"gen" in drawn and b"generation 2/2" not in drawn


@pytest.mark.parametrize(
    "args,named",
    [
        ([], "argument --treatment: required"),
        (["--treatment", "nope"], "argument --treatment: invalid choice: 'nope'"),
        (["--treatment", "dc", "--envs", "5"], "argument --envs: must be an integer from 1 to 4, got 5"),
        (["--treatment", "dc", "--envs", "0"], "argument --envs: must be an integer from 1 to 4, got 0"),
        (["--treatment", "dc", "--envs", "two"], "argument --envs: expected an integer, got 'two'"),
        (["--treatment", "dc", "--population", "0"], "argument --population: must be an integer at least 1"),
        (["--treatment", "dc", "--generations", "1"], "argument --generations: generations must be at least 2 for dc"),
        (["--treatment", "dc", "--seed", "-4"], "argument --seed: must be an integer at least 0, got -4"),
        (["--treatment", "dc", "--threads", "0"], "argument --threads"),
        (["--treatment", "dc", "--checkpoint-every", "x"], "argument --checkpoint-every"),
        (["--treatment", "dc", "--steps", "0"], "argument --steps"),
        (["--treatment", "dc", "--preset", "huge"], "argument --preset: invalid choice"),
    ],
)
def test_bad_arguments_give_one_error_line_naming_them(capsys, args, named):
    with pytest.raises(SystemExit) as exit_:
        main(args)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert named in err.strip().splitlines()[-1]


def test_run_directory_errors_are_one_line(tmp_path, capsys):
    out = tmp_path / "run"
    base = [
        "--treatment",
        "dc",
        "--envs",
        1,
        "--population",
        3,
        "--generations",
        4,
        "--steps",
        10,
        "--quiet",
        "--out",
        out,
    ]
    assert cli(*base) == 0
    capsys.readouterr()
    assert cli(*base) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "already holds a run" in err[0] and f"--resume {out}" in err[0]

    assert cli("--resume", tmp_path / "missing") == 2
    assert "missing/config.json: no such file" in capsys.readouterr().err

    with pytest.raises(SystemExit):
        cli("--resume", out, "--envs", 3)
    assert "argument --envs: 3 contradicts the run being resumed (1 in" in capsys.readouterr().err
    assert cli("--resume", out, "--envs", 1, "--quiet") == 0  # agreeing flags are fine

    (out / "checkpoint.npz").write_bytes(b"garbage")
    assert cli("--resume", out) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "checkpoint.npz: corrupt or truncated" in err[0]


def real_run(out, **kw):
    kw = {"treatment": "dc", "envs": 2, "seed": 3, "population": 6, "generations": 12, "config": SHORT, **kw}
    return evolution.run(out=out, **kw)


def test_same_seed_gives_identical_files_whatever_the_threads(tmp_path, tree):
    real_run(tmp_path / "one", threads=1)
    real_run(tmp_path / "two", threads=2)
    real_run(tmp_path / "other-seed", threads=2, seed=4)
    assert tree(tmp_path / "one") == tree(tmp_path / "two")
    one, other = tree(tmp_path / "one"), tree(tmp_path / "other-seed")
    assert one["generations.csv"] != other["generations.csv"]
    assert one["champion.npz"] != other["champion.npz"]


@pytest.mark.parametrize("treatment", ["control", "dc", "reverse-dc"])
def test_reuse_is_byte_identical_to_simulating_everything_on_the_real_core(tmp_path, treatment, tree):
    reused = real_run(tmp_path / "reuse", treatment=treatment, envs=3, generations=16)
    everything = real_run(tmp_path / "all", treatment=treatment, envs=3, generations=16, reuse=False)
    assert tree(tmp_path / "reuse")["champion.npz"] == tree(tmp_path / "all")["champion.npz"]
    for field in reused.table.dtype.names:
        if field != "simulations":
            np.testing.assert_array_equal(reused.table[field], everything.table[field], err_msg=field)
    np.testing.assert_array_equal(reused.genomes, everything.genomes)
    assert reused.table["simulations"][-1] < everything.table["simulations"][-1]


# An interrupted command, resumed, ends with the same files as an uninterrupted run.
KILL_RUN = dict(treatment="dc", envs=2, seed=5, population=6, generations=200, config=devcomp.SimConfig(steps=100))


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory, tree):
    out = tmp_path_factory.mktemp("uninterrupted") / "run"
    evolution.run(out=out, checkpoint_every=3, **KILL_RUN)
    return tree(out)


def _command(out):
    r = KILL_RUN
    return [
        sys.executable,
        "-m",
        "devcomp.experiment",
        "--treatment",
        r["treatment"],
        "--envs",
        str(r["envs"]),
        "--seed",
        str(r["seed"]),
        "--population",
        str(r["population"]),
        "--generations",
        str(r["generations"]),
        "--steps",
        str(r["config"].steps),
        "--checkpoint-every",
        "3",
        "--quiet",
        "--out",
        str(out),
    ]


def _start_and_signal(out, sig):
    proc = subprocess.Popen(_command(out), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    table = out / "generations.csv"
    deadline = time.monotonic() + 60
    # wait for the second checkpoint (generation 3), so the kill lands mid-run
    while not (table.exists() and len(table.read_text().splitlines()) >= 5):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    time.sleep(0.1)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    return proc.returncode, stdout, stderr


@pytest.mark.slow
def test_killed_command_resumed_equals_uninterrupted(tmp_path, uninterrupted, tree):
    out = tmp_path / "run"
    code, _, _ = _start_and_signal(out, signal.SIGKILL)
    assert code == -signal.SIGKILL, "the run finished before it was killed: make it longer"
    assert len((out / "generations.csv").read_text().splitlines()) < 101
    resumed = subprocess.run(
        [sys.executable, "-m", "devcomp.experiment", "--resume", str(out), "--checkpoint-every", "3", "--quiet"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert resumed.returncode == 0, resumed.stderr
    assert tree(out) == uninterrupted  # a temporary file a kill left behind is consumed too


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_interrupted_command_saves_and_resumes_to_the_same_files(tmp_path, uninterrupted, sig, tree):
    out = tmp_path / "run"
    code, _, stderr = _start_and_signal(out, sig)
    assert code == 130, stderr
    assert f"--resume {out}" in stderr and "Traceback" not in stderr
    assert evolution.resume(out, checkpoint_every=3).complete
    assert tree(out) == uninterrupted


def test_an_odd_budget_for_dc_states_its_rounding_and_what_the_run_spends(tmp_path, capsys):
    args = ["--treatment", "dc", "--envs", "2", "--population", "6", "--generations", "3", "--steps", "10"]
    assert main([*args, "--threads", "1", "--quiet", "--out", str(tmp_path / "odd")]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[0]
    # 2 floor(G/2) P E = 2 * 1 * 6 * 2: the header promises what the table's last row counts
    assert "1 generation of 6 (--generations 3 rounded down to 2" in header, header
    assert "24 nominal simulations, 1 thread" in header, header
    assert int(runio.read_table(tmp_path / "odd")["evaluations"][-1]) == 24
    assert "done: 1 generation in" in out
    assert main([*args[:-4], "--generations", "4", "--steps", "10", "--threads", "1", "--quiet", "--out",
                 str(tmp_path / "even")]) == 0  # fmt: skip
    header = capsys.readouterr().out.splitlines()[0]
    assert "2 generations of 6 (half of the 4-generation control-equivalent budget), 48 nominal" in header, header


def test_the_result_is_read_against_standing_still(tmp_path, capsys, monkeypatch):
    from devcomp import analysis

    args = ["--treatment", "control", "--envs", "2", "--population", "3", "--generations", "2", "--steps", "50"]
    assert main([*args, "--threads", "1", "--quiet", "--out", str(tmp_path / "run")]) == 0
    out = capsys.readouterr().out
    champion = runio.read_champion(tmp_path / "run")
    still = analysis.stand_still_fitness(runio.read_config(tmp_path / "run").sim, 2)
    line = next(line for line in out.splitlines() if line.startswith("standing still"))
    assert f"standing still (the zero controller) scores {still:.4f}" in line
    kind = "specialist" if champion.min_fitness < still else "generalist"
    assert f"the run champion is a {kind}" in line, line
    # a standing still that scores more than the champion's worst environment makes it a specialist
    monkeypatch.setattr(analysis, "stand_still_fitness", lambda *a: champion.min_fitness + 0.01)
    assert main([*args, "--threads", "1", "--quiet", "--out", str(tmp_path / "second")]) == 0
    assert "the run champion is a specialist: worse than standing still in" in capsys.readouterr().out
    monkeypatch.setattr(analysis, "stand_still_fitness", lambda *a: champion.min_fitness - 0.01)
    assert main([*args, "--threads", "1", "--quiet", "--out", str(tmp_path / "third")]) == 0
    assert "the run champion is a generalist" in capsys.readouterr().out
