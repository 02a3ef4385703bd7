"""Messages say what the user did: a flag against a treatment's own schedule names the treatment,
not a schedule the user never chose; an unusable MUJOCO_GL is one line on every command, with the
hint of the renderer it names, and no third-party tracebacks after it."""

import dataclasses
import inspect
import os
import shutil
import subprocess
import sys

import pytest

from devcomp.cli import experiment, study as study_cli

STUDIES = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "results", "studies")


def test_a_flag_against_a_treatments_own_schedule_names_the_treatment(tmp_path, capsys):
    small = ["--population", "4", "--generations", "2", "--steps", "10", "--quiet"]
    cases = [
        (experiment.main, ["--treatment", "dc-step", "--onset", "0.3", "--out", str(tmp_path / "a"), *small]),
        (study_cli.main, ["run", "--treatments", "dc-step", "--onset", "0.3", "--envs", "1", "--seeds", "1"]),
    ]
    cases[1][1].extend([*small, "--out", str(tmp_path / "b")])
    for main, argv in cases:
        assert main(argv) == 2
        error = capsys.readouterr().err.strip()
        assert "\n" not in error and "treatment dc-step fixes SimConfig.onset = 0.5, got 0.3" in error, error
        assert "linear" not in error, error
    assert not os.listdir(tmp_path)
    # the treatment's own value again: leave the flag out (no linear schedule the user never chose)
    assert experiment.main(["--treatment", "dc-step", "--onset", "0.5", "--out", str(tmp_path / "c"), *small]) == 2
    error = capsys.readouterr().err.strip()
    assert error.endswith("treatment dc-step fixes SimConfig.onset = 0.5 already: leave --onset out"), error


def _run(argv, gl, cwd):
    env = {**os.environ, "MUJOCO_GL": gl}
    return subprocess.run([sys.executable, "-m", *argv], capture_output=True, text=True, timeout=120, env=env, cwd=cwd)


def test_an_invalid_mujoco_gl_is_one_line_on_every_command(tmp_path):
    pytest.importorskip("mujoco")
    small = ["--population", "4", "--generations", "2", "--steps", "10", "--quiet", "--task", "cheetah-dir"]
    commands = {
        "experiment": ["devcomp.experiment", "--treatment", "dc", "--out", "e", *small],
        "study run": [
            "devcomp.study",
            "run",
            "--treatments",
            "dc",
            "--envs",
            "1",
            "--seeds",
            "1",
            "--out",
            "s",
            *small,
        ],
        "analyze": ["devcomp.study", "analyze", os.path.join(STUDIES, "cheetah-dir-e2"), "--out", "a"],
    }
    for what, argv in commands.items():
        done = _run(argv, "bogus", tmp_path)
        assert done.returncode == 2, (what, done.stderr)
        error = done.stderr.strip()
        assert "\n" not in error, (what, error)
        assert "MUJOCO_GL='bogus' is not a value MuJoCo takes" in error and "unset it" in error, (what, error)
    assert not os.listdir(tmp_path)


