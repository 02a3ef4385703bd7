"""Analysis, reports, compare and replay of a task other than the quadruped: tests/py/toy_task.py's
`toy-line`, a point on a line that scores 0 when it does not move. The study's task gives the
baseline, the environment names and the titles; the paper's numbers stay beside the quadruped."""

import dataclasses
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from devcomp import SimConfig, analysis, replay, report, tasks
from devcomp.analysis import PAPER_CLAIM
from devcomp.cli import replay as replay_cli
from devcomp.report import markdown
from devcomp.report.figures import Figures, fitness_log, pyplot, set_limits
from devcomp.study import Study, run_study
from devcomp.study.model import load_study
from toy_task import TOY

SIM = SimConfig(steps=20)
STUDIES = Path(__file__).resolve().parents[2] / "docs" / "results" / "studies"


@pytest.fixture(scope="module")
def toy_study(tmp_path_factory):
    """(study, directory): DC and control on toy-line at E = 2, 3 seeds, P = 4, G = 6, run once."""
    s = Study(("dc", "control"), (2,), (0, 1, 2), population=4, generations=6, sim=SIM, task=TOY.name)
    out = tmp_path_factory.mktemp("toy-study")
    summary = run_study(s, out, workers=1)
    assert not summary.failed and not summary.interrupted
    return s, out


def test_the_baseline_is_the_tasks_zero_controller():
    assert analysis.stand_still_fitness(SIM, 2, TOY.name) == float(np.median(TOY.baseline(2, SIM))) == 0.0
    # the quadruped's, as before tasks: a 5x8 zero robot in each environment
    quadruped = tasks.get(tasks.DEFAULT).baseline(2, SIM)
    assert analysis.stand_still_fitness(SIM, 2) == float(np.median(quadruped)) > 0


