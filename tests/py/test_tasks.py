"""devcomp.tasks: the body a run evolves for, as a plug-in. The published quadruped is the default and
changes nothing; a task of another shape (tests/py/toy_task.py, written as a user would) goes
through runs, resume and studies with its own sheet shape, environments and settings."""

import json

import numpy as np
import pytest

import toy_task
from devcomp import SimConfig, evolution, runio, tasks, treatments
from devcomp.cli import experiment
from devcomp.study import model

TOY = toy_task.TOY.name
SHORT = SimConfig(steps=20)


def test_the_quadruped_is_the_default_and_its_baseline_is_standing_still():
    q = tasks.get(tasks.DEFAULT)
    assert tasks.DEFAULT == "quadruped" and q.published and q.shape(3) == (5, 8)
    assert q.env_names == ("front", "back", "right", "left")
    # the robot with every weight 0 holds its pose: the paper's ~0.111 in every environment
    assert np.allclose(q.baseline(2, SimConfig()), 0.111106, atol=1e-6)
    assert treatments.make_treatment("dc", 2).task is q


def test_an_unknown_task_and_a_second_task_under_a_taken_name_are_refused():
    with pytest.raises(ValueError, match="task must be one of .*quadruped.*got 'no-such'"):
        tasks.get("no-such")

    class Other(toy_task.PointLine):
        pass

    with pytest.raises(ValueError, match="a task named 'toy-line' is already registered"):
        tasks.register(Other())
    with pytest.raises(ValueError, match="a task needs a name and at least one environment"):
        tasks.register(tasks.Task())


def test_a_treatment_takes_its_sheets_and_environments_from_the_task():
    t = treatments.make_treatment("dc", 2, TOY)
    assert t.genome_shape == (3, 2, 1) and t.env_names == ("right", "left")
    with pytest.raises(ValueError, match="envs must be an integer from 1 to 2 on task toy-line, got 3"):
        treatments.make_treatment("dc", 3, TOY)


def test_a_task_refuses_the_quadrupeds_body_fields_naming_them():
    t = treatments.make_treatment("control", 2, TOY)
    t.check_config(SimConfig(steps=30, tau=0.5))  # fields it takes
    with pytest.raises(ValueError, match=r"task toy-line does not take SimConfig.gravity .* takes: steps, tau"):
        t.check_config(SimConfig(gravity=-1.0))
    with pytest.raises(ValueError, match="does not take SimConfig.schedule"):
        t.check_config(SimConfig(schedule="step"))
    with pytest.raises(ValueError, match="does not take SimConfig.schedule"):
        t.check_config(SimConfig(), named=("schedule",))  # `--schedule linear` named on a command line
    with pytest.raises(ValueError, match="does not take SimConfig.motor_force"):
        evolution.run("control", 2, 0, 4, 2, config=SimConfig(motor_force=5.0), task=TOY)


def test_a_toy_run_records_its_task_and_resumes_to_the_same_bytes(tmp_path):
    whole, part = tmp_path / "whole", tmp_path / "part"
    result = evolution.run("dc", 2, 3, 6, 8, config=SHORT, out=whole, checkpoint_every=1, task=TOY)
    config = json.loads((whole / runio.CONFIG).read_text())
    assert config["task"] == TOY and config["plugins"] == ["toy_task"]
    assert config["environments"] == ["right", "left"]
    assert result.champion.genome.shape == (3, 2, 1)
    evolution.run("dc", 2, 3, 6, 8, config=SHORT, out=part, checkpoint_every=1, stop_after=2, task=TOY)
    evolution.resume(part)
    for name in runio.RESULT_FILES:
        assert (part / name).read_bytes() == (whole / name).read_bytes(), name
    assert runio.read_config(whole).treatment.task.name == TOY


def test_a_quadruped_run_records_no_task(tmp_path):
    evolution.run("control", 1, 0, 4, 2, config=SimConfig(steps=20), out=tmp_path / "q")
    assert "task" not in json.loads((tmp_path / "q" / runio.CONFIG).read_text())


def test_experiment_takes_a_task_and_refuses_environments_it_lacks(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["--plugin", "toy_task", "--task", TOY, "--treatment", "control", "--population", "4"]
    assert experiment.main(argv + ["--generations", "2", "--steps", "20"]) == 0
    out = capsys.readouterr().out
    assert "task toy-line: control, E=2 (right, left)" in out
    assert json.loads((tmp_path / "runs" / TOY / "control-E2-seed0" / runio.CONFIG).read_text())["task"] == TOY
    with pytest.raises(SystemExit):
        experiment.main(argv + ["--envs", "3"])
    assert "argument --envs: must be an integer from 1 to 2 on task toy-line, got 3" in capsys.readouterr().err
    # a resumed run keeps its task
    with pytest.raises(SystemExit):
        experiment.main(["--resume", str(tmp_path / "runs" / TOY / "control-E2-seed0"), "--task", "quadruped"])
    assert "argument --task: quadruped contradicts the run being resumed (toy-line" in capsys.readouterr().err


def test_a_study_records_its_task_and_keeps_it(tmp_path):
    study = model.Study(("control",), (2,), (0,), 4, 2, sim=SHORT, task=TOY)
    assert study.to_dict()["task"] == TOY and study.to_dict()["plugins"] == ["toy_task"]
    assert model.Study.from_dict(study.to_dict()) == study
    quadruped = model.Study(("control",), (2,), (0,), 4, 2, sim=SHORT)
    assert "task" not in quadruped.to_dict()
    with pytest.raises(ValueError, match="the study was made for task 'toy-line', not 'quadruped'"):
        model.check_growth(study, quadruped)
    # a run of another task in the study's place is a run of other settings
    cell = study.cells()[0]
    evolution.run("control", 2, 0, 4, 2, config=SHORT, out=model.run_dir(tmp_path, cell))
    with pytest.raises(runio.RunDirError, match="a run of other settings .*task 'quadruped', the study's 'toy-line'"):
        model.run_status(study, tmp_path, cell)
