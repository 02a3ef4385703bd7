"""devcomp.analysis: the paper's table, the tests, faults, cost, specialisation and the runs table, on a
synthetic study with known answers, and the collection of a real study with damaged runs."""

import math
import shutil

import numpy as np
import pytest

import devcomp
from devcomp import analysis, report, study
from devcomp.cli import study as study_cli
from synthetic_study import rows, synthetic


def test_table_has_the_known_medians_and_the_papers_numbers(tmp_path):
    out = report.write_report(synthetic(tmp_path), tmp_path / "report", resamples=2000)
    table = {r["treatment"]: r for r in rows(out / "table.csv")}
    assert list(table) == ["dc", "control", "random"]  # the report's treatment order
    assert float(table["dc"]["median_min"]) == 0.13
    assert float(table["control"]["median_min"]) == 0.07
    assert float(table["random"]["median_min"]) == 0.075
    assert float(table["dc"]["median_max"]) == 0.22
    assert float(table["dc"]["std_min"]) == pytest.approx(np.std([0.11, 0.12, 0.13, 0.14, 0.15], ddof=1))
    for r in table.values():
        assert float(r["min_ci_low"]) <= float(r["median_min"]) <= float(r["min_ci_high"])
        assert r["runs"] == "5"
    assert (table["dc"]["paper_median_min"], table["control"]["paper_median_min"]) == ("0.1103", "0.0781")
    assert table["dc"]["paper_median_max"] == "0.19" and table["random"]["paper_median_max"] == ""
    # sign tests against the paper's medians: DC 0.11..0.15 has 1 of 5 below 0.1103 (p = 2 * 6/32),
    # control 0.05..0.09 has 3 of 5 below 0.0781 (p = 1)
    assert table["dc"]["below_paper_min"] == "1" and float(table["dc"]["sign_test_p"]) == pytest.approx(12 / 32)
    assert table["control"]["below_paper_min"] == "3" and float(table["control"]["sign_test_p"]) == 1.0
    md = (out / "table.md").read_text()
    assert md.startswith("| E | treatment | runs | median_min |") and md.count("\n") == 5


def test_mann_whitney_table_known_outcome_with_bonferroni(tmp_path):
    out = report.write_report(synthetic(tmp_path), tmp_path / "report", resamples=1000)
    tests = {(r["a"], r["b"]): r for r in rows(out / "tests.csv")}
    assert list(tests) == [("dc", "control"), ("dc", "random"), ("control", "random")]
    dc_control = tests[("dc", "control")]
    assert float(dc_control["U"]) == 25 and float(dc_control["p"]) == pytest.approx(2 / 252)
    assert float(dc_control["p_bonferroni"]) == pytest.approx(3 * 2 / 252)
    assert dc_control["pairs"] == "3" and float(dc_control["rank_biserial"]) == 1.0
    # control 0.05..0.09 against random 0.055..0.095: control wins 10 of the 25 pairs
    assert float(tests[("control", "random")]["U"]) == 10
    assert float(tests[("control", "random")]["common_language"]) == pytest.approx(0.4)
    assert float(tests[("control", "random")]["p_bonferroni"]) == 1.0


def test_faults_and_cost(tmp_path):
    out = report.write_report(synthetic(tmp_path), tmp_path / "report", resamples=1000)
    faults = {r["treatment"]: r for r in rows(out / "faults.csv")}
    assert faults["random"]["faulted_evaluations"] == "15" and faults["random"]["runs_with_faults"] == "5"
    assert faults["random"]["champions_with_faults"] == "1" and faults["dc"]["faulted_evaluations"] == "0"
    assert faults["control"]["evaluations"] == str(5 * 20 * 8)
    cost = rows(out / "cost.csv")
    ours = {r["treatment"]: r for r in cost if r["grid"] == "this study"}
    # 2 s for 40 simulations of 20 steps: 50 ms each
    assert float(ours["dc"]["core_ms_per_simulation"]) == pytest.approx(50.0)
    assert float(ours["dc"]["simulated_share"]) == 0.5 and float(ours["control"]["simulated_share"]) == 1.0
    paper = [r for r in cost if r["grid"] == "paper preset (estimate)"]
    assert len(paper) == 12  # 4 treatments x E = 2, 3, 4
    control_e2 = next(r for r in paper if r["treatment"] == "control" and r["E"] == "2")
    # 100 runs x 1500 x 200 x 2 simulations x share 1 x 50 ms x (1000 / 20 steps) / 3600 s
    assert float(control_e2["core_hours"]) == pytest.approx(100 * 1500 * 200 * 2 * 0.05 * 50 / 3600)


