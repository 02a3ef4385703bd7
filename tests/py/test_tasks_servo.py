"""The MuJoCo tasks' servo and observation scaling (docs/tasks.md, "The motor" and "Observations"):
the C++ episode against a plain Python loop over mj_step, bit for bit; the zero controller stands;
the stored calibration is the script's; what a run records and how an old run reads."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from devcomp import evolution, runio, tasks
from devcomp.replay.champion import replay_champion, run_champion
from devcomp.sim import SimConfig
from devcomp.tasks.mujoco import ANT_DIR, ANT_DIR_FULL, CHEETAH_DIR

gym = pytest.importorskip("gymnasium", reason="the MuJoCo tasks need the tasks extra: pip install 'devcomp[tasks]'")
mujoco = pytest.importorskip("mujoco", reason="the MuJoCo tasks need the tasks extra: pip install 'devcomp[tasks]'")

ROOT = Path(__file__).resolve().parents[2]
STUDIES = ROOT / "docs" / "results" / "studies"
SERVO = SimConfig(steps=150, motor="servo", observations="scaled")


def sum_left_to_right(values) -> float:
    total = 0.0
    for v in values.tolist():
        total += v
    return total


def reference_episode(task, envs, env, base, target, config):
    """The episode in plain Python: Gymnasium's reset, the network on the scaled observation and
    the cue, the servo before every mj_step, and the task's reward, in the core's order."""
    simulator = task._simulate()
    model, body = simulator.model, task.body
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    data.qpos[:] = simulator.init_qpos
    data.qvel[:] = simulator.init_qvel
    mujoco.mj_forward(model, data)
    motor, observations = tasks.mujoco.settings(config)
    servos = simulator.servos(task)
    centre, scale = task.observation_scaling() if observations == "scaled" else (None, None)
    cue = np.array(task.cue(envs, env))
    direction = task.directions[env]
    weights = task.weight_schedule(envs, base, target, config)
    m = np.zeros(model.nu)
    rewards, controls = [], []
    for t in range(config.steps):
        o = np.concatenate(
            [
                data.qpos[body.observed_qpos_from :],
                np.clip(data.qvel, -body.observed_qvel_limit, body.observed_qvel_limit),
            ]
        )
        if centre is not None:
            o = np.array([min(max((x - c) / s, -1.0), 1.0) for x, c, s in zip(o, centre, scale)])
        s = np.concatenate([o, cue])
        # the network in the core's order: each motor's sum left to right, libm's tanh
        w = weights[t]
        m = np.array([math.tanh(m[o] + config.tau * sum_left_to_right(w[:, o] * s)) for o in range(model.nu)])
        before = data.xpos[body.velocity_body or 0, :2].copy(), float(data.qpos[body.velocity_qpos])
        squares = 0.0
        if motor == "servo":
            targets = [
                v.rest + x * (v.high - v.rest) if x >= 0 else v.rest + x * (v.rest - v.low) for v, x in zip(servos, m)
            ]
            for _ in range(simulator.frame_skip):
                for i, v in enumerate(servos):
                    control = v.kp * (targets[i] - data.qpos[v.qpos]) - v.kd * data.qvel[v.dof]
                    data.ctrl[i] = min(max(control, v.ctrl_low), v.ctrl_high)
                squares += float(np.sum(np.square(data.ctrl)))
                controls.append(data.ctrl.copy())
                mujoco.mj_step(model, data)
            ctrl_cost = body.ctrl_cost_weight * (squares / simulator.frame_skip)
        else:
            data.ctrl[:] = m
            for _ in range(simulator.frame_skip):
                controls.append(data.ctrl.copy())
                mujoco.mj_step(model, data)
            ctrl_cost = body.ctrl_cost_weight * float(np.sum(np.square(m)))
        # the task's terms in Gymnasium's order: (velocity + healthy) - (control + contact)
        if body.velocity_body is None:
            velocity = direction.sign * ((data.qpos[body.velocity_qpos] - before[1]) / simulator.dt)
        else:
            moved = data.xpos[body.velocity_body, direction.axis] - before[0][direction.axis]
            velocity = direction.sign * (moved / simulator.dt)
        state = np.concatenate([data.qpos, data.qvel])
        healthy = not body.healthy_finite or bool(np.isfinite(state).all())
        for r in body.healthy_ranges:
            x = state[r.first : r.first + r.count]
            healthy = healthy and bool(np.all((r.low < x) & (x < r.high) if r.strict else (r.low <= x) & (x <= r.high)))
        rewards_ = velocity
        if body.healthy_finite or body.healthy_ranges:
            rewards_ = rewards_ + (body.healthy_reward if healthy else 0.0)
        costs = ctrl_cost
        if body.contact_cost_weight:
            mujoco.mj_rnePostConstraint(model, data)
            clipped = np.clip(data.cfrc_ext, *body.contact_force_range)
            costs = costs + body.contact_cost_weight * float(np.sum(np.square(clipped)))
        rewards.append(rewards_ - costs)
        if not healthy and body.terminate_when_unhealthy:
            break
    return np.array(rewards), np.array(controls)


@pytest.mark.parametrize(
    "task, envs, env, config",
    [
        (CHEETAH_DIR, 2, 1, SERVO),
        (ANT_DIR, 4, 2, SERVO),
        (ANT_DIR_FULL, 2, 1, SERVO),
        (CHEETAH_DIR, 2, 0, SimConfig(steps=60, motor="servo", observations="raw")),
        (ANT_DIR, 2, 0, SimConfig(steps=60, motor="torque", observations="scaled", schedule="sigmoid")),
    ],
    ids=lambda p: getattr(p, "name", None) or (f"{p.motor}-{p.observations}" if isinstance(p, SimConfig) else str(p)),
)
def test_the_servo_episode_equals_a_plain_python_loop_to_the_bit(task, envs, env, config):
    rng = np.random.default_rng(40 + env)
    base, target = np.clip(rng.standard_normal((2,) + task.shape(envs)), -1, 1)
    replay = task.replay(envs, base, target, env, config)
    assert replay.fault is None
    expected, controls = reference_episode(task, envs, env, base, target, config)
    np.testing.assert_array_equal(replay.arrays["rewards"], expected)
    np.testing.assert_array_equal(replay.arrays["controls"].reshape(controls.shape), controls)
    assert replay.fitness == sum(expected.tolist())
    assert task.evaluate_batch(envs, base[None], target[None], env, config, threads=1).fitness[0] == replay.fitness
    sensed = replay.arrays["sensors"][:, : task.body.observations]
    if config.observations == "scaled":
        assert np.abs(sensed).max() <= 1.0


def test_the_zero_controller_stands_in_every_direction_under_the_servo():
    config = SimConfig(motor="servo", observations="scaled")
    zero = np.zeros((4,) + ANT_DIR.shape(4))
    model = ANT_DIR._simulate().model
    joints = model.actuator_trnid[:, 0]
    # the pose it starts in, each joint put inside its range (the ankles start outside theirs)
    rest = np.array(ANT_DIR._simulate().init_qpos)[model.jnt_qposadr[joints]]
    rest = np.clip(rest, model.jnt_range[joints, 0], model.jnt_range[joints, 1])
    for e in range(4):
        replay = ANT_DIR.replay(4, zero[e], None, e, config)
        assert replay.steps == 1000  # healthy all the way
        # and it holds that pose once the ankles have reached their ranges (the torque model: 0.4 off)
        angles = replay.arrays["qpos"][50:, model.jnt_qposadr[joints]]
        assert np.abs(angles - rest).max() < 1e-3
    baseline = ANT_DIR.baseline(4, config)
    assert (baseline > 900).all()
    # the cheetah holds its pose: it barely moves either way
    cheetah = CHEETAH_DIR.replay(2, np.zeros(CHEETAH_DIR.shape(2)), None, 0, config)
    assert np.abs(cheetah.arrays["qpos"][:, 0]).max() < 0.5


def test_the_stored_observation_calibration_is_the_scripts():
    spec = importlib.util.spec_from_file_location("calibrate_tasks", ROOT / "scripts" / "calibrate_tasks.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["--check"]) == 0
    # and the check can fail: a calibration of other genomes differs
    assert script.calibrate("cheetah-dir", genomes=2, steps=50) != (
        CHEETAH_DIR.body.observation_mean,
        CHEETAH_DIR.body.observation_sd,
    )
    assert ANT_DIR_FULL.body.observation_mean == ANT_DIR.body.observation_mean


def test_settings_a_task_cannot_apply_are_refused():
    with pytest.raises(ValueError, match=r"task quadruped does not take SimConfig.motor; the fields it takes"):
        tasks.get("quadruped").check_config(SimConfig(motor="servo"))
    with pytest.raises(
        ValueError, match=r"SimConfig.motor must be one of \('servo', 'torque'\) or None, got 'position'"
    ):
        SimConfig(motor="position")
    with pytest.raises(ValueError, match="task cheetah-dir does not take SimConfig.dt"):
        CHEETAH_DIR.check_config(SimConfig(dt=0.01, motor="servo"))


def test_a_new_mujoco_run_records_its_settings_and_only_the_fields_it_uses(tmp_path):
    new = CHEETAH_DIR.new_run_config(SimConfig(steps=30))
    result = evolution.run("dc", 2, 0, 4, 2, task="cheetah-dir", config=new, out=tmp_path / "run")
    sim = json.loads((tmp_path / "run" / "config.json").read_text())["sim"]
    assert sim == {"steps": 30, "tau": 0.3, "motor": "servo", "observations": "scaled", "faults": "rank-last"}
    assert runio.read_config(tmp_path / "run").sim == SimConfig(
        steps=30, motor="servo", observations="scaled", faults="rank-last"
    )
    assert SimConfig(**sim).to_dict() == sim
    # no config is the task's settings for a new run; a config that states none is torque, raw
    assert evolution.run("control", 2, 0, 4, 1, task="cheetah-dir").config["sim"]["motor"] == "servo"
    assert "motor" not in evolution.run("dc", 2, 0, 4, 2, task="cheetah-dir", config=SimConfig(steps=20)).config["sim"]
    # the quadruped's run records its body as always, and no motor
    assert "motor" not in evolution.run("dc", 2, 0, 4, 2, config=SimConfig(steps=20)).config["sim"]
    assert result.config["sim"] == sim


@pytest.mark.parametrize(
    "study, run, resume",
    [
        ("cheetah-dir-e2", "dc-E2-seed0", True),
        ("ant-dir-e4", "control-E4-seed1", True),
        ("ant-dir-full-e4", "dc-E4-seed0", False),
    ],
)
def test_a_run_made_before_the_servo_reads_as_torque_replays_and_resumes(tmp_path, study, run, resume):
    copy = tmp_path / run
    shutil.copytree(STUDIES / study / "runs" / run, copy)
    config = runio.read_config(copy)
    assert "motor" not in config.raw["sim"] and "dt" in config.raw["sim"]
    assert tasks.mujoco.settings(config.sim) == ("torque", "raw")
    assert config.identity()["sim"] == config.raw["sim"]  # what its checkpoint was written with
    replay_champion(run_champion(copy))  # raises unless every fitness is the recorded one, to the bit
    if resume:  # one more generation from its checkpoint, whose identity must match
        evolution.resume(copy, generations=config.budget + 2)
        assert runio.read_config(copy).raw["sim"] == config.raw["sim"]
        assert len(runio.read_table(copy)) == config.treatment.generations(config.budget + 2) > config.generations


def hopper_module(folder: Path) -> Path:
    """docs/extending.md's my_bodies.py, written into `folder`."""
    page = (ROOT / "docs" / "extending.md").read_text()
    (block,) = [b for b in re.findall(r"^```python\n(.*?)^```", page, flags=re.M | re.S) if '"hopper-dir"' in b]
    (folder / "my_bodies.py").write_text(block)
    return folder / "my_bodies.py"


