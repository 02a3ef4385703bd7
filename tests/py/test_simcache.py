"""The study's simulation cache: a hit is the simulation's own bits, every input is in the key,
damage is dropped, a wrong record is caught, and a run's files do not depend on it."""

import json

import numpy as np
import pytest

import devcomp
from devcomp import report, tasks
from devcomp.cli import study as study_cli
from devcomp.study import Study, run_study, simcache
from devcomp.study.simcache import CacheMismatch, SimCache
from devcomp.treatments import make_treatment

SHORT = devcomp.SimConfig(steps=20)
QUADRUPED = tasks.get("quadruped")


class Counting:
    """The quadruped's batch evaluator, counting the simulations it is asked for."""

    def __init__(self):
        self.asked = 0

    def __call__(self, bases, targets, env, config, threads=None, **extra):
        self.asked += len(bases)
        return devcomp.sim.evaluate_batch(bases, targets, env, config=config, threads=1, **extra)


def batch(n=6, seed=0):
    rng = np.random.default_rng(seed)
    w = np.clip(rng.standard_normal((n, 5, 8)), -1, 1)
    return w, w.copy(), np.arange(n, dtype=np.int32) % 4


def test_a_second_run_of_the_seed_gets_the_same_bits_without_simulating(tmp_path):
    bases, targets, env = batch()
    first, inner = SimCache(tmp_path, "random-E4-seed0", QUADRUPED, 4), Counting()
    want = first.evaluate(inner, bases, targets, env, SHORT)
    assert inner.asked == 6 and first.hits == 0
    second, again = SimCache(tmp_path, "random-E3-seed0", QUADRUPED, 3, verify_every=10**9), Counting()
    got = second.evaluate(again, bases, targets, env, SHORT)
    assert again.asked == 0 and second.hits == 6
    assert got.fitness.tobytes() == want.fitness.tobytes() and (got.faults == want.faults).all()
    # verifying every hit simulates each again, and they agree
    checking, every = SimCache(tmp_path, "random-E2-seed0", QUADRUPED, 2, verify_every=1), Counting()
    assert checking.evaluate(every, bases, targets, env, SHORT).fitness.tobytes() == want.fitness.tobytes()
    assert every.asked == 6 and checking.hits == 0  # a verified hit was run: not counted as answered


def test_every_input_is_in_the_key(tmp_path):
    bases, targets, env = batch(4)
    SimCache(tmp_path, "a", QUADRUPED, 4).evaluate(Counting(), bases, targets, env, SHORT)
    changed_target = targets.copy()
    changed_target[:, 0, 0] = np.nextafter(changed_target[:, 0, 0], 2)  # one ulp
    for what in (
        dict(bases=bases, targets=targets, env=(env + 1) % 4, config=SHORT),
        dict(bases=bases, targets=changed_target, env=env, config=SHORT),
        dict(bases=-bases, targets=targets, env=env, config=SHORT),
        dict(bases=bases, targets=targets, env=env, config=devcomp.SimConfig(steps=21)),
        dict(bases=bases, targets=targets, env=env, config=devcomp.SimConfig(steps=20, touch="signed")),
    ):
        inner = Counting()
        SimCache(tmp_path, "b", QUADRUPED, 4).evaluate(inner, **what)
        assert inner.asked == 4, what
    # a task whose world depends on E shares nothing across E (MuJoCo's cue does)
    other = type("PerE", (tasks.Task,), {"name": "quadruped"})()
    assert other.world_key(3) != other.world_key(4) and QUADRUPED.world_key(3) == QUADRUPED.world_key(4)
    inner = Counting()
    SimCache(tmp_path, "c", other, 3).evaluate(inner, bases, targets, env, SHORT)
    assert inner.asked == 4


