"""The genetic algorithm, treatments, reuse, seeds and checkpoints, on a cheap fake evaluator.

The fake stands in for devcomp.evaluate_batch: a deterministic function of each
simulation's weights and environment, so selection and reuse behave as with the
real simulator, in microseconds.
"""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

from devcomp import evolution, mutation, runio, selection
from devcomp.evolution import make_rng, resume, run
from devcomp.treatments import TREATMENTS, make_treatment

_COEF = np.sin(np.arange(40.0) + 1.0).reshape(5, 8)


def fake_evaluator(bases, targets, envs, config=None, threads=None):
    """Fitness is a hash-like function of (base, target, env); about 1% of simulations fault."""
    x = np.einsum("nio,io->n", bases, _COEF) + 0.7 * np.einsum("nio,io->n", targets, _COEF[::-1]) + 1.3 * envs
    fitness = 0.11 + 0.01 * np.sin(7.3 * x)
    faults = np.sin(31.0 * x) > 0.98
    fitness[faults] = 0.0
    return fitness, faults


class Recorder:
    """A fake evaluator that keeps every call's arguments."""

    def __init__(self):
        self.calls = []

    def __call__(self, bases, targets, envs, config=None, threads=None):
        self.calls.append((bases.copy(), targets.copy(), np.asarray(envs).copy()))
        return fake_evaluator(bases, targets, envs)

    @property
    def issued(self):
        return sum(len(c[2]) for c in self.calls)


def truncation(parent_scores, child_scores, mu):
    """The published selection's survivors among (parents, then children), best first."""
    scores = np.concatenate([parent_scores, child_scores])
    pool = selection.Pool(scores, scores[:, None], np.zeros(len(scores), dtype=np.int64), 0)
    return selection.get(selection.DEFAULT).select(pool, mu, None)


def published_children(parents, rng):
    """The published mutation's children, one per parent (what a generation of the paper's GA draws)."""
    return mutation.get(mutation.DEFAULT).mutate(parents, {}, rng, len(parents))


def fast(**kwargs):
    kwargs.setdefault("evaluator", fake_evaluator)
    return run(**kwargs)


# The spec's table, written out by hand: (base sheet, target sheet, env, developmental) per environment.
def spec_rows(treatment, envs):
    if treatment in ("control", "random"):
        return [(0, 0, e, False) for e in range(envs)]
    if treatment == "dc":
        return [r for e in range(envs) for r in [(0, 1 + e, e, True), (0, 0, e, False)]]
    return [r for e in range(envs) for r in [(e, envs, e, True), (envs, envs, e, False)]]


# the paper's four (the spec's table above) at every E of conftest's envs: 4 x 4 cases


@pytest.mark.parametrize("treatment", TREATMENTS)
def test_treatment_table_is_the_spec(treatment, envs):
    t = make_treatment(treatment, envs)
    assert t.sheets == (1 if treatment in ("control", "random") else envs + 1)
    assert [tuple(r) for r in t.simulations.tolist()] == spec_rows(treatment, envs)
    assert t.heredity == (treatment != "random")


@pytest.mark.parametrize("treatment", TREATMENTS)
def test_generation_zero_issues_exactly_the_spec_simulations(treatment, envs):
    rec = Recorder()
    evo = evolution.Evolution(make_treatment(treatment, envs), 5, seed=3, evaluator=rec)
    evo.step()
    assert len(rec.calls) == 1
    bases, targets, env = rec.calls[0]
    issued = set()
    for b, t, e in zip(bases, targets, env):
        # find which individual and sheets these weights are
        ((k_b, s_b),) = np.argwhere(np.all(evo.state.genomes == b, axis=(2, 3)))
        ((k_t, s_t),) = np.argwhere(np.all(evo.state.genomes == t, axis=(2, 3)))
        assert k_b == k_t
        issued.add((int(k_b), int(s_b), int(s_t), int(e)))
    expected = {(k, b, t, e) for k in range(5) for b, t, e, _ in spec_rows(treatment, envs)}
    assert issued == expected and len(bases) == len(expected)
    np.testing.assert_array_equal(evo.state.scores, evo.state.fitness.mean(axis=1))


