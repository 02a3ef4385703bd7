"""Studies on the real core (short simulations, tiny budgets): local pool, Dask, interruption."""

import json
import multiprocessing
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from devcomp import evolution, runio, study
from devcomp.cli import study as study_cli
from devcomp.sim import default_threads
from devcomp.study import Cell, Study, run_status, run_study, worker

# conftest's tiny_study, run once with the local pool, is what every other way must reproduce


def test_local_pool_runs_every_cell_in_the_experiments_format(tiny_study, tmp_path, tree):
    tiny, reference = tiny_study
    runs = sorted(p.name for p in (reference / "runs").iterdir())
    assert runs == sorted(c.name for c in tiny.cells()) and len(runs) == 6
    for c in tiny.cells():
        assert run_status(tiny, reference, c).state == "finished"
    # a study's run directory is exactly what the experiment writes for that cell
    alone = tmp_path / "alone"
    evolution.run("dc", 2, 1, 4, 6, config=tiny.sim, out=alone)
    assert tree(alone) == tree(reference / "runs" / "dc-E2-seed1")
    assert json.loads((reference / "study.json").read_text())["seeds"] == [0, 1, 2]
    log = study.read_log(reference)
    assert sorted(r["run"] for r in log) == runs and {r["action"] for r in log} == {"started"}


def test_pool_runs_share_the_cores_and_take_up_those_a_finished_run_frees(monkeypatch):
    clock = iter(float(t) for t in range(100)).__next__
    going = worker.RunsGoing(multiprocessing.get_context("spawn").Array("i", 2), 0)
    monkeypatch.setattr(worker, "_pool_cores", (4, going))
    a, b = worker.Cores(None, clock), worker.Cores(None, clock)
    with a:  # t = 0: alone, all 4 cores
        assert a.threads == 4 and a() == 4  # t = 1
        with b:  # t = 2
            assert b.threads == 2 and a() == 2  # t = 3: a's 2 s at 4 threads charged, then half each
            assert b() == 2  # t = 4
        # b left at t = 5
        assert a() == 4  # t = 6: a's 3 s at 2 threads charged, then all 4 again
    # a left at t = 7: 3 s at 4 threads, 3 s at 2, 1 s at 4
    assert a.core_seconds == 12 + 6 + 4 and a.mean == pytest.approx(22 / 7)
    assert b.core_seconds == 3 * 2 and worker._pool_cores[1].value == 0
    with worker.Cores(3, clock) as fixed:
        assert fixed() == 3 and fixed.mean == 3.0
    monkeypatch.setattr(worker, "_pool_cores", None)
    with pytest.raises(RuntimeError, match="pool"):
        worker.Cores(None)


def test_dask_local_cluster_gives_byte_identical_run_directories(tiny_study, tmp_path, tree):
    tiny, reference = tiny_study
    summary = run_study(tiny, tmp_path, workers=2, dask="local")
    assert not summary.failed and len(summary.done) == 6
    assert tree(tmp_path / "runs") == tree(reference / "runs")