def test_a_renderer_that_cannot_start_is_one_line_with_its_own_hint(tmp_path):
    pytest.importorskip("mujoco")
    run = tmp_path / "run"
    made = _run(
        [
            "devcomp.experiment",
            "--task",
            "cheetah-dir",
            "--treatment",
            "dc",
            "--population",
            "2",
            "--generations",
            "2",
            "--steps",
            "5",
            "--quiet",
            "--out",
            str(run),
        ],
        "egl",
        tmp_path,
    )
    assert made.returncode == 0, made.stderr
    # osmesa through the command's whole path; an empty value through the renderer alone (quicker)
    frames = "from devcomp.replay import render; import numpy as np; z = np.zeros((1, 9)); "
    frames += "render.frames('HalfCheetah-v5', {}, z, z)"
    cases = [
        ("osmesa", ["devcomp.replay", str(run), "--env", "0", "--out", str(tmp_path / "replay")], "OSMesa needs"),
        ("", ["-c", frames], "an empty MUJOCO_GL names no renderer"),
    ]
    for gl, argv, hint in cases:
        done = subprocess.run(
            [sys.executable, *(argv if argv[0] == "-c" else ["-m", *argv])],
            capture_output=True,
            text=True,
            timeout=120,
            env={**os.environ, "MUJOCO_GL": gl},
            cwd=tmp_path,
        )
        if done.returncode == 0:
            continue  # this machine has that renderer
        said = done.stderr.strip()
        error = said.splitlines()[-1]  # the command's one line; the renderer's RuntimeError
        assert "Exception ignored" not in said and "GLFWError" not in said, (gl, said)
        assert argv[0] == "-c" or (done.returncode == 2 and "\n" not in said), (gl, said)
        assert f"cannot render HalfCheetah-v5 headless with MUJOCO_GL={gl!r}" in error and hint in error, (gl, error)
        assert "libegl1" not in error, error


def test_analyze_names_another_tasks_runs_as_such_not_as_partial(tmp_path, capsys):
    import toy_task
    from devcomp import SimConfig, evolution
    from devcomp.study import model, run

    out, short = tmp_path / "s", SimConfig(steps=10)
    grid = model.Study(("dc",), (1,), (0, 1), 4, 2, sim=short, task=toy_task.TOY.name)
    run.prepare(grid, out)
    theirs, ours = grid.cells()
    evolution.run("dc", 1, 1, 4, 2, config=short, out=model.run_dir(out, ours), threads=1, task=grid.task)
    evolution.run("dc", 1, 0, 4, 2, config=short, out=model.run_dir(out, theirs), threads=1)  # the quadruped's
    argv = ["analyze", str(out), "--out", str(tmp_path / "report"), "--resamples", "100"]
    assert study_cli.main(argv) == 0
    text = (tmp_path / "report" / "report.md").read_text()
    assert "**1 of 2 finished** (0 partial, 0 not started, 1 of another task)" in text
    assert f"a run of other settings (task 'quadruped', the study's '{grid.task}')" in capsys.readouterr().err
    # with no finished run of its own: no "partial", and no rerun offered as what finishes them
    shutil.rmtree(model.run_dir(out, ours))
    assert study_cli.main(argv) == 1
    error = capsys.readouterr().err.strip().splitlines()[-1]
    assert "no finished run to analyze (1 new, 1 of another task); take the runs of another task" in error, error


def test_the_zero_controller_itself_is_no_specialist():
    """A specialist does worse in some world than not moving at all: below the zero controller's score
    in its worst world, not below the median over worlds (cheetah-dir's forward and backward are
    -x and +x, so the median, 0, would make the zero controller a specialist itself)."""
    pytest.importorskip("mujoco")
    from devcomp.analysis import forgetting
    from devcomp.analysis.results import Results
    from devcomp.report import markdown
    from devcomp.study import model

    where = os.path.join(STUDIES, "cheetah-dir-e2")
    s = model.load_study(where)
    s = dataclasses.replace(s, sim=dataclasses.replace(s.sim, steps=100))  # its worlds as they are, briefly
    results = Results(s, where, {}, {"finished": 0, "partial": 0, "new": 0}, [], [], ())
    zero = results.zero_controller
    assert results.specialist_line == min(zero.values()) < results.stand_still, (zero, results.stand_still)
    # the tables read the line by default, and the report says what it is
    assert "line = results.specialist_line if stand_still is None" in inspect.getsource(forgetting.runs_table)
    shown = markdown._specialist_line(results.specialist_line, results.stand_still)
    assert shown == f"{min(zero.values()):.4f}, the zero controller's score in its worst environment"
    assert markdown._specialist_line(0.1110507, 0.1110783) == "0.1111"  # the quadruped's at E = 4: as it was