@pytest.mark.parametrize("bad", [0, 5, -1, True, 2.0, "2", None])
def test_bad_envs_is_an_error_naming_the_value(bad):
    with pytest.raises(ValueError, match=f"envs must be .*got {bad!r}"):
        make_treatment("dc", bad)


def test_unknown_treatment_is_an_error_naming_it():
    with pytest.raises(ValueError, match="'compression'"):
        make_treatment("compression", 2)
    with pytest.raises(ValueError, match="population must be a positive integer, got 0"):
        fast(treatment="dc", envs=2, population=0, generations=4)
    with pytest.raises(ValueError, match="generations must be at least 2 for reverse-dc"):
        fast(treatment="reverse-dc", envs=2, population=3, generations=1)
    with pytest.raises(ValueError, match="seed must be a non-negative integer, got -1"):
        fast(treatment="dc", envs=2, seed=-1, population=3, generations=4)


def test_the_size_rules_name_the_value_and_the_least_allowed():
    # written once in the engine; the experiment's and the study's checks call the same functions
    with pytest.raises(ValueError, match=r"^generations must be at least 2 for dc \(each of its generations spends 2 "):
        evolution.target_generations(make_treatment("dc", 3), 1)
    assert evolution.target_generations(make_treatment("dc", 3), 3) == 1
    with pytest.raises(ValueError, match=r"^population must be at least 2 for afpo \(it adds 1 newcomer\(s\) .*got 1$"):
        fast(treatment="control", envs=1, population=1, generations=4, selection="afpo")


def test_selection_keeps_the_best_and_ties_keep_the_parent():
    parents = np.array([0.5, 0.3, 0.1])
    children = np.array([0.5, 0.4, 0.1])
    # best three of [p0 .5, p1 .3, p2 .1, c0 .5, c1 .4, c2 .1]: p0 before c0 on the tie
    np.testing.assert_array_equal(truncation(parents, children, 3), [0, 3, 4])
    np.testing.assert_array_equal(truncation(np.array([0.2, 0.2]), np.array([0.2, 0.2]), 2), [0, 1])
    # at the quick preset's P = 30 (past the 16 elements numpy's unstable sorts still order
    # stably), with three score levels: best first, on a tie the lower index (an old parent
    # before any child), so the cut inside the middle level keeps its parents
    r = np.random.default_rng(126)
    parents, children = r.choice([0.1, 0.2, 0.3], 30), r.choice([0.1, 0.2, 0.3], 30)
    both = np.concatenate([parents, children])
    by_hand = sorted(range(60), key=lambda i: (-both[i], i))[:30]
    cut, left = both[by_hand[-1]], np.setdiff1d(np.arange(60), by_hand)
    assert both[left].max() == cut and (left[both[left] == cut] >= 30).any()  # children tied at the cut, left
    np.testing.assert_array_equal(truncation(parents, children, 30), by_hand)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 5), min_size=1, max_size=8), st.lists(st.integers(0, 5), min_size=1, max_size=8))
def test_selection_property(parent_levels, child_levels):
    parents = np.array(parent_levels, dtype=float)
    children = np.array(child_levels, dtype=float)
    mu = len(parents)
    keep = truncation(parents, children, mu)
    both = np.concatenate([parents, children])
    assert len(set(keep.tolist())) == mu
    np.testing.assert_array_equal(np.sort(both[keep])[::-1], np.sort(both)[::-1][:mu])
    # a child is kept only if no unkept parent scores at least as well
    unkept_parents = [i for i in range(mu) if i not in keep]
    for i in keep:
        if i >= mu:
            assert all(both[p] < both[i] for p in unkept_parents)


