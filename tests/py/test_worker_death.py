"""A local pool worker killed by SIGKILL (as the kernel's OOM killer does) is its own run's failure
alone: the run is named with the signal and resumed on a fresh worker (given up after
runners.ALLOWED_FAILURES retries, as Dask does), and the other runs go on to their end."""

import os
import subprocess
import sys
from pathlib import Path

from devcomp import runio, study
from devcomp.study import runners

HERE = Path(__file__).parent


def test_a_killed_pool_worker_fails_its_own_run_alone_and_is_retried_on_a_fresh_one(tmp_path):
    out, kills = tmp_path / "s", tmp_path / "kills"
    argv = [sys.executable, "-m", "devcomp.study", "run", "--plugin", "killing_plugins", "--treatments", "dc"]
    argv += ["--envs", "1", "--seeds", "1", "--selection", "truncation", "kills-its-worker-once", "kills-its-worker"]
    argv += ["--population", "4", "--generations", "16", "--steps", "50", "--checkpoint-every", "1"]
    argv += ["--workers", "2", "--quiet", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(HERE), "DEVCOMP_KILL_ONCE": str(tmp_path / "once")}
    env["DEVCOMP_KILL_LOG"] = str(kills)
    done = subprocess.run(argv, capture_output=True, text=True, timeout=180, env=env)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "Traceback" not in done.stderr and "BrokenProcessPool" not in done.stdout + done.stderr, done.stderr
    assert "runs: 1 started, 1 resumed, 0 already finished, 1 failed" in done.stdout, done.stdout
    killed = [line.split() for line in kills.read_text().splitlines()]
    once, always = "dc+kills-its-worker-once-E1-seed0", "dc+kills-its-worker-E1-seed0"
    assert [pid for name, pid in killed if name == "kills-its-worker-once"] == [
        line.split("(pid ")[1].split(")")[0] for line in done.stderr.splitlines() if line.startswith(f"{once}: ")
    ]
    pids = [pid for name, pid in killed if name == "kills-its-worker"]
    assert len(pids) == runners.ALLOWED_FAILURES + 1, killed
    for attempt, pid in enumerate(pids[:-1], start=2):
        said = f"{always}: its worker process (pid {pid}) was killed by SIGKILL; attempt {attempt} resumes it"
        assert said in done.stderr, done.stderr
    failures = dict(line.strip().split(": ", 1) for line in done.stderr.splitlines() if line.startswith("  dc"))
    assert set(failures) == {always}, failures
    assert f"in each of its {len(pids)} attempts (" in failures[always], failures
    assert ", ".join(f"pid {pid} killed by SIGKILL" for pid in pids) in failures[always], failures
    # the others went on to their end; the run killed once resumed from its checkpoint on a fresh
    # worker and ended as the same method uninterrupted (truncation) did
    grid = study.load_study(out)
    states = {c.name: study.run_status(grid, out, c).state for c in grid.cells()}
    assert states == {"dc-E1-seed0": "finished", once: "finished", always: "partial"}, states
    for name in ("generations.csv", "champions.npz", "champion.npz"):
        assert (out / "runs" / once / name).read_bytes() == (out / "runs" / "dc-E1-seed0" / name).read_bytes(), name
    actions = {r["run"]: (r["action"], r["from_generation"]) for r in study.read_log(out)}
    assert actions["dc-E1-seed0"] == ("started", 0) and actions[once][0] == "resumed" and actions[once][1] > 0
    assert len(runio.read_table(out / "runs" / always)) < 16