def test_a_toy_study_analyzes_with_its_own_baseline_and_names_and_no_paper_numbers(toy_study, tmp_path):
    _, study_dir = toy_study
    results = analysis.collect(study_dir)
    assert results.task is TOY and results.stand_still == 0.0
    assert all(g.env_names == ("right", "left") for g in results.groups.values())
    out = report.analyze(study_dir, tmp_path / "report", resamples=200)
    for name in ("table", "tests", "specialisation", "runs", "faults", "cost"):
        assert (out / f"{name}.csv").is_file() and (out / f"{name}.md").is_file(), name
    for name in ("fitness", "specialisation", "compression", "champions", "best-dc-E2", "best-control-E2"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    text = (out / "report.md").read_text()
    assert text.startswith(f"# Study report: `{study_dir.name}` on task `toy-line`")
    assert "- Task: `toy-line`, a point on a line (toy); environments right, left." in text
    assert "A zero controller (every weight 0: the body makes no move) scores 0.0000 here" in text
    assert "right 0.0000, left 0.0000" in text
    # nothing of the paper's beside a toy: no columns, no claim, no power
    for paper in (
        "paper: median min",
        "runs below the paper's median",
        PAPER_CLAIM,
        "| power |",
        "A robot that",
        "Departures from the paper's network",
    ):
        assert paper not in text, paper
    table = analysis.fitness_table(results, np.random.default_rng(0), 50)
    i = table.columns.index("paper_median_min")
    assert all(math.isnan(row[i]) for row in table.rows)  # a dc row at E = 2 has the paper's numbers on the quadruped
    tests = analysis.tests_table(results)
    assert all(math.isnan(row[tests.columns.index("power_at_paper_effect")]) for row in tests.rows)
    # the zero baseline on a linear axis, said in the captions
    assert "Fitness on a linear axis" in text
    assert "toy-line" in (out / "fitness.svg").read_text()


def test_fitness_at_or_below_zero_goes_on_a_linear_axis_that_shows_it():
    quadruped = tasks.get(tasks.DEFAULT)
    assert fitness_log(quadruped, [[0.0, 0.1]])  # the quadruped's axes as always: log, a fault's 0 clipped
    assert not fitness_log(TOY, [[-0.25, 3.0]]) and not fitness_log(TOY, [[0.0]]) and fitness_log(TOY, [[0.5, 2]])
    fig, ax = pyplot().subplots()
    values = [np.array([500.0, 510.0, 520.0, 530.0]), [-0.25]]
    set_limits(ax, values, log=False, keep=[-0.25])  # the zero cheetah's -0.25 beside far better champions
    low, high = ax.get_ylim()
    assert low < -0.25 and high > 530 and ax.get_yscale() == "linear"
    pyplot().close(fig)


class _Kept(Figures):
    """Figures that keep each figure instead of writing it."""

    def save(self, fig, name):
        self.kept = getattr(self, "kept", {})
        self.kept[name] = fig


def test_negative_fitness_is_in_every_fitness_axis(toy_study, tmp_path):
    results = analysis.collect(toy_study[1])
    for g in results.groups.values():  # the same runs, all scored 1 lower: champions below zero
        g.champion_fitness = [f - 1.0 for f in g.champion_fitness]
        for t in g.tables:
            for c in t.dtype.names:
                if c.startswith(("fitness_", "dev_fitness_")):
                    t[c] -= 1.0
    figures = _Kept(results, tmp_path, np.random.default_rng(0), 100)
    figures.fitness(), figures.champions(), figures.specialisation()
    lowest = min(float(np.min(g.min_fitness)) for g in results.groups.values())
    for name, fig in figures.kept.items():
        for ax in fig.axes:
            low, high = ax.get_ylim()
            assert ax.get_yscale() == "linear" and low <= lowest < 0 and high >= 0, name
        pyplot().close(fig)
    assert set(figures.linear) == {"fitness", "champions", "specialisation"}


def test_compare_takes_the_task_and_refuses_studies_of_different_tasks(toy_study, tiny_study, tmp_path):
    _, study_dir = toy_study
    other = shutil.copytree(study_dir, tmp_path / "toy-again")
    out = report.compare([study_dir, other], tmp_path / "compare", resamples=100)
    text = (out / "report.md").read_text()
    assert text.startswith("# Studies side by side on task `toy-line`")
    assert "paper: median min" not in text and (out / "champions-by-study.png").is_file()
    with pytest.raises(ValueError, match=r"different tasks.*toy-line.*quadruped"):
        report.compare([study_dir, tiny_study[1]], tmp_path / "refused", resamples=100)


def test_replay_of_a_toy_run_checks_its_fitness_and_writes_its_plots(toy_study, tmp_path, capsys):
    run_dir = next((toy_study[1] / "runs").glob("dc-E2-seed*"))
    champion = replay.run_champion(run_dir)
    replayed = replay.replay_champion(champion)
    assert [r.env_name for r in replayed] == ["right", "right", "left", "left"]
    assert sorted(r.fitness for r in replayed) == sorted(champion.fitness)  # to the last bit
    assert all(r.fitness == r.recorded for r in replayed)
    assert all(r.evaluation is None and r.record.arrays["position"].shape == (SIM.steps,) for r in replayed)
    out = tmp_path / "replay"
    assert replay_cli.main([str(run_dir), "--out", str(out)]) == 0
    written = sorted(p.name for p in out.iterdir())
    assert "trajectories.png" in written and "timeseries-left-developing.png" in written
    assert not any(name.endswith(".gif") for name in written)  # a toy has no body to render
    summary = json.loads((out / replay_cli.SUMMARY).read_text())
    assert summary["task"] == "toy-line" and all(s["fitness"] == s["recorded"] for s in summary["simulations"])
    assert "no MuJoCo body to render" in capsys.readouterr().out
    # a tampered champion is caught as on the quadruped
    bad = replay.RunChampion(**{**champion.__dict__, "fitness": champion.fitness + 1e-9})
    with pytest.raises(replay.ReplayMismatch, match="right, static W0"):
        replay.replay_champion(bad)
    # the 3-D page is the quadruped's: refused before anything is simulated or written
    assert replay_cli.main([str(run_dir), "--html", "--out", str(tmp_path / "html")]) == 2
    assert "the 3-D page draws the published quadruped only" in capsys.readouterr().err
    assert not (tmp_path / "html").exists()


@pytest.mark.parametrize(
    ("study", "cue", "ends"),
    [("cheetah-dir-e2", "1 input,", False), ("ant-dir-e4", "2 inputs,", True), ("ant-dir-full-e4", "2 inputs,", False)],
)
def test_a_mujoco_report_names_the_departures_from_the_papers_network_its_runs_have(study, cue, ends):
    """Every report of a MuJoCo study says which departures remain, read from its config: the
    committed studies, made before the servo, say the torque model and raw observations."""
    loaded = load_study(STUDIES / study)
    task, envs = tasks.get(loaded.task), max(loaded.envs)
    said = markdown._departures_text(task, loaded.sim, envs)
    assert said.strip() in (STUDIES / study / "report" / "report.md").read_text().split("\n")
    assert "motor `torque`, observations `raw`" in said and "the torque model" in said
    assert "raw, as Gymnasium returns them" in said and "four touch sensors and a light" in said and cue in said
    assert ("an episode ends when the body is unhealthy" in said) == ends
    servo = markdown._departures_text(task, dataclasses.replace(loaded.sim, motor="servo", observations="scaled"), envs)
    assert "motor `servo`, observations `scaled`" in servo and "a servo to a joint-angle target" in servo
    assert "centred and scaled into [-1, 1]" in servo and "torque" not in servo and "raw" not in servo
    assert ("an episode ends when the body is unhealthy" in servo) == ends
    # the quadruped's network is the paper's: its reports say nothing of the kind
    assert markdown._departures_text(tasks.get(tasks.DEFAULT), SimConfig(), 2) == ""
