"""devcomp.selection: each method on hand-made pools, and every built-in method through short runs of
control and DC (the same files on any thread count, a resume, a replay), in a run's identity and in a
study's grid.
"""

import json

import numpy as np
import pytest

import devcomp
from devcomp import analysis, evolution, replay, runio, selection
from devcomp.selection import Pool
from devcomp.study import Study, run_study


def pool(scores_by_env, origin=None, generation=10):
    env = np.array(scores_by_env, dtype=float)
    origin = np.zeros(len(env), dtype=np.int64) if origin is None else np.array(origin)
    return Pool(env.mean(axis=1), env, origin, generation)


# ---------------------------------------------------------------- on hand-made pools


def test_worst_env_keeps_the_balanced_individual_that_truncation_drops():
    p = pool([[0.30, 0.02], [0.14, 0.14], [0.15, 0.12]])  # means 0.16, 0.14, 0.135
    assert sorted(selection.get("truncation").select(p, 2, None)) == [0, 1]
    assert sorted(selection.get("worst-env").select(p, 2, None)) == [1, 2]
    assert selection.get("worst-env").champion(p) == 1 and selection.get("truncation").champion(p) == 0


def test_lexicase_keeps_a_specialist_that_truncation_drops():
    # the specialist (index 0) is best in environment 0 by far, and last by mean score
    p = pool([[0.60, 0.00], [0.50, 0.50], [0.49, 0.49], [0.48, 0.48]])
    assert 0 not in selection.get("truncation").select(p, 2, None)
    lexicase = selection.get("lexicase")
    kept = [0 in lexicase.select(p, 2, np.random.default_rng(seed)) for seed in range(400)]
    # an event starting with environment 0 picks it (1/2), or the second event does (1/4)
    assert 0.65 < np.mean(kept) < 0.85
    survivors = lexicase.select(p, 4, np.random.default_rng(0))
    assert sorted(survivors) == [0, 1, 2, 3]  # selecting everyone keeps everyone, once
    np.testing.assert_array_equal(
        lexicase.select(p, 2, np.random.default_rng(7)), lexicase.select(p, 2, np.random.default_rng(7))
    )


def test_lexicase_keeps_candidates_within_epsilon_including_ties_at_epsilon_zero():
    # a population of clones (common late in a run): every epsilon is 0 and every candidate ties
    # with the best, so each event chooses among all that are left, at random
    lexicase = selection.get("lexicase")
    clones = pool([[0.4, 0.2]] * 5)
    picks = [tuple(lexicase.select(clones, 3, np.random.default_rng(seed))) for seed in range(50)]
    assert all(len(set(p)) == 3 for p in picks) and len({p[0] for p in picks}) == 5
    # the epsilons (median absolute deviations, exact in binary) are 0.25 and 0.5: a candidate
    # exactly epsilon below the best stays, so 0 (0.75 against 1.0 in environment 0) and 1 (0.5
    # against 1.0 in environment 1) can each be chosen first
    p = pool([[0.75, 0.0], [0.5, 0.5], [0.25, 1.0], [0.25, 1.0], [1.0, 0.0]])
    firsts = {int(lexicase.select(p, 1, np.random.default_rng(seed))[0]) for seed in range(100)}
    assert firsts == {0, 1, 2, 3, 4}


def test_afpo_keeps_a_young_individual_only_while_it_is_non_dominated():
    afpo = selection.get("afpo")
    # A old and best, B young and worse, C as old as A and worse: C is dominated by A, B by nobody
    p = pool([[0.5, 0.5], [0.3, 0.3], [0.4, 0.4]], origin=[5, 10, 5])
    assert sorted(afpo.select(p, 2, None)) == [0, 1]
    assert sorted(selection.get("truncation").select(p, 2, None)) == [0, 2]
    # D, as young as B and better, dominates B: now B goes and the older C stays in the second layer
    p = pool([[0.5, 0.5], [0.3, 0.3], [0.4, 0.4], [0.35, 0.35]], origin=[5, 10, 5, 10])
    assert sorted(afpo.select(p, 3, None)) == [0, 2, 3]
    assert afpo.newcomers == 1 and afpo.champion(p) == 0


def test_every_method_returns_mu_distinct_survivors_and_a_champion_among_them(selection_method):
    rng = np.random.default_rng(5)
    p = pool(rng.uniform(0, 0.3, (12, 3)), origin=rng.integers(0, 10, 12))
    method = selection.get(selection_method)
    survivors = method.select(p, 6, np.random.default_rng(0))
    assert len(set(survivors.tolist())) == 6 and survivors.min() >= 0 and survivors.max() < 12
    assert 0 <= method.champion(p) < 12