def test_the_quadruped_does_not_depend_on_E():
    """Why its world key is constant: environment e at E = 3 is environment e at E = 4."""
    bases, targets, env = batch(6)
    env = env % 3
    three = make_treatment("random", 3).evaluate_batch(bases, targets, env, SHORT, threads=1)
    four = make_treatment("random", 4).evaluate_batch(bases, targets, env, SHORT, threads=1)
    assert three.fitness.tobytes() == four.fitness.tobytes()


def test_damaged_and_torn_records_are_dropped_and_a_wrong_one_is_caught(tmp_path):
    bases, targets, env = batch(3)
    SimCache(tmp_path, "a", QUADRUPED, 4).evaluate(Counting(), bases, targets, env, SHORT)
    path = tmp_path / "a.bin"
    data = bytearray(path.read_bytes())
    assert len(data) == 3 * simcache.RECORD.itemsize
    data[16] ^= 0xFF  # the first record's fitness
    path.write_bytes(bytes(data) + b"\x01\x02\x03")  # and a torn record at the end
    cache, inner = SimCache(tmp_path, "b", QUADRUPED, 4, verify_every=10**9), Counting()
    cache.evaluate(inner, bases, targets, env, SHORT)
    assert cache.dropped == 1 and inner.asked == 1 and cache.hits == 2
    # a record whose check holds but whose fitness is wrong: a verified hit catches it
    records = np.frombuffer(path.read_bytes()[: 3 * simcache.RECORD.itemsize], dtype=simcache.RECORD).copy()
    key, fault = bytes(records[1]["key"]), records[1]["fault"]
    wrong = np.float64(records[1]["fitness"] + 1.0)
    records[1]["fitness"], records[1]["check"] = wrong, simcache._check(key, wrong, fault)
    path.write_bytes(records.tobytes())
    (tmp_path / "b.bin").unlink()
    with pytest.raises(CacheMismatch, match="delete"):
        SimCache(tmp_path, "c", QUADRUPED, 4, verify_every=1).evaluate(Counting(), bases, targets, env, SHORT)


def test_a_run_resumed_after_a_torn_write_appends_in_step(tmp_path):
    """A run killed in the middle of a write resumes by cutting its file back to whole records, so
    what it appends afterwards is read, not dropped as out of step."""
    bases, targets, env = batch(4)
    SimCache(tmp_path, "a", QUADRUPED, 4).evaluate(Counting(), bases[:2], targets[:2], env[:2], SHORT)
    path = tmp_path / "a.bin"
    path.write_bytes(path.read_bytes() + b"\x01\x02\x03")  # killed mid-write
    SimCache(tmp_path, "a", QUADRUPED, 4).evaluate(Counting(), bases, targets, env, SHORT)  # resumed
    assert path.stat().st_size == 4 * simcache.RECORD.itemsize
    other, inner = SimCache(tmp_path, "b", QUADRUPED, 4, verify_every=10**9), Counting()
    other.evaluate(inner, bases, targets, env, SHORT)
    assert inner.asked == 0 and other.hits == 4 and other.dropped == 0


def test_random_search_at_two_E_shares_simulations_and_its_files_do_not_change(tmp_path, tree, capsys):
    grid = Study(("random",), (1, 2), (0,), population=4, generations=3, sim=SHORT)
    assert not run_study(grid, tmp_path / "shared", workers=1).failed
    alone = Study(("random",), (1,), (0,), population=4, generations=3, sim=SHORT)  # one E: no cache
    assert not run_study(alone, tmp_path / "alone", workers=1).failed
    assert not (tmp_path / "alone" / simcache.FOLDER).exists()
    run = "runs/random-E1-seed0"
    assert tree(tmp_path / "shared" / run) == tree(tmp_path / "alone" / run)
    log = {r["run"]: r for r in map(json.loads, (tmp_path / "shared" / "log.jsonl").read_text().splitlines())}
    # E = 2 runs first (the longer run), so every simulation of E = 1 was one of its own
    first, second = log["random-E2-seed0"], log["random-E1-seed0"]
    assert first["cached"] == 0 and second["simulations"] == 4 * 3
    assert second["cached"] >= second["simulations"] - 1  # one in VERIFY_EVERY is simulated again
    assert (tmp_path / "shared" / simcache.FOLDER / "seed0" / "random-E2-seed0.bin").stat().st_size == (
        4 * 3 * 2 * simcache.RECORD.itemsize
    )
    # the status counts the simulations run, not those the cache answered
    progress = devcomp.study.status.read_progress(tmp_path / "shared")
    assert progress.simulations == first["simulations"] + second["simulations"] - second["cached"]
    assert progress.cached == second["cached"]
    assert study_cli.main(["status", str(tmp_path / "shared")]) == 0
    assert f"; {second['cached']:,} more answered by the simulation cache" in capsys.readouterr().out


