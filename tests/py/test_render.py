"""devcomp.replay.render: a MuJoCo body's recorded states drawn headless by Gymnasium's renderer, and
written as a GIF; with the MuJoCo tasks installed, a replay that renders its champion.

A frame's pixel variance says little (MuJoCo's checkered floor alone gives about 12000), so the
body is found by what changes: bending one joint, with the body's root where it was, must change
the picture (the leg, and the view a little as the tracking camera follows the centre of mass),
and not all of it (the sky stays)."""

import ctypes.util
import os

import numpy as np
import pytest
from PIL import Image

from devcomp import SimConfig, evolution, replay, tasks
from devcomp.cli import replay as replay_cli
from devcomp.replay import render

gymnasium = pytest.importorskip("gymnasium", reason="Gymnasium is not installed (pip install 'devcomp[tasks]')")
mujoco = pytest.importorskip("mujoco", reason="MuJoCo is not installed (pip install 'devcomp[tasks]')")
if mujoco.get_mju_user_warning() is None:  # this file's own environments warn too: no MUJOCO_LOG.TXT
    mujoco.set_mju_user_warning(render.WARNINGS.append)

HEADLESS = os.environ.get("MUJOCO_GL", "egl") != "egl" or ctypes.util.find_library("EGL") is not None
pytestmark = pytest.mark.skipif(
    not HEADLESS, reason=f"no libEGL for headless rendering (Debian: {render.EGL_PACKAGES})"
)
CHEETAH = ("HalfCheetah-v5", {"reset_noise_scale": 0.0})


def _reset_state(env_id, kwargs):
    env = gymnasium.make(env_id, **kwargs)
    env.reset(seed=0)
    qpos, qvel = env.unwrapped.data.qpos.copy(), env.unwrapped.data.qvel.copy()
    env.close()
    return qpos, qvel


def test_a_rendered_frame_shows_the_body_and_changes_when_it_moves(tmp_path):
    qpos, qvel = _reset_state(*CHEETAH)
    bent = qpos.copy()
    bent[3] += 0.8  # the back thigh; the root stays
    pictures = render.frames(
        *CHEETAH, np.stack([qpos, bent, qpos]), np.stack([qvel] * 3), every=1, width=160, height=120
    )
    assert len(pictures) == 3 and pictures[0].shape == (120, 160, 3) and pictures[0].dtype == np.uint8
    assert pictures[0].std() > 10  # not blank
    assert np.array_equal(pictures[0], pictures[2])  # a state is drawn the same every time
    changed = np.any(pictures[0] != pictures[1], axis=2)
    assert 0.002 < changed.mean() < 0.5 and not changed[:10].any()  # the leg moved, the sky did not
    # every k-th step, as the quadruped's animation
    assert len(render.frames(*CHEETAH, np.stack([qpos] * 7), np.stack([qvel] * 7), every=3, width=32, height=24)) == 3
    gif = render.write_gif(pictures, tmp_path / "body.gif", fps=5)
    with Image.open(gif) as image:
        assert image.n_frames == 3 and image.size == (160, 120)


def test_a_recording_of_the_wrong_body_is_refused():
    qpos, qvel = _reset_state(*CHEETAH)
    with pytest.raises(ValueError, match="Ant-v5 has nq = 15 and nv = 14, the recording 9 and 9"):
        render.frames("Ant-v5", {"reset_noise_scale": 0.0}, qpos[None], qvel[None])


def test_a_task_without_a_mujoco_body_has_nothing_to_render():
    assert render.gymnasium_environment(tasks.get(tasks.DEFAULT)) is None