weights = hnp.arrays(
    np.float64,
    st.tuples(st.integers(1, 4), st.integers(1, 5), st.just(5), st.just(8)),
    elements=st.one_of(st.sampled_from([0.0, 1.0, -1.0, 0.5]), st.floats(-1, 1, allow_nan=False)),
)


@settings(max_examples=200, deadline=None)
@given(weights, st.integers(0, 2**32))
def test_mutation_changes_exactly_one_weight_and_stays_in_range(parents, seed):
    before = parents.copy()
    m = published_children(parents, make_rng(seed))
    np.testing.assert_array_equal(parents, before)  # parents untouched
    assert m.children.shape == parents.shape
    assert np.all(np.abs(m.children) <= 1.0)
    for k, child in enumerate(m.children):
        parent = parents[m.parent[k]]
        differs = np.argwhere(child != parent)
        assert np.flatnonzero(m.changed[k]).tolist() in ([], [m.sheet[k]])
        if m.changed[k].any():
            assert [tuple(d) for d in differs] == [(m.sheet[k], m.row[k], m.col[k])]
        else:
            assert len(differs) == 0
        if parent[m.sheet[k], m.row[k], m.col[k]] == 0.0:
            assert not m.changed[k].any()  # sigma = |w| = 0: a zero weight never moves


def test_mutation_is_clip_normal_with_sigma_abs_w():
    parents = np.full((20000, 1, 5, 8), 0.25)
    m = published_children(parents, make_rng(1))
    new = m.children[np.arange(20000), m.sheet, m.row, m.col]
    assert m.changed.all()
    assert abs(new.mean() - 0.25) < 0.01 and abs(new.std() - 0.25) < 0.01
    assert np.bincount(m.sheet, minlength=1).tolist() == [20000]
    at_one = published_children(np.ones((4000, 3, 5, 8)), make_rng(2))
    assert 0.4 < 1 - at_one.changed.any(axis=1).mean() < 0.6  # half the samples clip back to 1: clones
    assert set(np.unique(at_one.sheet)) == {0, 1, 2}


@pytest.mark.parametrize("name,envs", [("control", 2), ("dc", 2), ("dc", 4), ("reverse-dc", 3)])
def test_children_issue_only_the_simulations_of_their_mutated_sheet(name, envs):
    rec = Recorder()
    t = make_treatment(name, envs)
    evo = evolution.Evolution(t, 12, seed=5, evaluator=rec)
    evo.step()
    clones = 0
    for _ in range(4):
        parents = evo.state.genomes
        # the seed contract: the next draws are this generation's mutations
        rng = make_rng(0)
        rng.bit_generator.state = evo.state.rng_state
        m = published_children(parents, rng)
        evo.step()
        bases, targets, env = rec.calls[-1]
        expected = [
            (m.children[k, b], m.children[k, tg], e)
            for k in range(12)
            if m.changed[k].any()
            for b, tg, e, _ in spec_rows(name, envs)
            if m.sheet[k] in (b, tg)
        ]
        assert len(expected) == len(bases)
        for (b, tg, e), (b2, t2, e2) in zip(expected, zip(bases, targets, env)):
            np.testing.assert_array_equal(b, b2)
            np.testing.assert_array_equal(tg, t2)
            assert e == e2
        clones += int((~m.changed).sum())
    assert clones > 0  # the clone path was exercised


@pytest.mark.parametrize("envs", [1, 2, 3])
def test_budgets_match_between_treatments(envs):
    population, budget = 4, 10
    totals = {}
    for name in TREATMENTS:
        rec = Recorder()
        result = fast(treatment=name, envs=envs, population=population, generations=budget, evaluator=rec, reuse=False)
        rows = budget if name in ("control", "random") else budget // 2
        assert len(result.table) == rows == len(rec.calls)
        assert result.table["generation"].tolist() == list(range(rows))
        totals[name] = (rec.issued, int(result.table["evaluations"][-1]))
    assert set(totals.values()) == {(budget * population * envs,) * 2}