def test_rerun_skips_finished_runs_and_resumes_interrupted_ones(tiny_study, tmp_path, tree, stamps):
    tiny, reference = tiny_study
    work = tmp_path / "study"
    shutil.copytree(reference, work)
    (work / "log.jsonl").unlink()
    # dc seed 1: stopped after 2 of its 3 generations; control seed 2: never started;
    # control seed 0: killed between writing its table and its champion (stale champion.npz)
    shutil.rmtree(work / "runs" / "dc-E2-seed1")
    evolution.run("dc", 2, 1, 4, 6, config=tiny.sim, out=work / "runs" / "dc-E2-seed1", stop_after=2)
    shutil.rmtree(work / "runs" / "control-E2-seed2")
    stale = tmp_path / "stale"
    evolution.run("control", 2, 0, 4, 6, config=tiny.sim, out=stale, stop_after=1)
    shutil.copy(stale / "champion.npz", work / "runs" / "control-E2-seed0" / "champion.npz")
    assert run_status(tiny, work, Cell("control", 2, 0)).state == "partial"
    # dc seed 2: killed while its last save had written the table but not yet champions.npz
    short = tmp_path / "short"
    evolution.run("dc", 2, 2, 4, 6, config=tiny.sim, out=short, stop_after=2)
    shutil.copy(short / "champions.npz", work / "runs" / "dc-E2-seed2" / "champions.npz")
    assert run_status(tiny, work, Cell("dc", 2, 2)).state == "partial"

    untouched = ["dc-E2-seed0", "control-E2-seed1"]
    before = {name: stamps(work / "runs" / name) for name in untouched}
    time.sleep(0.01)  # so that a rewrite would show in the nanosecond mtimes
    summary = run_study(tiny, work, workers=2)
    actions = {r["run"]: r["action"] for r in summary.done}
    assert actions == {
        "dc-E2-seed0": "skipped",
        "dc-E2-seed2": "resumed",
        "control-E2-seed1": "skipped",
        "dc-E2-seed1": "resumed",
        "control-E2-seed2": "started",
        "control-E2-seed0": "resumed",
    }
    log = {r["run"]: r for r in study.read_log(work)}
    assert sorted(log) == ["control-E2-seed0", "control-E2-seed2", "dc-E2-seed1", "dc-E2-seed2"]
    assert log["dc-E2-seed1"]["from_generation"] == 2
    for name in untouched:
        assert stamps(work / "runs" / name) == before[name], name
    assert tree(work / "runs") == tree(reference / "runs")


def finished_runs(study_dir):
    s = study.load_study(study_dir)
    return {cell.name for cell in s.cells() if study.run_status(s, study_dir, cell).state == "finished"}


def saved_unfinished(study_dir) -> dict:
    """Unfinished runs that have saved a generation: name -> simulations in their table."""
    s = study.load_study(study_dir)
    saved = {}
    for cell in s.cells():
        status = run_status(s, study_dir, cell)
        if status.state == "partial" and status.completed:  # a saved generation has simulated
            saved[cell.name] = int(runio.read_table(study.run_dir(study_dir, cell))["simulations"][-1])
    return saved


def cli_study(out, *extra):
    return [
        sys.executable,
        "-m",
        "devcomp.study",
        "run",
        "--preset",
        "tiny",
        "--population",
        "4",
        "--generations",
        "16",
        "--steps",
        "150",
        "--checkpoint-every",
        "2",
        "--quiet",
        "--out",
        str(out),
        *extra,
    ]


