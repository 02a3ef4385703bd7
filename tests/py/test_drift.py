"""The drift null model: neutral lineages from a given genome, and the bracket of a lineage's mutations."""

import numpy as np
import pytest

from devcomp import drift, treatments


def _direct(start: np.ndarray, mutations: int, rng: np.random.Generator) -> np.ndarray:
    """One lineage under the published operator written out by hand: a sheet, a row and a column
    uniformly, then w <- clip(N(w, |w|), -1, 1)."""
    g = start.copy()
    for _ in range(mutations):
        s, r, c = rng.integers(g.shape[0]), rng.integers(5), rng.integers(8)
        g[s, r, c] = np.clip(rng.normal(g[s, r, c], abs(g[s, r, c])), -1, 1)
    return g


def test_drift_from_a_start_genome_matches_a_direct_simulation_and_its_band_covers_95_percent():
    t = treatments.make_treatment("dc", 2)
    start = np.random.default_rng(7).uniform(-1, 1, (t.sheets, 5, 8))
    model = drift.drift("dc", 2, start, 40, lineages=4000, seed=1)
    assert model.start == pytest.approx(t.compression(start)) and model.mutations == 40
    rng = np.random.default_rng(2)
    direct = np.array([t.compression(_direct(start, 40, rng)) for _ in range(1500)])
    spread = np.std(direct)
    assert abs(model.mean - np.mean(direct)) < 4 * spread / np.sqrt(1500)
    inside = np.mean((direct >= model.low) & (direct <= model.high))
    assert 0.93 <= inside <= 0.97  # the stated share, within sampling error of 1500 lineages
    assert model.fall > 0  # the published operator shrinks weights, and distances with them
    # no mutations: every lineage is the start genome
    still = drift.drift("dc", 2, start, 0, lineages=10)
    assert still.mean == still.low == still.high == pytest.approx(t.compression(start))
    with pytest.raises(ValueError, match=r"shape \(3, 5, 8\)"):
        drift.drift("dc", 2, start[:2], 5)


def test_drift_from_random_genomes_matches_a_direct_simulation_from_fresh_draws():
    t = treatments.make_treatment("reverse-dc", 3)
    model = drift.drift_from_random("reverse-dc", 3, 30, lineages=4000, seed=1)
    assert model == drift.drift_from_random("reverse-dc", 3, 30, lineages=4000, seed=1)  # seeded
    rng = np.random.default_rng(2)
    # each lineage its own fresh start, clip(N(0, 1), -1, 1) as the engine draws a generation 0
    starts = np.clip(rng.standard_normal((1500, t.sheets, 5, 8)), -1, 1)
    direct = np.array([t.compression(_direct(g, 30, rng)) for g in starts])
    assert abs(model.start - np.mean(t.compression(starts))) < 4 * np.std(t.compression(starts)) / np.sqrt(1500)
    assert abs(model.mean - np.mean(direct)) < 4 * np.std(direct) / np.sqrt(1500)
    inside = np.mean((direct >= model.low) & (direct <= model.high))
    assert 0.93 <= inside <= 0.97
    # wider than drift from one genome: the starts differ as well as the mutations
    one = drift.drift("reverse-dc", 3, starts[0], 30, lineages=4000, seed=1)
    assert model.high - model.low > one.high - one.low
    with pytest.raises(ValueError, match="at least 0"):
        drift.drift_from_random("dc", 2, -1)


def test_lineage_mutation_bounds_on_a_constructed_history():
    c = np.zeros((5, 3, 5, 8))
    c[:] = 0.5
    c[2:, 1, 0, 0] = 0.1  # generation 2: one weight of sheet 1
    c[3:, 1, 0, 1] = 0.2  # generation 3: a second weight of sheet 1 and one of sheet 2
    c[3:, 2, 4, 7] = -0.3
    c[4:, 1, 0, 0] = 0.5  # generation 4: the first one back to where it started
    m = drift.lineage_mutations(c, 0, 4)
    assert m == drift.LineageMutations(champion_changes=3, changed_sheets=4, differing_weights=2, weight_differences=4)
    assert (m.lower, m.upper) == (4, 4)
    assert drift.lineage_mutations(c, 2, 4).champion_changes == 2


def test_a_direction_is_stated_only_where_both_ends_of_the_bracket_agree():
    lower = drift.Drift(7.0, 40, 6.9, 6.4, 7.3)
    upper = drift.Drift(7.0, 152, 6.3, 5.6, 6.9)
    assert drift.verdict(6.8, lower, upper) == "within drift"
    assert drift.verdict(6.2, lower, upper) == "within drift"  # below one band, inside the other
    assert drift.verdict(5.0, lower, upper) == "fell more than drift"
    assert drift.verdict(7.5, lower, upper) == "fell less than drift"


def test_lineage_counts_run_from_the_champion_changes_to_one_mutation_a_generation():
    rng = np.random.default_rng(3)
    c = np.repeat(rng.uniform(-1, 1, (1, 3, 5, 8)), 30, axis=0)
    for g in rng.integers(1, 30, 25):  # mutate weights from random generations on, some twice
        c[g:, rng.integers(3), rng.integers(5), rng.integers(8)] = rng.uniform(-1, 1)
    c[20:] = rng.uniform(-1, 1, (3, 5, 8))  # an unrelated individual takes over
    counts = drift.lineage_counts(c)
    assert np.array_equal(counts.start, c[0])
    for g in range(30):
        m = drift.lineage_mutations(c, 0, g)
        assert counts.lower[g] == m.champion_changes, g
        assert counts.upper[g] == min(g, m.weight_differences), g
    assert counts.upper[4] < 4 and counts.upper[-1] == 29  # summed differences below g early, g after the takeover


def test_the_bracket_curves_are_drift_from_the_lineage_start_at_each_count():
    t = treatments.make_treatment("dc", 2)
    start = np.random.default_rng(7).uniform(-1, 1, (t.sheets, 5, 8))
    lineage = drift.LineageCounts(start, np.array([0, 1, 1, 40, 200]), np.array([0, 2, 5, 150, 600]))
    low, high = drift.bracket_curves("dc", 2, lineage, lineages=300, seed=4)
    for k in range(5):
        assert low[k] == drift.drift("dc", 2, start, int(lineage.lower[k]), lineages=300, seed=4).mean
        assert high[k] == drift.drift("dc", 2, start, int(lineage.upper[k]), lineages=300, seed=4).mean
    assert high[-1] < low[-1] < low[0] == pytest.approx(t.compression(start))  # more mutations, more fall
    with pytest.raises(ValueError, match=r"shape \(3, 5, 8\)"):
        drift.drift_curve("dc", 2, start[:2], [1, 2])