def test_random_search_keeps_no_heredity():
    rec = Recorder()
    evo = evolution.Evolution(make_treatment("random", 1), 10, seed=2, evaluator=rec)
    evo.step()
    for _ in range(5):
        parents = evo.state.genomes[:, 0]
        evo.step()
        for child in rec.calls[-1][0]:
            inside = np.abs(child) < 1  # +/-1 is shared by chance after clipping
            shared = [(np.isclose(child, p) & inside).sum() for p in parents]
            assert max(shared) == 0
    scores = evo.state.table["score"].tolist()
    assert scores == sorted(scores)  # still the best P seen are kept


def test_control_children_are_one_weight_from_a_parent():
    rec = Recorder()
    evo = evolution.Evolution(make_treatment("control", 2), 10, seed=2, evaluator=rec)
    evo.step()
    for _ in range(5):
        parents = evo.state.genomes[:, 0]
        evo.step()
        for child in rec.calls[-1][0]:
            assert min(int((child != p).sum()) for p in parents) == 1


@pytest.mark.parametrize("treatment", TREATMENTS)
def test_reuse_gives_the_same_run_as_simulating_everything(treatment):
    kwargs = dict(treatment=treatment, envs=3, seed=4, population=10, generations=30)
    reused, everything = fast(**kwargs), fast(reuse=False, **kwargs)
    for field in reused.table.dtype.names:
        if field != "simulations":
            np.testing.assert_array_equal(reused.table[field], everything.table[field], err_msg=field)
    np.testing.assert_array_equal(reused.genomes, everything.genomes)
    np.testing.assert_array_equal(reused.champion.fitness, everything.champion.fitness)
    ran, nominal = reused.table["simulations"][-1], reused.table["evaluations"][-1]
    assert everything.table["simulations"][-1] == nominal
    if treatment != "random":
        assert ran < nominal
    if treatment in ("dc", "reverse-dc"):
        assert ran < 0.6 * nominal  # about 3 / (2 (E + 1)) of the nominal, plus generation 0


def test_same_seed_same_run_and_different_seeds_differ():
    a = fast(treatment="dc", envs=2, seed=11, population=8, generations=20)
    b = fast(treatment="dc", envs=2, seed=11, population=8, generations=20)
    c = fast(treatment="dc", envs=2, seed=12, population=8, generations=20)
    np.testing.assert_array_equal(a.genomes, b.genomes)
    assert runio.csv_bytes(a.table) == runio.csv_bytes(b.table)
    assert not np.array_equal(a.genomes, c.genomes)
    assert runio.csv_bytes(a.table) != runio.csv_bytes(c.table)


def test_table_describes_the_generational_champion():
    result = fast(treatment="dc", envs=3, seed=1, population=8, generations=16)
    t, c = result.treatment, result.champion
    last = result.table[-1]
    assert last["score"] == c.score == result.scores[0] == result.scores.max()
    assert [last[f"fitness_{e}"] for e in t.env_names] == c.env_fitness.tolist()
    assert [last[f"dev_fitness_{e}"] for e in t.env_names] == c.dev_fitness.tolist()
    assert last["fitness_min"] == c.env_fitness.min() and last["fitness_max"] == c.env_fitness.max()
    g = c.genome
    assert last["compression"] == pytest.approx(np.mean([np.linalg.norm(g[0] - g[1 + e]) for e in range(3)]))
    assert last["median_score"] == np.median(result.scores)
    assert np.all(np.diff(result.table["score"]) >= 0)  # elitist
    # on equal score the older individual stays, so the champion was born when the score was reached
    assert c.generation == int(np.argmax(result.table["score"] == c.score)) > 0
    assert result.table["evaluations"].tolist() == [48 * (g + 1) for g in range(8)]

    r = fast(treatment="reverse-dc", envs=2, seed=1, population=6, generations=8).champion
    assert r.compression == pytest.approx(np.mean([np.linalg.norm(r.genome[e] - r.genome[2]) for e in range(2)]))
    control = fast(treatment="control", envs=2, seed=1, population=6, generations=8).table
    assert np.isnan(control["compression"]).all() and np.isnan(control["dev_fitness_front"]).all()


