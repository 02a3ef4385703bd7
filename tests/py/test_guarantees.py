"""Guarantees the documentation makes that a byte comparison cannot see, one section each.

The golden and resume tests compare files byte for byte, and a deterministic run gives the same
bytes from any checkpoint, so they cannot notice a guarantee that only decides *how much* is kept
or *which branch* computes a number. Each test here fails when its guarantee is broken (docs/testing.md
lists the planted bug each was seen to catch).
"""

import itertools
import json
from fractions import Fraction

import numpy as np
import pytest

import devcomp
from devcomp import evolution, runio, stats, tasks
from devcomp.study import simcache
from devcomp.study.simcache import SimCache

# ---------------------------------------------------------------- exact Mann-Whitney p with ties


def enumerated_p(x, y) -> Fraction:
    """Two-sided p as a fraction, by listing every split of the pooled values into samples of x's
    and y's sizes: twice the smaller tail of U (ties count 1/2), at most 1."""
    pooled = list(x) + list(y)

    def twice_u(a, b):  # 2 U, an integer
        return sum(2 * (v > w) + (v == w) for v in a for w in b)

    observed = twice_u(x, y)
    values = []
    for chosen in itertools.combinations(range(len(pooled)), len(x)):
        rest = [pooled[i] for i in range(len(pooled)) if i not in chosen]
        values.append(twice_u([pooled[i] for i in chosen], rest))
    upper = Fraction(sum(v >= observed for v in values), len(values))
    lower = Fraction(sum(v <= observed for v in values), len(values))
    return min(Fraction(1), 2 * min(upper, lower))


def test_ties_only_across_the_samples_take_the_exact_conditional_test():
    # no value repeats within either sample; 17 is in both. C(9, 4) = 126 splits, 21 of them with
    # U >= 14.5, 42 with U <= 14.5: p = 2 * 21/126 = 1/3 (scipy's exact method, ignoring the tie,
    # says 0.413)
    x, y = [10, 17, 23, 27], [6, 12, 15, 17, 21]
    assert enumerated_p(x, y) == Fraction(1, 3)
    test = stats.mann_whitney(x, y)
    assert test.method == stats.EXACT_TIES == "exact, conditional on ties"
    assert test.u == 14.5 and test.p == pytest.approx(1 / 3, rel=1e-12)


def test_the_exact_p_equals_the_enumeration_on_random_small_tied_samples():
    r = np.random.default_rng(39)
    across = within = 0
    for _ in range(60):
        n_x, n_y = r.integers(2, 6), r.integers(2, 6)
        if r.random() < 0.5:
            # distinct within each sample, at least one value shared
            x = r.choice(9, n_x, replace=False)
            y = np.concatenate([r.choice(x, 1), r.choice(np.setdiff1d(np.arange(9), x), n_y - 1, replace=False)])
            across += 1
        else:
            x, y = r.integers(0, 4, n_x), r.integers(0, 4, n_y)
            within += 1
        x, y = x.tolist(), y.tolist()
        test = stats.mann_whitney(x, y)
        tied = len(set(x + y)) < len(x + y)
        assert test.method == (stats.EXACT_TIES if tied else stats.EXACT), (x, y)
        assert test.p == pytest.approx(float(enumerated_p(x, y)), rel=1e-12), (x, y)
        assert test.u == sum((v > w) + 0.5 * (v == w) for v in x for w in y)
    assert across > 20 and within > 20


def test_the_permutation_fallback_never_reports_p_zero():
    # 15 against 15, apart: C(30, 15) = 1.6e8 splits, two as extreme as this one, so none of the
    # 10^5 resamples reaches it and p is its floor, twice 1 / (resamples + 1)
    low, high = np.arange(15.0), np.arange(15.0) + 100
    for x, y in ((low, high), (high, low)):  # the lower tail, then the upper
        assert stats.mann_whitney(x, y, method=stats.PERMUTATION).p == 2 / (stats.PERMUTATIONS + 1)


# ---------------------------------------------------------------- Ctrl-C keeps the last completed generation


def interrupted_on(call):
    """The quadruped's evaluator, raising KeyboardInterrupt (Ctrl-C) on its `call`-th call."""
    calls = []

    def evaluate(*args, **kwargs):
        calls.append(1)
        if len(calls) == call:
            raise KeyboardInterrupt
        return devcomp.evaluate_batch(*args, **kwargs)

    return evaluate


def test_an_interrupt_saves_the_last_completed_generation_not_the_last_checkpoint(tmp_path):
    # control makes one evaluator call per generation: call 1 is generation 0, call 8 generation 7.
    # Interrupted there, generations 0-6 are complete; checkpoint_every = 10 wrote only generation 0.
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        evolution.run(
            "control",
            1,
            0,
            4,
            40,
            config=devcomp.SimConfig(steps=20),
            evaluator=interrupted_on(8),
            out=out,
            checkpoint_every=10,
        )
    assert len(runio.read_table(out)) == 7
    assert int(np.load(out / runio.CHECKPOINT)["generation"]) == 6
    assert len(runio.read_champions(out)) == 7
    # the saved generation is the one the run reached: an uninterrupted run's first 7 generations
    whole = evolution.run("control", 1, 0, 4, 7, config=devcomp.SimConfig(steps=20), checkpoint_every=10)
    assert runio.csv_bytes(runio.read_table(out)) == runio.csv_bytes(whole.table)
    np.testing.assert_array_equal(runio.read_population(out), whole.genomes)


# ---------------------------------------------------------------- the simulation cache's key


