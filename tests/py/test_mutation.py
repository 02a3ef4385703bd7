"""devcomp.mutation: what each operator does to a genome, what mutation alone does to compression, and
every built-in operator through short runs of control and DC (the same files on any thread count, a
resume, a replay).
"""

import json

import numpy as np
import pytest

from devcomp import analysis, evolution, mutation, replay, runio


def test_every_operator_changes_at_most_one_weight_within_bounds(mutation_operator):
    op = mutation.get(mutation_operator)
    parents = evolution.initial_genomes(np.random.default_rng(0), 40, 3)
    m = op.mutate(parents, op.initial_traits(40), np.random.default_rng(1), 60)
    differs = (m.children != parents[m.parent]).reshape(60, 3, -1).sum(axis=2)
    assert differs.sum(axis=1).max() <= 1 and np.array_equal(differs > 0, m.changed)
    assert np.all(np.abs(m.children) <= 1) and set(m.traits) == set(op.initial_traits(1))
    # a child that changed, changed on the sheet the operator says, where its probabilities allow
    changed = m.changed.any(axis=1)
    assert m.changed[np.arange(60), m.sheet][changed].all()
    assert op.sheet_probabilities(3).sum() == pytest.approx(1.0) and op.sheet_probabilities(3)[m.sheet].all()


def test_adaptive_mutation_moves_zero_weights_and_self_adapts_its_step():
    op = mutation.get("adaptive")
    parents = np.zeros((3000, 2, 5, 8))
    traits = op.initial_traits(3000)
    m = op.mutate(parents, traits, np.random.default_rng(0), 3000)
    assert m.changed.any(axis=1).mean() > 0.99  # the published operator could never move these
    assert np.all(np.abs(m.children) <= 1) and m.changed.sum(axis=1).max() == 1
    sigma = m.traits["sigma"]
    assert 0.3 < np.median(sigma) < 0.7 and sigma.std() > 0
    published = mutation.get("published").mutate(parents, {}, np.random.default_rng(0), 3000)
    assert not published.changed.any()


def test_adaptive_mutation_is_the_documented_step_with_sigma_kept_in_its_bounds():
    """sigma' = sigma exp(tau N(0, 1)), tau = 1/sqrt(weights), clipped to [0.01, 1]; then
    w' = clip(w + sigma' N(0, 1), -1, 1), drawn after the parent, sheet, row and column (the seed
    contract), computed here by hand from the same generator. Parents at the bounds' edges make
    about half the new sigmas fall outside [0.01, 1] before clipping."""
    op, n = mutation.get("adaptive"), 400
    parents = evolution.initial_genomes(np.random.default_rng(2), n, 2)
    traits = {"sigma": np.where(np.arange(n) % 2 == 0, 0.01, 1.0)}
    m = op.mutate(parents, traits, np.random.default_rng(5), n)
    r = np.random.default_rng(5)
    parent, sheet = r.integers(n, size=n), r.integers(2, size=n)
    row, col = r.integers(5, size=n), r.integers(8, size=n)
    tau = 1.0 / np.sqrt(2 * 5 * 8)
    sigma = np.clip(traits["sigma"][parent] * np.exp(tau * r.standard_normal(n)), 0.01, 1.0)
    new = np.clip(parents[parent, sheet, row, col] + sigma * r.standard_normal(n), -1.0, 1.0)
    np.testing.assert_array_equal(m.parent, parent)
    np.testing.assert_array_equal(m.traits["sigma"], sigma)
    np.testing.assert_array_equal(m.children[np.arange(n), sheet, row, col], new)
    # the clipping was exercised on both bounds
    assert (sigma == 0.01).sum() > n / 8 and (sigma == 1.0).sum() > n / 8


def test_a_given_parent_makes_each_child_its_own_parents_copy_with_one_change():
    parents = evolution.initial_genomes(np.random.default_rng(0), 50, 3)
    m = mutation.get("published").mutate(parents, {}, np.random.default_rng(1), 50, parent=np.arange(50))
    assert np.array_equal(m.parent, np.arange(50))
    differs = (m.children != parents).reshape(50, -1).sum(axis=1)
    assert differs.max() == 1 and differs.sum() == m.changed.sum() > 40


def test_an_unknown_operator_is_refused_naming_the_choices(short_sim):
    with pytest.raises(ValueError, match="mutation must be one of published, base-only, adaptive, got 'gaussian'"):
        evolution.run("dc", 1, 0, 4, 4, config=short_sim, mutation="gaussian")


# ---------------------------------------------------------------- what mutation alone does to compression


def test_neutral_compression_is_the_operators_drift_with_no_selection():
    curve = analysis.neutral_compression("dc", 2, 750, lineages=3000)
    # the same process written out by hand: a weight times 1 + N(0, 1), clipped, on one random weight
    rng = np.random.default_rng(7)
    g = np.clip(rng.standard_normal((3000, 3, 40)), -1, 1)
    for _ in range(300):
        k, s, j = np.arange(3000), rng.integers(0, 3, 3000), rng.integers(0, 40, 3000)
        g[k, s, j] = np.clip(g[k, s, j] * (1 + rng.standard_normal(3000)), -1, 1)
    by_hand = np.linalg.norm(g[:, :1] - g[:, 1:], axis=2).mean()
    assert abs(curve[300] - by_hand) < 0.05  # two Monte-Carlo estimates (sd of each about 0.01)
    assert curve[0] > 6.2 and curve[300] < curve[0] - 0.8  # weights shrink toward 0: distances fall
    # W0 alone drifts, the targets keep their initial values: faster at first (every mutation lands
    # on W0), then it levels off, far above the whole tensor's fall
    base_only = analysis.neutral_compression("dc-base-mutation", 2, 750, lineages=3000)
    assert base_only[75] < curve[75] - 0.05 and curve[750] < base_only[750] - 0.3
    # an operator whose step does not scale with |w| leaves it where it starts
    adaptive = analysis.neutral_compression("dc", 2, 300, mutation="adaptive", lineages=3000)
    assert abs(adaptive[300] - adaptive[0]) < 0.15
    assert np.array_equal(curve, analysis.neutral_compression("dc", 2, 750, lineages=3000, seed=0))
    with pytest.raises(ValueError):
        curve[0] = 1.0  # cached: read-only


# ---------------------------------------------------------------- every operator through short runs


@pytest.mark.parametrize("treatment", ["control", "dc"])
def test_a_run_is_the_same_on_one_and_two_threads_and_records_its_operator(
    mutation_operator, treatment, tiny_run, tree
):
    run = tiny_run(treatment, 2, mutation=mutation_operator)
    assert tree(tiny_run(treatment, 2, mutation=mutation_operator, threads=2)) == tree(run)
    config = json.loads((run / runio.CONFIG).read_text())
    # the published operator is left out of a run's files, so runs made before the plug-ins read unchanged
    assert config.get("mutation") == (None if mutation_operator == mutation.DEFAULT else mutation_operator)
    assert runio.read_config(run).mutation == mutation_operator


@pytest.mark.parametrize("treatment", ["control", "dc"])
def test_a_run_stopped_and_resumed_ends_with_the_same_files(mutation_operator, treatment, tiny_run, tree):
    resumed = tiny_run(treatment, 2, mutation=mutation_operator, resumed=True)
    assert tree(resumed) == tree(tiny_run(treatment, 2, mutation=mutation_operator))


@pytest.mark.parametrize("treatment", ["control", "dc"])
def test_a_runs_champion_replays_to_its_recorded_fitness(mutation_operator, treatment, tiny_run):
    replay.replay_champion(replay.run_champion(tiny_run(treatment, 2, mutation=mutation_operator)))