@pytest.fixture
def hopper(tmp_path):
    spec = importlib.util.spec_from_file_location("my_bodies", hopper_module(tmp_path))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    yield module.HOPPER_DIR
    tasks.unregister("hopper-dir")


def test_a_third_body_of_a_users_module_equals_a_plain_python_loop_to_the_bit(hopper):
    config = hopper.new_run_config(SimConfig(steps=200))
    assert (config.motor, config.observations) == ("servo", "raw")  # no calibration in the module
    rng = np.random.default_rng(50)
    for env in (0, 1):
        base, target = np.clip(rng.standard_normal((2,) + hopper.shape(2)), -1, 1) * 0.5
        replay = hopper.replay(2, base, target, env, config)
        expected, controls = reference_episode(hopper, 2, env, base, target, config)
        np.testing.assert_array_equal(replay.arrays["rewards"], expected)
        np.testing.assert_array_equal(replay.arrays["controls"].reshape(controls.shape), controls)
    with pytest.raises(ValueError, match="task hopper-dir has no observation calibration"):
        hopper.check_config(SimConfig(motor="servo", observations="scaled"))


def test_a_third_body_runs_through_experiment_study_and_replay(tmp_path):
    hopper_module(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}

    def command(*argv):
        done = subprocess.run([sys.executable, "-m", *argv], cwd=tmp_path, env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr[-2000:]
        return done.stdout

    small = ["--population", "4", "--generations", "2", "--steps", "60"]
    command("devcomp.experiment", "--plugin", "my_bodies", "--task", "hopper-dir", "--treatment", "dc", "--envs", "2",
            *small, "--out", "runs/hopper")  # fmt: skip
    config = json.loads((tmp_path / "runs" / "hopper" / "config.json").read_text())
    assert config["task"] == "hopper-dir" and config["plugins"] == ["my_bodies"]
    assert config["sim"] == {"steps": 60, "tau": 0.3, "motor": "servo", "observations": "raw", "faults": "rank-last"}
    command("devcomp.replay", "runs/hopper", "--no-animation")  # exits 1 unless it reproduces the record
    assert sorted(p.name for p in (tmp_path / "runs" / "hopper" / "replay").glob("*.png"))
    command("devcomp.study", "run", "--plugin", "my_bodies", "--task", "hopper-dir", "--preset", "tiny",
            "--steps", "20", "--out", "studies/hopper")  # fmt: skip
    study = json.loads((tmp_path / "studies" / "hopper" / "study.json").read_text())
    assert study["task"] == "hopper-dir" and study["sim"]["motor"] == "servo"


@pytest.mark.parametrize("study", ["cheetah-dir-e2", "ant-dir-e4", "ant-dir-full-e4"])
def test_a_study_made_before_the_servo_reads_as_it_was_written(study):
    """What its report is made of reads as when it was written (study analyze on copies of the
    three studies regenerates every report file byte for byte: docs/tasks.md)."""
    from devcomp.study.model import load_study

    written = json.loads((STUDIES / study / "study.json").read_text())
    loaded = load_study(STUDIES / study)
    assert loaded.sim.to_dict() == written["sim"] and "motor" not in written["sim"]
    assert tasks.mujoco.settings(loaded.sim) == ("torque", "raw")
    task = tasks.get(loaded.task)
    envs = max(loaded.envs)
    zero = ", ".join(f"{e} {x:.4f}" for e, x in zip(task.env_names, task.baseline(envs, loaded.sim)))
    assert zero in (STUDIES / study / "report" / "report.md").read_text()  # its standing-still line


def test_motor_and_observations_are_flags_of_the_command_lines(tmp_path):
    def command(*argv):
        return subprocess.run([sys.executable, "-m", *argv], cwd=tmp_path, capture_output=True, text=True)

    small = ["--envs", "2", "--population", "2", "--generations", "1", "--steps", "20", "--quiet"]
    done = command("devcomp.experiment", "--task", "cheetah-dir", "--treatment", "control", *small,
                   "--motor", "torque", "--observations", "raw", "--out", "run")  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    sim = json.loads((tmp_path / "run" / "config.json").read_text())["sim"]
    assert (sim["motor"], sim["observations"]) == ("torque", "raw")
    done = command("devcomp.study", "run", "--out", "study", "--task", "cheetah-dir", "--treatments", "control",
                   "--seeds", "1", *small, "--motor", "torque")  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    sim = json.loads((tmp_path / "study" / "study.json").read_text())["sim"]
    assert (sim["motor"], sim["observations"]) == ("torque", "scaled")
    # the quadruped's motor is the published servo: the flag is refused in one line, naming the field
    done = command("devcomp.experiment", "--treatment", "control", *small, "--motor", "servo", "--out", "q")
    assert done.returncode == 2 and "does not take SimConfig.motor" in done.stderr.splitlines()[-1]
    assert not (tmp_path / "q").exists()