def test_a_covered_run_waits_for_the_run_covering_it(tmp_path):
    """With a slot free for each, random search at E = 1 would start beside E = 2's run, run ahead
    of it and simulate nearly everything again: it starts once that run has finished."""
    grid = Study(("random",), (1, 2), (0,), population=4, generations=3, sim=SHORT)
    assert not run_study(grid, tmp_path, workers=2).failed
    log = [json.loads(line) for line in (tmp_path / "log.jsonl").read_text().splitlines()]
    assert [r["run"] for r in log] == ["random-E2-seed0", "random-E1-seed0"]
    covered = log[1]
    assert covered["simulations"] == 4 * 3 and covered["cached"] >= covered["simulations"] - 1


def test_the_eta_and_run_order_count_a_covered_run_as_nearly_free():
    from devcomp.study import model

    both = Study(("random", "control"), (3, 4), (0, 1), population=200, generations=150)
    cell = {(c.treatment, c.envs, c.seed): c for c in both.cells()}
    covered, top = cell[("random", 3, 0)], cell[("random", 4, 0)]
    assert model.covered(both, covered) and not model.covered(both, top)
    assert not model.keeps_cache(both, cell[("control", 3, 0)])  # heredity: no cache
    alone = Study(("random",), (3,), (0,), population=200, generations=150)
    nominal = model.cell_cost(alone, alone.cells()[0])
    assert nominal == 200 * 3 * 150  # random search simulates everything
    assert model.cell_cost(both, covered) == nominal / simcache.VERIFY_EVERY
    assert model.cell_cost(both, top) == 200 * 4 * 150
    # so random search at E = 3 starts last in its seed, after the run whose simulations it takes
    new = {c: model.RunStatus("new", 0, 150) for c in both.cells()}
    order = [(c.treatment, c.envs) for c in model.run_order(both, new) if c.seed == 0]
    assert order[-1] == ("random", 3) and order.index(("random", 4)) < order.index(("random", 3))
    # a task whose world changes with E shares nothing: the run costs what it simulates
    ant = Study(("random",), (3, 4), (0,), population=4, generations=2, task="ant-dir")
    three = next(c for c in ant.cells() if c.envs == 3)
    assert model.keeps_cache(ant, three) and not model.covered(ant, three)


def test_the_paper_estimate_leaves_out_what_the_cache_answers(tmp_path):
    from devcomp.analysis import cost_table
    from synthetic_study import synthetic

    table, summary = cost_table(synthetic(tmp_path))
    assert summary["paper_covered"]
    paper = {
        (row[1], row[2]): row[-1] for row in table.rows if row[0] == "paper preset (estimate)"
    }  # (E, treatment) -> core-hours
    # random search at E = 2 and 3 takes its simulations from E = 4's runs; the other treatments do not
    for e in (2, 3):
        assert paper[(e, "random")] == pytest.approx(paper[(4, "random")] * e / 4 / simcache.VERIFY_EVERY)
        assert paper[(e, "control")] > 100 * paper[(e, "random")]
    # and the report says so
    text = (report.write_report(synthetic(tmp_path), tmp_path / "report", resamples=200) / "report.md").read_text()
    assert "random search below the preset's largest E simulates only the hits it checks" in text