def test_faults_are_counted_over_each_generations_evaluations():
    rec = Recorder()
    result = fast(treatment="control", envs=4, seed=0, population=30, generations=20, evaluator=rec, reuse=False)
    per_call = [int(fake_evaluator(*c)[1].sum()) for c in rec.calls]
    assert result.table["faults"].tolist() == per_call
    assert sum(per_call) > 0
    assert result.champion.faults.dtype == bool


def test_no_files_without_out(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fast(treatment="dc", envs=2, population=4, generations=4)
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------- run directories


@pytest.mark.parametrize("name", ["control", "dc", "reverse-dc", "random"])
@pytest.mark.parametrize("stop_at", [1, 4, 7])
def test_stop_and_resume_equals_uninterrupted(tmp_path, name, stop_at, tree):
    kwargs = dict(treatment=name, envs=2, seed=9, population=6, generations=20, checkpoint_every=3)
    fast(out=tmp_path / "whole", **kwargs)
    part = fast(out=tmp_path / "parts", stop_after=stop_at, **kwargs)
    assert not part.complete and len(part.table) == stop_at
    done = resume(tmp_path / "parts", evaluator=fake_evaluator, checkpoint_every=3)
    assert done.complete
    assert tree(tmp_path / "whole") == tree(tmp_path / "parts")


def test_resume_can_extend_a_run(tmp_path, tree):
    kwargs = dict(treatment="dc", envs=2, seed=9, population=6)
    fast(out=tmp_path / "long", generations=20, **kwargs)
    fast(out=tmp_path / "short", generations=10, **kwargs)
    resume(tmp_path / "short", generations=20, evaluator=fake_evaluator)
    assert tree(tmp_path / "long") == tree(tmp_path / "short")
    # in the user's units: control-equivalent generations, as --generations takes them
    with pytest.raises(
        runio.RunDirError,
        match=r"already at 10 of its generations \(20 control-equivalent\), "
        r"past --generations 10 \(5 dc generations\); give at least 20",
    ):
        resume(tmp_path / "short", generations=10, evaluator=fake_evaluator)
    fast(out=tmp_path / "control", treatment="control", envs=2, population=4, generations=6)
    with pytest.raises(runio.RunDirError, match=r"already at 6 generations, past --generations 4; give at least 6"):
        resume(tmp_path / "control", generations=4, evaluator=fake_evaluator)


@pytest.mark.parametrize(
    "bad,message",
    [
        (dict(checkpoint_every=0), "checkpoint_every must be a positive integer, got 0"),
        (dict(stop_after=-1), "stop_after must be a positive integer, got -1"),
        (dict(progress="loud"), "progress must be None, 'bar' or 'log', got 'loud'"),
        (dict(generations=1), "generations must be at least 2 for dc"),
    ],
)
def test_bad_arguments_write_nothing(tmp_path, bad, message):
    kwargs = {**dict(treatment="dc", envs=2, population=4, generations=4, out=tmp_path / "run"), **bad}
    with pytest.raises(ValueError, match=message):
        fast(**kwargs)
    assert not (tmp_path / "run").exists()


def test_a_fresh_run_refuses_a_directory_with_results(tmp_path, tree):
    fast(treatment="dc", envs=2, population=4, generations=4, out=tmp_path)
    before = tree(tmp_path)
    with pytest.raises(runio.RunDirError, match="already holds a run .*resume"):
        fast(treatment="dc", envs=2, population=4, generations=4, out=tmp_path)
    assert tree(tmp_path) == before
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    fast(treatment="dc", envs=2, population=4, generations=4, out=tmp_path / "other")  # not results: fine
