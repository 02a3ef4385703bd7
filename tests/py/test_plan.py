"""The sequential plan of a whole-budget study: its bounds, its statistic, and what each look says."""

import math

import numpy as np
import pytest
from scipy.stats import mannwhitneyu, norm

from devcomp.runio import RunDirError
from devcomp.study import plan as plan_mod
from devcomp.study.plan import Plan

PLAN = Plan("dc", "control", 2, (8, 16, 24))


def test_obrien_fleming_bounds_for_8_16_24_and_their_overall_level():
    assert [round(b, 3) for b in PLAN.bounds()] == [3.471, 2.454, 2.004]
    # Under the null the scores at equally spaced looks are a Brownian motion's S_k / sqrt(k):
    # the chance of crossing any bound is the plan's one-sided alpha
    rng = np.random.default_rng(0)
    paths = np.cumsum(rng.standard_normal((400_000, 3)), axis=1) / np.sqrt([1, 2, 3])
    crossed = np.mean(np.any(paths > np.array(PLAN.bounds()), axis=1))
    assert crossed == pytest.approx(0.025, abs=0.0015)


def test_z_is_the_tie_corrected_normal_score_positive_when_a_is_larger():
    r = np.random.default_rng(1)
    a, b = r.normal(1, 1, 8), r.normal(0, 1, 8)
    z = plan_mod.z_score(a, b)
    p = mannwhitneyu(a, b, alternative="greater", method="asymptotic", use_continuity=False).pvalue
    assert z > 0 and 1 - norm.cdf(z) == pytest.approx(p, rel=1e-9)
    assert plan_mod.z_score(b, a) == pytest.approx(-z)
    tied = ([1, 2, 2, 3], [2, 2, 3, 3])
    p_tied = mannwhitneyu(*tied, alternative="greater", method="asymptotic", use_continuity=False).pvalue
    assert 1 - norm.cdf(plan_mod.z_score(*tied)) == pytest.approx(p_tied, rel=1e-9)


def _worst(dc, control):
    return {**{("dc", s): v for s, v in enumerate(dc)}, **{("control", s): v for s, v in enumerate(control)}}


def test_each_look_says_what_the_data_allow():
    # seeds 0-1 finished: look 1 needs 6 more pairs
    assert plan_mod.read_looks(PLAN, _worst([0.2, 0.1], [0.1, 0.1]))[-1].endswith(
        "needs 6 more finished pairs (seeds 0-7)"
    )
    # a seed with only one arm finished is not a pair
    lines = plan_mod.read_looks(PLAN, _worst([0.2] * 8, [0.1] * 7))
    assert "needs 1 more finished pair (seeds 0-7)" in lines[-1]
    # every control run above every DC run: z <= 0 at look 1
    lines = plan_mod.read_looks(PLAN, _worst(np.linspace(0.05, 0.06, 8), np.linspace(0.1, 0.2, 8)))
    assert len(lines) == 1 and "stop for futility" in lines[0]
    # complete separation at n = 8: z = 3.36 is below 3.471; it takes look 2
    lines = plan_mod.read_looks(PLAN, _worst(np.linspace(0.2, 0.3, 8), np.linspace(0.05, 0.1, 8)))
    assert "continue" in lines[0] and "look 2 of 3" in lines[1] and "needs 8 more" in lines[1]
    lines = plan_mod.read_looks(PLAN, _worst(np.linspace(0.2, 0.3, 16), np.linspace(0.05, 0.1, 16)))
    assert "efficacy bound crossed" in lines[-1] and "look 2 of 3" in lines[-1]
    # a plan whose first look comes at 12: separation gives z > 3.471 there
    early = Plan("dc", "control", 2, (12, 24, 36))
    lines = plan_mod.read_looks(early, _worst(np.linspace(0.2, 0.3, 12), np.linspace(0.05, 0.1, 12)))
    assert plan_mod.z_score(np.linspace(0.2, 0.3, 12), np.linspace(0.05, 0.1, 12)) > early.bounds()[0] > 3.4
    assert len(lines) == 1 and "efficacy bound crossed" in lines[0]


def test_a_plan_round_trips_and_a_bad_one_is_named(tmp_path):
    plan_mod.write_plan(tmp_path, PLAN)
    assert plan_mod.read_plan(tmp_path) == PLAN
    assert plan_mod.read_plan(tmp_path / "none") is None
    (tmp_path / plan_mod.PLAN).write_text('{"format": "devcomp-plan-1", "a": "dc"}')
    with pytest.raises(RunDirError, match="plan.json: not a readable plan"):
        plan_mod.read_plan(tmp_path)
    with pytest.raises(ValueError, match="looks must be increasing"):
        Plan("dc", "control", 2, (16, 8))
    with pytest.raises(ValueError, match="alpha 0.025"):
        Plan("dc", "control", 2, (8, 16), alpha=0.05)
    assert math.isclose(Plan("dc", "control", 2, (10,)).bounds()[0], 1.96)


def test_study_status_says_what_the_plan_allows(tiny_study, tmp_path, monkeypatch, capsys):
    import shutil

    from devcomp import runio
    from devcomp.cli import study as cli
    from devcomp.study import model

    study, source = tiny_study
    d = tmp_path / "study"
    shutil.copytree(source, d)
    # the plan's reader of finished runs, on real ones: each run champion's worst environment
    early = Plan("dc", "control", 2, (3, 6, 9))
    worst = plan_mod.finished_worst(d, early)
    assert set(worst) == {(t, s) for t in ("dc", "control") for s in (0, 1, 2)}
    cell = model.Cell("dc", 2, 1)
    assert worst[("dc", 1)] == min(runio.read_champion(model.run_dir(d, cell)).env_fitness)
    plan_mod.write_plan(d, early)
    assert cli.main(["status", str(d)]) == 0
    out = capsys.readouterr().out
    assert "plan (plan.json): one-sided Mann-Whitney, dc > control at E = 2" in out

    # synthetic finished runs: z <= 0 at look 1, then z above 3.471 at look 1
    twelve = Plan("dc", "control", 2, (12, 24, 36))
    plan_mod.write_plan(d, twelve)
    low, high = np.linspace(0.05, 0.06, 12), np.linspace(0.1, 0.2, 12)
    monkeypatch.setattr(plan_mod, "finished_worst", lambda study_dir, plan: _worst(low, high))
    cli.main(["status", str(d)])
    assert "stop for futility" in capsys.readouterr().out
    monkeypatch.setattr(plan_mod, "finished_worst", lambda study_dir, plan: _worst(high, low))
    cli.main(["status", str(d)])
    out = capsys.readouterr().out
    assert "look 1 of 3 (n = 12 a side, efficacy bound z > 3.471)" in out and "efficacy bound crossed" in out