@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM"])
def test_a_killed_study_finishes_on_rerun_without_redoing_finished_runs(tmp_path, how, tree, stamps):
    """SIGKILL of the whole process group (the machine dies) or SIGTERM of the study process."""
    out = tmp_path / "killed"
    proc = subprocess.Popen(cli_study(out), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.monotonic() + 60
    # SIGTERM waits until some run has finished and an unfinished one has saved a generation, so
    # that the interrupted attempt has work to log (a run stopped before its first save has none)
    while not (study.read_log(out) and (how == "SIGKILL" or saved_unfinished(out))) and time.monotonic() < deadline:
        time.sleep(0.05)
    first = study.read_log(out)
    assert first, "no run finished within a minute"
    if how == "SIGKILL":
        os.killpg(proc.pid, signal.SIGKILL)
    else:
        proc.send_signal(signal.SIGTERM)
    output = proc.communicate(timeout=60)[0].decode()
    if how == "SIGTERM":
        assert proc.returncode == 130 and "interrupted" in output, output
    # finished on disk: a run can complete its files just before the kill, before the study logs it
    finished = finished_runs(out)
    before = {name: stamps(out / "runs" / name) for name in finished}
    assert len(finished) < 6, "the study ended before it was killed"
    if how == "SIGTERM":
        # an interrupted attempt logs its work, so the log accounts for every simulation kept
        saved = saved_unfinished(out)
        assert saved, "no unfinished run had saved a generation when the study was stopped"
        log = study.read_log(out)
        for name, simulations in saved.items():
            assert any(r["run"] == name and r["action"] == "interrupted" for r in log), name
            assert sum(r["simulations"] for r in log if r["run"] == name) == simulations, name

    done = subprocess.run(cli_study(out), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert f"{len(finished)} already finished" in done.stdout
    for name in finished:
        assert stamps(out / "runs" / name) == before[name], name
    assert len(finished_runs(out)) == 6
    if how == "SIGTERM":
        # and the resumed attempts add theirs: the log's count of each run is its table's
        log = study.read_log(out)
        for name in finished_runs(out):
            final = int(runio.read_table(out / "runs" / name)["simulations"][-1])
            assert sum(r["simulations"] for r in log if r["run"] == name) == final, name

    clean = tmp_path / "clean"
    assert subprocess.run(cli_study(clean), capture_output=True, timeout=120).returncode == 0
    assert tree(out / "runs") == tree(clean / "runs")


def test_other_settings_are_refused(tiny_study, tmp_path, tree):
    tiny, reference = tiny_study
    work = tmp_path / "s"
    shutil.copytree(reference, work)
    bigger = Study(**{**tiny.__dict__, "population": 5})
    with pytest.raises(runio.RunDirError, match="other settings.*population 4 there, 5 here"):
        run_study(bigger, work)
    # a run directory left by other settings is named as failed, not overwritten
    (work / "study.json").unlink()
    before = tree(work / "runs")
    summary = run_study(bigger, work, workers=2)
    assert sorted(summary.failed) == sorted(c.name for c in tiny.cells())
    assert "dc-E2-seed0: a run of other settings (population 4, the study's 5)" in summary.failed["dc-E2-seed0"]
    assert tree(work / "runs") == before


def test_a_damaged_run_is_reported_by_name_and_the_others_go_on(tiny_study, tmp_path, capsys):
    tiny, reference = tiny_study
    work = tmp_path / "s"
    shutil.copytree(reference, work)
    shutil.rmtree(work / "runs" / "dc-E2-seed2")
    # beyond repair: the checkpoint the other files are rebuilt from is damaged too
    (work / "runs" / "control-E2-seed1" / "champion.npz").write_bytes(b"garbage")
    (work / "runs" / "control-E2-seed1" / "checkpoint.npz").write_bytes(b"garbage")
    summary = run_study(tiny, work, workers=2)
    assert list(summary.failed) == ["control-E2-seed1"]
    assert "checkpoint.npz: corrupt or truncated" in summary.failed["control-E2-seed1"]
    assert [r["run"] for r in summary.done if r["action"] == "started"] == ["dc-E2-seed2"]
    capsys.readouterr()
    assert study_cli.main(["run", "--out", str(work), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "control-E2-seed1: RunDirError: " in err and f"run --out {work}" in err


@pytest.mark.parametrize("damaged", ["champion.npz", "champions.npz", "generations.csv"])
def test_a_study_rebuilds_a_damaged_result_file_from_the_checkpoint(tiny_study, tmp_path, capsys, damaged, tree):
    """What `experiment --resume` does for one run, the study does on its own and says so."""
    tiny, reference = tiny_study
    work = tmp_path / "s"
    shutil.copytree(reference, work)
    (work / "runs" / "dc-E2-seed1" / damaged).write_bytes(
        b"generation\nx\n" if damaged.endswith(".csv") else b"garbage"
    )
    with pytest.raises(runio.DamagedFileError, match=damaged):
        run_status(tiny, work, Cell("dc", 2, 1))
    assert study_cli.main(["run", "--out", str(work), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "0 started, 0 resumed, 1 repaired, 5 already finished, 0 failed" in out
    assert "dc-E2-seed1: rebuilt from its checkpoint" in out and f"{damaged}: corrupt" in out
    assert tree(work / "runs") == tree(reference / "runs")
    assert [r["action"] for r in study.read_log(work) if r["run"] == "dc-E2-seed1"][-1] == "repaired"


def test_the_grid_may_grow(tiny_study, tmp_path):
    tiny, reference = tiny_study
    work = tmp_path / "s"
    shutil.copytree(reference, work)
    more = Study(**{**tiny.__dict__, "seeds": (0, 1, 2, 3)})
    summary = run_study(more, work, workers=1)
    assert sorted(r["run"] for r in summary.done if r["action"] == "started") == ["control-E2-seed3", "dc-E2-seed3"]


def test_one_study_process_at_a_time(tiny_grid, tmp_path):
    study.prepare(tiny_grid, tmp_path)
    lock = study.lock.StudyLock(tmp_path)
    try:
        with pytest.raises(runio.RunDirError, match="another `study run` is working on it"):
            run_study(tiny_grid, tmp_path)
    finally:
        lock.release()


@pytest.mark.parametrize(
    "args,named",
    [
        (["run", "--treatments", "dc", "nope", "--out", "x"], "argument --treatments: invalid choice: 'nope'"),
        (["run", "--envs", "5", "--out", "x"], "envs must be an integer from 1 to 4, got 5"),
        (["run", "--envs", "2", "2", "--out", "x"], "envs repeat a value: [2, 2]"),
        (["run", "--seeds", "0", "--out", "x"], "argument --seeds: must be an integer at least 1, got 0"),
        (["run", "--treatments", "dc", "--generations", "1", "--out", "x"], "generations must be at least 2 for dc"),
        (["run", "--preset", "huge", "--out", "x"], "argument --preset: invalid choice"),
    ],
)
def test_bad_arguments_give_one_error_line(capsys, args, named):
    with pytest.raises(SystemExit) as exit_:
        study_cli.main(args)
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and named in err.strip().splitlines()[-1]


def test_presets(tiny_grid):
    paper = study.PRESETS["paper"]
    assert (paper.population, paper.generations, paper.seeds) == (200, 1500, 100)
    assert set(paper.treatments) == {"dc", "control", "random", "reverse-dc"} and paper.envs == (2, 3, 4)
    # control and random simulate about twice what DC does at E = 2
    assert study.cell_cost(tiny_grid, Cell("control", 2, 0)) > study.cell_cost(tiny_grid, Cell("dc", 2, 0))


def test_run_order_resumes_first_then_goes_seed_by_seed_longest_first(tiny_grid):
    statuses = {c: study.RunStatus("new", 0, 6) for c in tiny_grid.cells()}
    statuses[Cell("control", 2, 0)] = study.RunStatus("finished", 6, 6)
    statuses[Cell("dc", 2, 2)] = study.RunStatus("partial", 3, 6)
    order = [(c.treatment, c.seed) for c in study.run_order(tiny_grid, statuses)]
    # a study stopped part-way holds the same seeds of every treatment
    assert order == [("dc", 2), ("dc", 0), ("control", 1), ("dc", 1), ("control", 2)]


@pytest.mark.slow
def test_ctrl_c_of_a_dask_local_study_shuts_its_cluster_down_quietly(tmp_path):
    out = tmp_path / "dask"
    # a terminal's Ctrl-C: SIGINT to the whole process group
    proc = subprocess.Popen(
        cli_study(out, "--dask", "local", "--workers", "2"),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
        text=True,
    )
    deadline = time.monotonic() + 90
    while not list((out / "runs").glob("*/generations.csv")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no run reached its first checkpoint"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    output = proc.communicate(timeout=90)[0]
    assert proc.returncode == 130, output
    assert "interrupted: every run keeps its last checkpoint" in output
    # only our own lines: no "Worker process still alive... killing", no cancelled-task warnings
    assert "distributed" not in output and "WARNING" not in output and "Traceback" not in output, output


def test_adopt_copies_finished_runs_of_the_same_cells_and_runs_only_the_rest(tiny_study, tmp_path, tree):
    s, source = tiny_study
    bigger = Study(("dc", "control"), (2,), (0, 1, 2, 3), population=4, generations=6, sim=s.sim)
    out = tmp_path / "bigger"
    summary = run_study(bigger, out, workers=2, adopt_from=(source,))
    actions = {r["run"]: r["action"] for r in summary.done}
    assert [n for n, a in actions.items() if a == "adopted"] == [c.name for c in s.cells()]
    assert {actions["dc-E2-seed3"], actions["control-E2-seed3"]} == {"started"}
    for cell in s.cells():
        assert tree(study.run_dir(out, cell)) == tree(study.run_dir(source, cell))
    log = study.read_log(out)
    assert {r["run"] for r in log if r.get("adopted_from") == str(source)} == {c.name for c in s.cells()}
    assert not list((out / study.RUNS).glob("*.adopting"))


def test_adopted_shorter_runs_are_extended_to_the_bytes_of_a_longer_study(tiny_study, tmp_path, tree):
    s, source = tiny_study
    longer = Study(s.treatments, s.envs, s.seeds, population=4, generations=12, sim=s.sim)
    summary = run_study(longer, tmp_path / "extended", workers=2, adopt_from=(source,))
    actions = [(r["run"], r["action"]) for r in summary.done]
    # adopted at G = 6, then extended
    assert sorted(actions) == sorted([(c.name, a) for c in s.cells() for a in ("adopted", "resumed")])
    resumed = [r for r in summary.done if r["action"] == "resumed"]
    assert {r["from_generation"] for r in resumed} == {3, 6}  # DC runs G / 2 generations
    run_study(longer, tmp_path / "fresh", workers=2)
    assert tree(tmp_path / "extended" / "runs") == tree(tmp_path / "fresh" / "runs")
    # the other way round a run would have to shrink: nothing to adopt, and said so
    shorter = Study(s.treatments, s.envs, s.seeds, population=4, generations=3, sim=s.sim)
    with pytest.raises(runio.RunDirError, match="generations 6 there, 3 here"):
        run_study(shorter, tmp_path / "shorter", adopt_from=(source,))


def test_adopt_refuses_studies_of_other_settings_and_bad_sources(tiny_study, tmp_path):
    s, source = tiny_study
    other = Study(("dc",), (2,), (0,), population=5, generations=6, sim=s.sim)  # another P
    study.prepare(other, tmp_path / "other")
    with pytest.raises(runio.RunDirError, match="not this study's .population 4 there, 5 here"):
        study.adopt(other, tmp_path / "other", [source])
    with pytest.raises(ValueError, match="itself"):
        study.adopt(other, tmp_path / "other", [tmp_path / "other"])
    with pytest.raises(runio.RunDirError, match="nowhere"):
        study.adopt(other, tmp_path / "other", [tmp_path / "nowhere"])


def test_status_reads_where_every_run_stands_and_what_it_cost(tiny_study, tmp_path, capsys):
    tiny, reference = tiny_study
    work = tmp_path / "s"
    shutil.copytree(reference, work)
    shutil.rmtree(work / "runs" / "dc-E2-seed1")
    evolution.run("dc", 2, 1, 4, 6, config=tiny.sim, out=work / "runs" / "dc-E2-seed1", stop_after=2)
    shutil.rmtree(work / "runs" / "control-E2-seed2")
    (work / "runs" / "control-E2-seed0" / "generations.csv").write_text("generation\nx\n")
    # the latest attempt, on a slower machine: 120 ms a simulation, and enough of them to set the ETA
    late = {"action": "interrupted", "run": "dc-E2-seed1", "seconds": 3000.0, "simulations": 25_000, "threads": 1.0}
    # and a run adopted after it, whose record is its source's cost at another rate
    adopted = {**late, "run": "dc-E2-seed0", "seconds": 300.0, "simulations": 30_000, "adopted_from": "elsewhere"}
    with open(work / "log.jsonl", "a") as f:
        f.write(json.dumps(late) + "\n" + json.dumps(adopted) + "\n")
    before = {p: p.stat().st_mtime_ns for p in work.rglob("*")}
    p = study.read_progress(work)
    assert {c.name: s.state for c, s in p.statuses.items()} == {
        "dc-E2-seed0": "finished",
        "dc-E2-seed1": "partial",
        "dc-E2-seed2": "finished",
        "control-E2-seed1": "finished",
        "control-E2-seed2": "new",
    }
    assert p.statuses[Cell("dc", 2, 1)][1:3] == (2, 3)
    last = runio.read_table(work / "runs" / "dc-E2-seed1")[-1]
    worst, best = p.statuses[Cell("dc", 2, 1)].latest
    assert (worst, best) == (last["fitness_min"], last["fitness_max"]) and worst <= best
    assert list(p.unreadable) == [Cell("control", 2, 0)] and "generations.csv" in p.unreadable[Cell("control", 2, 0)]
    log = study.read_log(work)
    assert p.simulations == sum(r["simulations"] for r in log) > 0
    assert p.core_seconds == pytest.approx(sum(r["seconds"] * r["threads"] for r in log))
    assert study.RECENT_SIMULATIONS <= 25_000 < p.simulations
    assert (p.recent_simulations, p.recent_core_ms_per_simulation) == (25_000, pytest.approx(120.0))
    assert p.core_ms_per_simulation < 120.0  # the tiny robot's earlier attempts
    # what is left: a third of dc seed 1, and all of control seeds 0 (unreadable) and 2
    costs = {c: study.cell_cost(tiny, c) for c in tiny.cells()}
    assert p.left == pytest.approx(
        costs[Cell("dc", 2, 1)] / 3 + costs[Cell("control", 2, 0)] + costs[Cell("control", 2, 2)]
    )

    assert study_cli.main(["status", str(work)]) == 0
    out = capsys.readouterr().out
    assert f"{work}: E 2, P=4, G=6, steps=" in out and "working on it" not in out
    population = runio.read_population(work / "runs" / "dc-E2-seed1")
    distinct = len({g.tobytes() for g in population})
    assert (
        f"dc       3 runs: 2 finished, 1 partial (E2 seed 1, generation 2 of 3: worst {worst:.4f}, best {best:.4f}, "
        f"{distinct} distinct genome{'' if distinct == 1 else 's'} of 4), 0 not started" in out
    )
    assert "control  3 runs: 1 finished, 0 partial, 1 not started, 1 unreadable" in out
    assert f"{p.simulations:,} simulations at {p.core_ms_per_simulation:.1f} ms each" in out
    left = p.left * 120.0 / 3.6e6
    cores = default_threads()
    assert (
        f"about {left:.2f} core-hours at 120.0 ms each, the rate of the latest 25,000 simulations "
        f"({left / cores:.1f} h on this machine's {cores} cores)" in out
    )
    assert {p: p.stat().st_mtime_ns for p in work.rglob("*")} == before  # read, not written
    lock = study.lock.StudyLock(work)
    try:
        study_cli.main(["status", str(work)])
        assert "; a `study run` is working on it" in capsys.readouterr().out
    finally:
        lock.release()


def test_the_log_holds_the_distinct_genomes_of_every_checkpoint(tiny_study):
    s, d = tiny_study
    records = study.read_log(d)
    for cell in s.cells():
        history = study.checkpoint_history(records, cell.name)
        last = len(runio.read_table(study.run_dir(d, cell))) - 1
        # checkpoints every 10 generations (the default) and the last one
        assert [g for g, _ in history] == [0, last]
        population = runio.read_population(study.run_dir(d, cell))
        assert history[-1][1] == evolution.distinct_genomes(population)
        assert all(1 <= n <= s.population for _, n in history)
    # an interrupted attempt and its resume that both saved a generation list it once
    merged = study.checkpoint_history(
        [{"run": "x", "checkpoints": [[0, 4], [2, 3]]}, {"run": "x", "checkpoints": [[2, 3], [4, 1]]}, {"run": "y"}],
        "x",
    )
    assert merged == [(0, 4), (2, 3), (4, 1)]