class Counting:
    def __init__(self):
        self.asked = 0

    def __call__(self, bases, targets, env, config, threads=None, **extra):
        self.asked += len(bases)
        return devcomp.sim.evaluate_batch(bases, targets, env, config=config, threads=1, **extra)


def test_the_cache_key_holds_a_timed_schedules_onsets(tmp_path):
    rng = np.random.default_rng(3)
    bases = np.clip(rng.standard_normal((4, 5, 8)), -1, 1)
    targets = np.clip(rng.standard_normal((4, 5, 8)), -1, 1)
    env = np.arange(4, dtype=np.int32)
    early, late = np.full((4, 5, 8), 0.1), np.full((4, 5, 8), 0.9)
    timed = devcomp.SimConfig(steps=40, schedule="timed")
    quadruped = tasks.get("quadruped")
    first = Counting()
    SimCache(tmp_path, "a", quadruped, 4).evaluate(first, bases, targets, env, timed, timings=early)
    # the same sheets, environments and settings, other onsets: a different simulation
    second = Counting()
    got = SimCache(tmp_path, "b", quadruped, 4).evaluate(second, bases, targets, env, timed, timings=late)
    want = devcomp.evaluate_batch(bases, targets, env, config=timed, threads=1, timings=late)
    assert second.asked == 4
    assert got.fitness.tobytes() == want.fitness.tobytes()
    # and the same onsets are a hit
    third = Counting()
    SimCache(tmp_path, "c", quadruped, 4, verify_every=10**9).evaluate(third, bases, targets, env, timed, timings=late)
    assert third.asked == 0


def test_a_cached_fault_is_believed_only_as_the_simulation_gave_it(tmp_path):
    """A hit gives the simulation's own bits, its fault flag included: a record whose check holds
    but whose fault is flipped is caught when verified, and a fault byte that is neither 0 nor 1 is
    dropped as damage."""
    rng = np.random.default_rng(4)
    bases = np.clip(rng.standard_normal((3, 5, 8)), -1, 1)
    env = np.arange(3, dtype=np.int32)
    short, quadruped = devcomp.SimConfig(steps=20), tasks.get("quadruped")
    SimCache(tmp_path, "a", quadruped, 4).evaluate(Counting(), bases, bases, env, short)
    path = tmp_path / "a.bin"
    records = np.frombuffer(path.read_bytes(), dtype=simcache.RECORD).copy()
    assert not records["fault"].any()

    def rewrite(i, fault):
        key, fitness = bytes(records[i]["key"]), np.float64(records[i]["fitness"])
        records[i]["fault"], records[i]["check"] = fault, simcache._check(key, fitness, np.uint8(fault))
        path.write_bytes(records.tobytes())

    rewrite(0, 1)
    with pytest.raises(simcache.CacheMismatch):
        SimCache(tmp_path, "b", quadruped, 4, verify_every=1).evaluate(Counting(), bases, bases, env, short)
    rewrite(0, 0)
    rewrite(1, 2)
    cache, inner = SimCache(tmp_path, "c", quadruped, 4, verify_every=10**9), Counting()
    got = cache.evaluate(inner, bases, bases, env, short)
    assert cache.dropped == 1 and inner.asked == 1 and not got.faults.any()


# ---------------------------------------------------------------- a checkpoint's content


def fake_evaluator(bases, targets, envs, config=None, threads=None):
    coef = np.cos(np.arange(40.0)).reshape(5, 8)
    x = np.einsum("nio,io->n", bases, coef) + 0.5 * np.einsum("nio,io->n", targets, coef) + envs
    return 0.1 + 0.01 * np.sin(5.0 * x), np.zeros(len(bases), dtype=bool)


def _weight_past_one(arrays):
    arrays["genomes"][1, 0, 2, 3] = 1.25


def _weight_below_minus_one(arrays):
    arrays["genomes"][0, 1, 4, 7] = -1.0000001


def _score_not_the_mean(arrays):
    arrays["scores"][2] = np.nextafter(arrays["scores"][2], 1.0)  # one ulp


def _table_a_row_short(arrays):
    arrays["table"] = arrays["table"][:-1]


@pytest.mark.parametrize(
    "spoil,message",
    [
        (_weight_past_one, "genomes or scores are inconsistent"),
        (_weight_below_minus_one, "genomes or scores are inconsistent"),
        (_score_not_the_mean, "genomes or scores are inconsistent"),
        (_table_a_row_short, "table does not match generation 2"),
    ],
)
def test_a_checkpoint_of_the_right_shapes_but_wrong_content_is_refused(tmp_path, spoil, message, tree):
    evolution.run("dc", 2, 1, 6, 20, evaluator=fake_evaluator, stop_after=3, out=tmp_path)
    path = tmp_path / runio.CHECKPOINT
    arrays = dict(np.load(path, allow_pickle=False))
    spoil(arrays)
    path.write_bytes(runio.npz_bytes(arrays))
    before = tree(tmp_path)
    with pytest.raises(runio.RunDirError, match=f"checkpoint.npz: {message}$"):
        evolution.resume(tmp_path, evaluator=fake_evaluator)
    assert tree(tmp_path) == before


def test_an_unspoilt_checkpoint_rewritten_the_same_way_resumes(tmp_path):
    """The spoiling above is the only difference: the same arrays written back are accepted."""
    evolution.run("dc", 2, 1, 6, 20, evaluator=fake_evaluator, stop_after=3, out=tmp_path)
    path = tmp_path / runio.CHECKPOINT
    path.write_bytes(runio.npz_bytes(dict(np.load(path, allow_pickle=False))))
    assert evolution.resume(tmp_path, evaluator=fake_evaluator).complete
    assert json.loads((tmp_path / runio.CONFIG).read_text())["treatment"] == "dc"
