"""A study refuses, in one line and before it writes anything, what its runs could never use: runs
of another task to adopt, a setting its task does not take hand-edited into study.json."""

import json
import os

import pytest

import toy_task
from devcomp import SimConfig, evolution
from devcomp.cli import study as study_cli
from devcomp.study import model, run

TOY = toy_task.TOY.name
SHORT = SimConfig(steps=10)


def _finished_study(where, task):
    """A study of one finished run, dc-E1-seed0, of `task`."""
    grid = model.Study(("dc",), (1,), (0,), 4, 2, sim=SHORT, task=task)
    run.prepare(grid, where)
    evolution.run("dc", 1, 0, 4, 2, config=SHORT, out=model.run_dir(where, grid.cells()[0]), threads=1, task=task)
    assert model.run_status(grid, where, grid.cells()[0]).state == "finished"
    return grid


@pytest.mark.parametrize("theirs, ours", [("quadruped", TOY), (TOY, "quadruped")])
def test_adopting_another_tasks_runs_is_refused_in_one_line_before_anything_is_copied(tmp_path, capsys, theirs, ours):
    source, out = tmp_path / "source", tmp_path / "out"
    _finished_study(source, theirs)
    before = {p: p.read_bytes() for p in source.rglob("*") if p.is_file()}
    argv = ["run", "--treatments", "dc", "--envs", "1", "--seeds", "1", "--population", "4", "--generations", "2"]
    argv += ["--steps", "10", "--quiet", "--out", str(out), "--adopt-from", str(source)]
    if ours == TOY:
        argv += ["--plugin", "toy_task", "--task", TOY]
    assert study_cli.main(argv) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "Traceback" not in error, error
    assert f"{source}: its runs are of task {theirs}, this study's of task {ours}, so none can be adopted" in error
    assert not out.exists()  # nothing copied, nothing left
    assert {p: p.read_bytes() for p in source.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize("task", [TOY, "cheetah-dir"])
def test_a_setting_its_task_does_not_take_hand_edited_into_study_json_is_refused(tmp_path, capsys, task):
    """The task checks its config at every simulation (replay refuses it too): a study.json edited to
    hold one would fail every run, so `study run` refuses it in one line, and writes nothing."""
    if task != TOY:
        pytest.importorskip("mujoco")
    out = tmp_path / "s"
    grid = model.Study(("dc",), (1,), (0,), 4, 2, sim=SHORT, task=task)
    run.prepare(grid, out)
    written = json.loads((out / model.STUDY_FILE).read_text())
    written["sim"]["gravity"] = -3.0
    (out / model.STUDY_FILE).write_text(json.dumps(written))
    before = sorted(os.listdir(out)), (out / model.STUDY_FILE).read_bytes()
    assert (
        study_cli.main(["run", "--out", str(out), "--quiet"] + (["--plugin", "toy_task"] if task == TOY else [])) == 2
    )
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "Traceback" not in error, error
    assert f"{out / model.STUDY_FILE}: task {task} does not take SimConfig.gravity" in error, error
    assert (sorted(os.listdir(out)), (out / model.STUDY_FILE).read_bytes()) == before
    assert not any((out / "runs").iterdir())
