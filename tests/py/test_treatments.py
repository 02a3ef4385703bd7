"""devcomp.treatments: what a registered treatment's layout gives (sheets, simulations, budget, cost
model, compression), the checks on a layout, and every built-in treatment through a short run at
E = 1, 2 and 4: its files, a resume and a replay.
"""

import numpy as np
import pytest

import devcomp
from devcomp import evolution, replay, runio, treatments
from devcomp.study import Variant
from devcomp.study.model import expected_share

#: E of the runs of the matrix: one, two and the most environments
RUN_ENVS = (1, 2, 4)


# ---------------------------------------------------------------- layouts and what is derived from them


def test_every_treatment_is_a_valid_layout_at_every_e(treatment, envs):
    t = devcomp.make_treatment(treatment, envs)
    assert t.env_names == tuple(e.name for e in devcomp.ENVIRONMENTS[:envs]) and t.spec is treatments.spec(treatment)
    assert sorted(t.simulations["env"][t.static_simulation].tolist()) == list(range(envs))
    assert t.developmental == (t.developing_simulation >= 0).all() == (treatment not in ("control", "random"))
    assert t.genome_shape == (t.sheets, 5, 8) and t.uses.any(axis=1).all()  # every sheet is read
    assert t.timed == (t.spec.sim.get("schedule") == "timed")


def test_every_treatment_spends_the_control_budget(treatment, envs):
    # G x P x E nominal simulations for a control-equivalent budget G: k per environment, G // k generations
    t = devcomp.make_treatment(treatment, envs)
    assert t.generations(120) * len(t.simulations) == 120 * envs


@pytest.mark.parametrize(
    "name, envs, share",
    [
        ("dc", 2, 0.5),  # (4 + 1 + 1) / (3 x 4): W0 is read by all, each We by one
        ("dc", 4, 0.3),
        ("control", 3, 1.0),
        ("reverse-dc", 2, 0.5),
        ("random", 2, 1.0),  # no heredity: every child is a fresh draw
        ("dc-base-mutation", 2, 1.0),  # every mutation lands on W0
    ],
)
def test_the_cost_model_is_derived_from_which_sheets_each_simulation_reads(name, envs, share):
    assert Variant(name).spec.name == name
    assert expected_share(Variant(name), envs, "quadruped") == pytest.approx(share)


def test_compression_of_a_stack_is_each_genomes_compression():
    t = treatments.make_treatment("dc", 3)
    stack = evolution.initial_genomes(np.random.default_rng(2), 12, t.sheets).reshape(3, 4, t.sheets, 5, 8)
    by_one = [[t.compression(g) for g in row] for row in stack]
    assert isinstance(by_one[0][0], float) and np.array_equal(t.compression(stack), by_one)
    assert np.isnan(treatments.make_treatment("control", 2).compression(stack[0])).all()


def test_a_bad_layout_is_refused_naming_the_treatment_and_e():
    def no_static(env_names):
        return ("A", "B"), [(0, 1, e, True) for e in range(len(env_names))]

    treatments.register(treatments.TreatmentSpec("broken", no_static, "x", "#000000"))
    try:
        with pytest.raises(ValueError, match="treatment 'broken' at E=2: every environment needs exactly one static"):
            devcomp.make_treatment("broken", 2)
    finally:
        treatments.unregister("broken")
    assert "broken" not in treatments.names()


# ---------------------------------------------------------------- every treatment through a short run


@pytest.mark.parametrize("envs", RUN_ENVS, ids=lambda e: f"E{e}")
def test_a_run_writes_its_files_and_they_say_what_ran(treatment, envs, tiny_run):
    run = tiny_run(treatment, envs)
    t = devcomp.make_treatment(treatment, envs)
    assert sorted(p.name for p in run.iterdir()) == sorted((*runio.RESULT_FILES, runio.LOCK, runio.PROVENANCE))
    config = runio.read_config(run)
    assert (config.treatment, config.population, config.budget) == (t, 4, 4)
    assert config.sim == t.configure(devcomp.SimConfig(steps=10))  # with the treatment's own schedule
    generations = t.generations(4)
    table = runio.read_table(run)
    assert table["generation"].tolist() == list(range(generations))
    assert table["evaluations"][-1] == generations * 4 * len(t.simulations)
    assert np.isnan(table["compression"]).all() != t.developmental
    champion = runio.read_champion(run)
    assert champion.genome.shape == t.genome_shape and champion.score == table["score"].max()
    assert runio.read_champions(run).shape == (generations, *t.genome_shape)


@pytest.mark.parametrize("envs", RUN_ENVS, ids=lambda e: f"E{e}")
def test_a_run_stopped_and_resumed_ends_with_the_same_files(treatment, envs, tiny_run, tree):
    assert tree(tiny_run(treatment, envs, resumed=True)) == tree(tiny_run(treatment, envs))


@pytest.mark.parametrize("envs", RUN_ENVS, ids=lambda e: f"E{e}")
def test_a_runs_champion_replays_to_its_recorded_fitness(treatment, envs, tiny_run):
    replayed = replay.replay_champion(replay.run_champion(tiny_run(treatment, envs)))  # raises on a mismatch
    t = devcomp.make_treatment(treatment, envs)
    assert len(replayed) == len(t.simulations) and sorted({r.env for r in replayed}) == list(range(envs))