def test_afpo_runs_add_one_newcomer_per_generation_and_carry_lineage_age(short_sim):
    evo = evolution.Evolution(devcomp.make_treatment("control", 1), 6, seed=2, config=short_sim, selection="afpo")
    for _ in range(5):
        evo.step()
    s = evo.state
    assert set(s.traits) == {"origin"} and s.traits["origin"].min() >= 0 and s.traits["origin"].max() <= 4
    assert s.evaluations == 5 * 6 * 1  # P nominal evaluations per generation, newcomer included


# ---------------------------------------------------------------- every method through short runs


@pytest.mark.parametrize("treatment", ["control", "dc"])
def test_a_run_is_the_same_on_one_and_two_threads_and_records_its_method(selection_method, treatment, tiny_run, tree):
    run = tiny_run(treatment, 2, selection=selection_method)
    assert tree(tiny_run(treatment, 2, selection=selection_method, threads=2)) == tree(run)
    config = json.loads((run / runio.CONFIG).read_text())
    # the published method is left out of a run's files, so runs made before the plug-ins read unchanged
    assert config.get("selection") == (None if selection_method == selection.DEFAULT else selection_method)
    assert runio.read_config(run).selection == selection_method
    # the champion is the best by the method's own objective, wherever selection left it
    assert runio.read_champion(run).score == runio.read_table(run)["score"][-1]


@pytest.mark.parametrize("treatment", ["control", "dc"])
def test_a_run_stopped_and_resumed_ends_with_the_same_files(selection_method, treatment, tiny_run, tree):
    resumed = tiny_run(treatment, 2, selection=selection_method, resumed=True)
    assert tree(resumed) == tree(tiny_run(treatment, 2, selection=selection_method))


@pytest.mark.parametrize("treatment", ["control", "dc"])
def test_a_runs_champion_replays_to_its_recorded_fitness(selection_method, treatment, tiny_run):
    replay.replay_champion(replay.run_champion(tiny_run(treatment, 2, selection=selection_method)))


def test_a_selection_and_a_mutation_together_are_thread_count_free(tiny_run, tree):
    one = tiny_run("dc", 2, selection="lexicase", mutation="adaptive")
    assert tree(tiny_run("dc", 2, selection="lexicase", mutation="adaptive", threads=2)) == tree(one)


# ---------------------------------------------------------------- a run's identity, a study's grid


def test_resume_refuses_another_selection_or_mutation_naming_both(tmp_path, short_sim):
    out = tmp_path / "run"
    evolution.run("control", 1, 0, 4, 10, config=short_sim, out=out, selection="lexicase", stop_after=3)
    with pytest.raises(runio.RunDirError, match="uses selection 'lexicase', not 'truncation'"):
        evolution.resume(out, selection="truncation")
    with pytest.raises(runio.RunDirError, match="uses mutation 'published', not 'adaptive'"):
        evolution.resume(out, mutation="adaptive")
    # a config.json edited by hand meets the checkpoint's identity
    config = json.loads((out / runio.CONFIG).read_text())
    config["selection"] = "afpo"
    (out / runio.CONFIG).write_text(json.dumps(config))
    with pytest.raises(runio.RunDirError, match="selection: 'lexicase' in the checkpoint, 'afpo' in this run"):
        evolution.resume(out)
    from devcomp.cli.experiment import main

    config["selection"] = "lexicase"
    (out / runio.CONFIG).write_text(json.dumps(config))
    assert main(["--resume", str(out), "--selection", "worst-env", "--quiet"]) == 2
    assert evolution.resume(out).complete


def test_a_study_grid_of_selections_gives_each_combination_its_own_row(tmp_path, short_sim):
    selections = ("truncation", "lexicase")
    s = Study(("dc", "control"), (2,), (0, 1), population=4, generations=6, sim=short_sim, selections=selections)
    assert [v.name for v in s.variants()] == ["dc", "dc+lexicase", "control", "control+lexicase"]
    assert not run_study(s, tmp_path, workers=2).failed
    assert (tmp_path / "runs" / "control+lexicase-E2-seed1" / runio.CHAMPION).is_file()
    results = analysis.collect(tmp_path)
    assert [g.runs for g in results.groups.values()] == [2, 2, 2, 2]
    table = analysis.fitness_table(results, np.random.default_rng(0), 200)
    assert [r[1] for r in table.rows] == ["dc", "dc+lexicase", "control", "control+lexicase"]
    assert len(set(results.colours.values())) == 4
