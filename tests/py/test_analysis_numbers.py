"""Every number a report shows is computed in devcomp.analysis; devcomp.report only draws and words
them: standing still and the zero controller per environment, the drift band, the best runs, the
curves, and one analyze function for the Python API and the command line."""

import ast
import shutil
from pathlib import Path

import numpy as np
import pytest

from devcomp import analysis, drift, report, study
from devcomp.analysis import Results
from synthetic_study import SHORT, synthetic

REPORT = Path(analysis.__file__).parents[1] / "report"


def _report_imports_and_calls() -> tuple[set[str], set[str]]:
    """The devcomp modules report/ imports (relative imports resolved) and every attribute it calls."""
    imported, called = set(), set()
    for path in REPORT.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level:
                base = ["devcomp", "report"][: 3 - node.level] + ([node.module] if node.module else [])
                imported |= {".".join(base + [a.name]) for a in node.names} | {".".join(base)}
            elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                called.add(node.func.attr)
    return imported, called


def test_the_report_computes_no_statistic_and_simulates_nothing_but_its_replays():
    imported, called = _report_imports_and_calls()
    # what the numbers come from: drift, a treatment's layout, the engine, the run log's cache
    for module in ("devcomp.drift", "devcomp.treatments", "devcomp.evolution", "devcomp.study.simcache"):
        assert not any(m == module or m.startswith(module + ".") for m in imported), module
    # bootstrap intervals, tests, bands, a zero controller's simulations
    computing = {"baseline", "median_ci", "band", "sign_test", "mann_whitney", "bracket_curves", "stand_still_fitness"}
    assert not called & computing, called & computing


def test_the_tables_take_the_specialist_line_from_the_results(tmp_path):
    r = synthetic(tmp_path)

    class Line(Results):
        specialist_line = 0.1

    lined = Line(r.study, r.study_dir, r.groups, r.states, r.log)
    assert analysis.specialisation_table(lined).csv() == analysis.specialisation_table(r, 0.1).csv()
    assert analysis.runs_table(lined).csv() == analysis.runs_table(r, 0.1).csv()
    assert analysis.specialisation_table(lined).csv() != analysis.specialisation_table(r, 0.05).csv()


def test_standing_still_is_the_median_of_the_zero_controller_in_each_environment(tmp_path):
    r = synthetic(tmp_path)
    each = r.zero_controller
    assert list(each) == ["front", "back"]
    assert r.stand_still == float(np.median(list(each.values())))
    assert r.specialist_line == min(each.values())  # below it: worse somewhere than the zero controller anywhere
    assert analysis.zero_controller_fitness(SHORT, 2) == tuple(each.values())


def test_the_best_run_is_the_one_whose_champion_has_the_highest_worst_environment(tmp_path):
    r = synthetic(tmp_path)
    dc = r.groups[(study.Variant("dc"), 2)]
    dc.champion_fitness[1] = np.array([0.3, 0.16])  # seed 1 now above seed 4's 0.15
    best = {(b.variant.name, b.envs): b for b in analysis.best_runs(r)}
    assert set(best) == {("dc", 2), ("control", 2), ("random", 2)}
    assert (best[("dc", 2)].seed, best[("control", 2)].seed, best[("random", 2)].seed) == (1, 4, 4)
    assert best[("dc", 2)].name == "best-dc-E2"
    assert best[("dc", 2)].run_dir == tmp_path / "synthetic" / "runs" / "dc-E2-seed1"


def test_the_drift_band_is_the_mean_over_runs_of_each_lineage_bracket(tmp_path):
    r = synthetic(tmp_path)
    dc = r.groups[(study.Variant("dc"), 2)]
    low, high = analysis.drift_band(dc)
    curves = [
        drift.bracket_curves("dc", 2, lineage, None, analysis.DRIFT_LINEAGES, seed)
        for seed, lineage in zip(dc.seeds, dc.lineages)
    ]
    np.testing.assert_array_equal(low, np.mean([c[0] for c in curves], axis=0))
    np.testing.assert_array_equal(high, np.mean([c[1] for c in curves], axis=0))
    assert low.shape == (10,) and np.all(low <= high)
    dc.lineages = dc.lineages[:-1]  # one run's lineage missing: no band
    assert analysis.drift_band(dc) is None
    assert analysis.drift_band(r.groups[(study.Variant("control"), 2)]) is None  # no lineage at all


def test_a_curve_is_thinned_to_at_most_curve_points_generations():
    assert list(analysis.curves.thinned(5)) == [0, 1, 2, 3, 4]
    many = analysis.curves.thinned(1000)
    assert len(many) == analysis.CURVE_POINTS and (many[0], many[-1]) == (0, 999)


def test_one_analyze_serves_the_api_and_the_command_line(tiny_study_every_treatment, tmp_path):
    """analyze (and compare) read a study as the command line does: each unreadable run heard of in
    order, and with require_finished a study without a finished run refused by name and count."""
    s = study.Study(("dc",), (2,), (0, 1), population=4, generations=4, sim=SHORT)
    d = tmp_path / "new"
    study.prepare(s, d)
    heard: list[str] = []
    with pytest.raises(analysis.NoFinishedRun, match=r"new: no finished run to analyze \(2 new\)") as caught:
        report.analyze(d, on_problem=heard.append, require_finished=True)
    assert caught.value.study_dir == d and caught.value.states == {"finished": 0, "partial": 0, "new": 2}
    with pytest.raises(analysis.NoFinishedRun):
        report.compare([d], tmp_path / "side", on_problem=heard.append, require_finished=True)
    assert heard == [] and not (d / "report").exists() and not (tmp_path / "side").exists()
    # a damaged run is heard of, and the others are analysed
    damaged = tmp_path / "damaged"
    shutil.copytree(tiny_study_every_treatment[1], damaged)
    shutil.rmtree(damaged / "report", ignore_errors=True)
    (damaged / "runs" / "control-E2-seed1" / "generations.csv").write_text("generation\nx\n")
    out = report.analyze(damaged, tmp_path / "report", resamples=100, seeds=2, on_problem=heard.append)
    assert len(heard) == 1 and "control-E2-seed1/generations.csv: corrupt" in heard[0]
    assert "**7 of 8 finished** (1 partial, 0 not started)" in (out / "report.md").read_text()