@pytest.mark.skipif("cheetah-dir" not in tasks.names(), reason="the MuJoCo tasks are not in this build")
def test_replay_of_a_cheetah_run_renders_its_champion(tmp_path, capsys):
    run_dir = tmp_path / "run"
    evolution.run(
        "dc",
        2,
        seed=1,
        population=4,
        generations=2,
        config=SimConfig(steps=30),
        threads=1,
        out=run_dir,
        task="cheetah-dir",
    )
    out = tmp_path / "replay"
    assert replay_cli.main([str(run_dir), "--out", str(out), "--every", "10"]) == 0
    assert "= recorded" in capsys.readouterr().out
    with Image.open(out / "walk-forward.gif") as image:
        assert image.n_frames == 3  # steps 0, 10 and 20
        first, last = np.array(image.convert("RGB")), None
        image.seek(image.n_frames - 1)
        last = np.array(image.convert("RGB"))
    assert first.std() > 10 and not np.array_equal(first, last)
    assert (out / "trajectories.png").is_file() and (out / "timeseries-backward-developing.png").is_file()
    # a developing simulation shows its weights as the core ran them: the base at step 0, the target at the end
    champion = replay.run_champion(run_dir)
    developing = [r for r in replay.replay_champion(champion) if r.developmental][0]
    t = champion.treatment
    sim = t.simulations[t.developing_simulation[developing.env]]
    assert developing.weights.shape == (30, *t.sheet_shape)
    assert np.array_equal(developing.weights[0], champion.genome[sim["base"]])
    assert np.array_equal(developing.weights[-1], champion.genome[sim["target"]])


@pytest.mark.skipif("cheetah-dir" not in tasks.names(), reason="the MuJoCo tasks are not in this build")
def test_a_cheetah_study_analyzes_with_its_own_baseline_on_axes_that_show_it(tmp_path):
    from devcomp import report
    from devcomp.study import Study, run_study

    sim = SimConfig(steps=30)
    s = Study(("dc", "control"), (2,), (0, 1), population=4, generations=4, sim=sim, task="cheetah-dir")
    assert not run_study(s, tmp_path / "study", workers=1).failed
    out = report.analyze(tmp_path / "study", resamples=100)
    text = (out / "report.md").read_text()
    forward, backward = tasks.get("cheetah-dir").baseline(2, sim)
    assert forward < 0 < backward  # a zero controller drifts a little, and so scores below zero going forward
    assert f"forward {forward:.4f}, backward {backward:.4f}" in text and "paper: median min" not in text
    assert "Fitness on a linear axis" in text and (out / "best-dc-E2.png").is_file()


@pytest.mark.skipif("ant-dir" not in tasks.names(), reason="the MuJoCo tasks are not in this build")
def test_ant_dir_at_four_environments_runs_analyzes_and_replays_from_the_command_lines(tmp_path, capsys):
    from devcomp.cli import experiment, study as study_cli

    run_dir = tmp_path / "run"
    argv = ["--task", "ant-dir", "--treatment", "dc", "--envs", "4", "--population", "4", "--generations", "2"]
    assert experiment.main(argv + ["--steps", "30", "--out", str(run_dir), "--quiet"]) == 0
    assert "task ant-dir: dc, E=4 (+x, -x, +y, -y)" in capsys.readouterr().out
    out = tmp_path / "replay"
    assert replay_cli.main([str(run_dir), "--out", str(out), "--every", "5", "--env", "3", "--animate", "3"]) == 0
    assert capsys.readouterr().out.count("= recorded") == 2  # -y, static and developing
    with Image.open(out / "walk--y.gif") as image:
        frames = image.n_frames
        first = np.array(image.convert("RGB"))
        image.seek(frames - 1)
        last = np.array(image.convert("RGB"))
    assert first.std() > 10 and (frames == 1 or not np.array_equal(first, last))
    study = tmp_path / "study"
    grid = ["--task", "ant-dir", "--treatments", "dc", "control", "--envs", "4", "--seeds", "1"]
    small = ["--population", "4", "--generations", "2", "--steps", "20", "--workers", "1", "--quiet"]
    assert study_cli.main(["run", "--out", str(study), *grid, *small]) == 0
    assert study_cli.main(["analyze", str(study), "--resamples", "100"]) == 0
    text = (study / "report" / "report.md").read_text()
    assert "ant-dir" in text and "+x" in text and "paper: median min" not in text