def test_analysis_of_an_unfinished_study_says_so(tiny_study_every_treatment, tmp_path):
    _, real_study = tiny_study_every_treatment
    partial = tmp_path / "partial"
    shutil.copytree(real_study, partial)
    shutil.rmtree(partial / "report", ignore_errors=True)
    (partial / "runs" / "dc-E2-seed0" / "champion.npz").unlink()  # looks killed mid-write
    shutil.rmtree(partial / "runs" / "random-E2-seed2")  # never started
    (partial / "runs" / "control-E2-seed1" / "generations.csv").write_text("generation\nx\n")  # damaged
    out = report.analyze(partial, resamples=500)
    text = (out / "report.md").read_text()
    assert "**9 of 12 finished** (2 partial, 1 not started)" in text
    assert "control-E2-seed1/generations.csv: corrupt" in text
    assert {r["treatment"]: r["runs"] for r in rows(out / "table.csv")} == {
        "dc": "2",
        "reverse-dc": "3",
        "control": "2",
        "random": "2",
    }


def test_analysis_at_fewer_seeds_is_the_analysis_of_those_seeds_alone(tiny_study_every_treatment, tmp_path):
    # a study stopped part-way through a seed is reported at the seeds every cell holds
    _, real_study = tiny_study_every_treatment
    command = ["analyze", str(real_study), "--seeds", "2", "--resamples", "300", "--out", str(tmp_path / "a")]
    assert study_cli.main(command) == 0
    alone = tmp_path / "alone"
    shutil.copytree(real_study, alone)
    for run in (alone / "runs").glob("*-seed2"):
        shutil.rmtree(run)
    b = report.analyze(alone, tmp_path / "b", resamples=300)
    assert {r["runs"] for r in rows(tmp_path / "a" / "table.csv")} == {"2"}
    for name in ("table.csv", "tests.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (b / name).read_bytes()
    text = (tmp_path / "a" / "report.md").read_text()
    assert "seeds 0..1 (2 per cell). The study's seeds 2 are left out of this report (`analyze --seeds 2`)." in text
    assert "**8 of 8 finished**" in text
    assert "left out" not in (b / "report.md").read_text()
    with pytest.raises(ValueError, match="no seed below 1"):
        analysis.collect(_seeds_from_one(tmp_path / "c"), seeds=1)


def _seeds_from_one(d):
    s = study.Study(("dc",), (2,), (1, 2), population=4, generations=6, sim=devcomp.SimConfig(steps=20))
    study.prepare(s, d)
    return d


def test_specialisation_table_counts_when_and_how_long_champions_forget(tmp_path):
    from devcomp.analysis import specialisation_table

    r = synthetic(tmp_path)
    control = r.groups[(study.Variant("control"), 2)]
    # worst environment over 20 generations; stand still at 0.1
    control.tables[0]["fitness_min"] = 0.12  # never a specialist
    control.tables[1]["fitness_min"] = np.r_[np.full(5, 0.12), np.full(15, 0.08)]  # from 5 on, to the end
    control.tables[2]["fitness_min"] = np.r_[np.full(10, 0.09), np.full(10, 0.11)]  # 0-9, then recovered
    control.tables[3]["fitness_min"] = np.r_[np.full(19, 0.11), [0.05]]  # only the last generation
    control.tables[4]["fitness_min"] = 0.2
    t = specialisation_table(r, stand_still=0.1)
    row = dict(zip(t.columns, next(x for x in t.rows if x[1] == "control")))
    assert (row["runs"], row["generations"]) == (5, 20)
    assert (row["specialists_at_end"], row["ever_specialists"], row["recovered"]) == (2, 3, 1)
    assert row["median_first_generation"] == 5  # of 5, 0 and 19
    assert row["median_share_of_run"] == pytest.approx(1 / 20)  # median of 0, 15, 10, 1 and 0 generations
    assert row["median_lowest_min"] == pytest.approx(0.09)  # of 0.12, 0.08, 0.09, 0.05, 0.2
    # every synthetic DC run is above 0.1 in its last generation but starts at half of it
    dc = dict(zip(t.columns, next(x for x in t.rows if x[1] == "dc")))
    assert (dc["generations"], dc["specialists_at_end"], dc["ever_specialists"]) == (10, 0, 5)
    assert dc["recovered"] == 5 and dc["median_first_generation"] == 0


def test_runs_table_has_one_row_per_run_from_its_own_generations(tmp_path):
    from devcomp.analysis import runs_table

    r = synthetic(tmp_path)
    control = r.groups[(study.Variant("control"), 2)]
    control.tables[2]["fitness_min"] = np.r_[np.full(10, 0.09), [0.07], np.full(9, 0.11)]  # dips, recovers
    t = runs_table(r, stand_still=0.1)
    assert [(x[1], x[2]) for x in t.rows] == [(v, k) for v in ("dc", "control", "random") for k in range(5)]
    row = dict(zip(t.columns, next(x for x in t.rows if x[1:3] == ["control", 2])))
    assert (row["generations"], row["first_min"], row["first_max"]) == (20, 0.09, pytest.approx(0.22 / 2))
    assert (row["champion_min"], row["champion_max"]) == (0.07, 0.22)  # the run champion's own fitness
    assert (row["lowest_min"], row["lowest_min_generation"]) == (0.07, 10)
    assert (row["specialist_generations"], row["specialist_at_end"]) == (11, False)
    assert row["settled_generation"] == 11  # a generalist from generation 11 on
    control.tables[3]["fitness_min"] = np.r_[np.full(5, 0.11), [0.09], np.full(6, 0.12), np.full(8, 0.08)]
    row = dict(zip(t.columns, runs_table(r, stand_still=0.1).rows[5 + 3]))
    assert (row["seed"], row["specialist_generations"], row["specialist_at_end"]) == (3, 9, True)
    assert row["settled_generation"] == 12  # forgot once at 5, recovered, forgot for good at 12
    dc = dict(zip(t.columns, t.rows[0]))
    assert (dc["generations"], dc["first_compression"], dc["last_compression"]) == (10, 3.0, 1.0)
    assert dc["specialist_generations"] == 8  # 0.055 .. 0.11 in 10 steps: 0.055 .. 0.0978 are below 0.1
    assert math.isnan(row["first_compression"])  # control has no targets
    assert math.isnan(row["distinct_genomes"])  # a Results made without run directories has no populations
    out = report.write_report(r, tmp_path / "report", resamples=500)
    assert "| 2 | control | 2 | 20 | 0.0900 | 0.1100 | 0.0700 | 0.2200 |" in (out / "runs.md").read_text()
    assert "[runs.md](runs.md)" in (out / "report.md").read_text()


def test_each_pair_has_its_own_power_and_a_pair_without_a_paper_effect_has_none(tmp_path):
    from devcomp import analysis, stats

    out = report.write_report(synthetic(tmp_path), tmp_path / "report", resamples=200)
    tests = {(r["a"], r["b"]): r for r in rows(out / "tests.csv")}
    # 5 runs a side, Bonferroni over the paper's 3 pairs, each pair's own effect in the paper
    assert analysis.paper_shift(2) == pytest.approx((0.1103 - 0.0781) / np.sqrt((0.024**2 + 0.0372**2) / 2))
    assert analysis.paper_shift(2, "dc", "random") == pytest.approx(1.29, abs=0.005)
    powers = {}
    for a, b in analysis.PAPER_PAIRS:
        shift = analysis.paper_shift(2, a, b)
        expected = stats.power(shift, 5, 0.05 / 3, np.random.default_rng(0), analysis.POWER_TRIALS)
        assert float(tests[(a, b)]["paper_shift"]) == pytest.approx(shift)
        assert float(tests[(a, b)]["power_at_paper_effect"]) == expected
        powers[(a, b)] = expected
    assert powers[("dc", "random")] > powers[("dc", "control")]  # 1.29 against 1.03 sd
    assert 0.05 < powers[("dc", "control")] < 0.3  # far from the 0.8 a test should have
    assert np.isnan(analysis.paper_shift(2, "dc", "reverse-dc"))
    assert np.isnan(analysis.paper_shift(3, "dc", "dc-step"))
    # the method of every p is named, in the table and in the report
    assert {r["method"] for r in tests.values()} == {stats.EXACT}
    assert "(exact)" in (out / "report.md").read_text()


def test_the_papers_family_is_its_3_pairs_and_dc_against_reverse_dc_a_test_of_its_own():
    from devcomp.analysis.tables import test_families

    families = dict(test_families(["dc", "reverse-dc", "control", "random"]))
    assert families["paper"] == [("dc", "control"), ("dc", "random"), ("control", "random")]
    assert families["dc-reverse"] == [("dc", "reverse-dc")]
    assert families["other"] == [("reverse-dc", "control"), ("reverse-dc", "random")]
    assert dict(test_families(["dc", "control"])) == {"paper": [("dc", "control")]}
    assert dict(test_families(["dc-step", "dc"])) == {"other": [("dc-step", "dc")]}


def test_power_of_mann_whitney():
    from devcomp import stats

    rng = np.random.default_rng(1)
    assert stats.power(0.0, 20, 0.05, rng) < 0.08  # no effect: about alpha, never much more
    assert stats.power(3.0, 10, 0.05, rng) > 0.99
    assert stats.power(1.0, 10, 0.05, rng) < stats.power(1.0, 30, 0.05, rng)
    n = stats.runs_for_power(1.0, 0.05, np.random.default_rng(2))
    assert 15 <= n <= 20  # t-test theory gives 17 for d = 1; Mann-Whitney needs about 5% more
    assert stats.normal_shift(0.5) == 0 and stats.normal_shift(0.76) == pytest.approx(1.0, abs=0.02)
