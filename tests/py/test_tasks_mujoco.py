"""The MuJoCo tasks (devcomp.tasks.mujoco): the C++ episode against a plain Gymnasium loop, bit for
bit; determinism across processes and thread counts; the cue; the zero controller's baseline; faults;
bad input. Short episodes (SimConfig(steps=...)) keep it quick; the baselines run 1000 steps once."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from devcomp import tasks
from devcomp.sim import SimConfig
from devcomp.tasks.mujoco import ANT_DIR, ANT_DIR_FULL, CHEETAH_DIR, MujocoTask

gym = pytest.importorskip("gymnasium", reason="the MuJoCo tasks need the tasks extra: pip install 'devcomp[tasks]'")
mujoco = pytest.importorskip("mujoco", reason="the MuJoCo tasks need the tasks extra: pip install 'devcomp[tasks]'")

SHORT = SimConfig(steps=120)


def sheets(task, envs, seed, n=1, scale=1.0):
    """n random (base, target) pairs of the task's shape at E = envs, weights in [-scale, scale]."""
    rng = np.random.default_rng(seed)
    shape = (n,) + task.shape(envs)
    return rng.uniform(-scale, scale, size=shape), rng.uniform(-scale, scale, size=shape)


def gymnasium_rewards(task, envs, env, actions):
    """Per-step rewards of env.step over `actions` in a plain Gymnasium loop, for the task's
    environment `env`, and the observations; stops where Gymnasium says the episode ends."""
    direction = task.directions[env]
    kwargs = dict(task.body.make_kwargs)
    if task is CHEETAH_DIR:
        kwargs["forward_reward_weight"] = direction.sign
    g = gym.make(task.body.env_id, reset_noise_scale=0.0, **kwargs)
    g.reset(seed=0)
    rewards, observations = [], []
    for action in actions:
        observation, reward, terminated, _, info = g.step(action)
        if task in (ANT_DIR, ANT_DIR_FULL):
            # Gymnasium's own reward goes +x; another direction from its info, in its order of operations
            velocity = direction.sign * (info["x_velocity"] if direction.axis == 0 else info["y_velocity"])
            reward = (velocity + info["reward_survive"]) - ((-info["reward_ctrl"]) + (-info["reward_contact"]))
        rewards.append(float(reward))
        observations.append(observation)
        if terminated:
            break
    g.close()
    return np.array(rewards), np.array(observations)


@pytest.mark.parametrize(
    "task, envs, env, scale",
    [
        (CHEETAH_DIR, 2, 0, 1.0),
        (CHEETAH_DIR, 2, 1, 1.0),
        (ANT_DIR, 2, 1, 0.3),
        (ANT_DIR, 4, 0, 1.0),
        (ANT_DIR, 4, 2, 0.3),
        (ANT_DIR, 4, 3, 0.3),
        (ANT_DIR_FULL, 4, 1, 1.0),
    ],
    ids=lambda p: getattr(p, "name", str(p)),
)
def test_fitness_equals_a_plain_gymnasium_loop_to_the_bit(task, envs, env, scale):
    base, target = sheets(task, envs, seed=10 + env, scale=scale)
    replay = task.replay(envs, base[0], target[0], env, SHORT)
    assert replay.fault is None
    rewards, observations = gymnasium_rewards(task, envs, env, replay.arrays["motors"])
    assert replay.steps == len(rewards)  # the same termination step, or the full episode
    np.testing.assert_array_equal(replay.arrays["rewards"], rewards)
    # each step senses the observation Gymnasium returned after the step before
    obs = task.body.observations
    np.testing.assert_array_equal(replay.arrays["sensors"][1:, :obs], observations[:-1])
    assert replay.fitness == sum(rewards.tolist())  # Python's left-to-right sum of the rewards
    batch = task.evaluate_batch(envs, base, target, env, SHORT, threads=1)
    assert batch.fitness[0] == replay.fitness and not batch.faults[0]


def test_ant_episodes_end_when_unhealthy():
    base, target = sheets(ANT_DIR, 2, seed=3)
    replay = ANT_DIR.replay(2, base[0], target[0], 0, SimConfig(steps=300))
    assert replay.fault is None and replay.steps < 300
    z = replay.arrays["qpos"][:, 2]
    assert (0.2 <= z).all() and (z <= 1.0).all()  # healthy at every sensing time, so the last step fell


def test_ant_dir_full_episodes_go_on_after_a_fall_with_no_healthy_reward():
    base, target = sheets(ANT_DIR, 2, seed=3)
    falls = ANT_DIR.replay(2, base[0], target[0], 0, SimConfig(steps=300))
    full = ANT_DIR_FULL.replay(2, base[0], target[0], 0, SimConfig(steps=300))
    assert falls.steps < full.steps == 300
    # the same episode up to the fall, then the steps after it go on being scored
    np.testing.assert_array_equal(full.arrays["rewards"][: falls.steps], falls.arrays["rewards"])
    z = full.arrays["qpos"][:, 2]
    assert ((z < 0.2) | (z > 1.0)).any()


def test_cheetah_episodes_never_end_early():
    base, target = sheets(CHEETAH_DIR, 2, seed=4)
    assert CHEETAH_DIR.replay(2, base[0], target[0], 1, SHORT).steps == SHORT.steps


@pytest.mark.parametrize("task", [CHEETAH_DIR, ANT_DIR], ids=lambda t: t.name)
def test_batch_is_bit_identical_for_any_thread_count_and_schedule(task):
    envs = task.max_envs
    bases, targets = sheets(task, envs, seed=5, n=7, scale=0.4)
    env = np.arange(7) % envs
    for config in (SHORT, SimConfig(steps=80, schedule="sigmoid"), SimConfig(steps=80, schedule="step", onset=0.3)):
        one = task.evaluate_batch(envs, bases, targets, env, config, threads=1)
        for threads in (2, 3):
            other = task.evaluate_batch(envs, bases, targets, env, config, threads=threads)
            np.testing.assert_array_equal(one.fitness, other.fitness)
            np.testing.assert_array_equal(one.faults, other.faults)
        singles = [task.replay(envs, b, t, int(e), config).fitness for b, t, e in zip(bases, targets, env)]
        np.testing.assert_array_equal(one.fitness, singles)
    timings = np.random.default_rng(6).uniform(0, 1, size=bases.shape)
    timed = SimConfig(steps=80, schedule="timed")
    one = task.evaluate_batch(envs, bases, targets, env, timed, threads=1, timings=timings)
    np.testing.assert_array_equal(
        one.fitness, task.evaluate_batch(envs, bases, targets, env, timed, 2, timings).fitness
    )


def test_reproducible_across_processes():
    script = textwrap.dedent(
        """
        import json, sys
        import numpy as np
        from devcomp import tasks
        from devcomp.sim import SimConfig
        out = {}
        for name, envs in (("cheetah-dir", 2), ("ant-dir", 4)):
            task = tasks.get(name)
            rng = np.random.default_rng(7)
            shape = (4,) + task.shape(envs)
            bases, targets = rng.uniform(-0.4, 0.4, size=shape), rng.uniform(-0.4, 0.4, size=shape)
            fitness = task.evaluate_batch(envs, bases, targets, np.arange(4) % envs, SimConfig(steps=100), threads=2)
            out[name] = [float(f).hex() for f in fitness.fitness]
        json.dump(out, sys.stdout)
        """
    )
    runs = [json.loads(subprocess.run([sys.executable, "-c", script], check=True, capture_output=True).stdout)]
    runs.append(json.loads(subprocess.run([sys.executable, "-c", script], check=True, capture_output=True).stdout))
    assert runs[0] == runs[1]
    for name, envs in (("cheetah-dir", 2), ("ant-dir", 4)):
        task = tasks.get(name)
        rng = np.random.default_rng(7)
        shape = (4,) + task.shape(envs)
        bases, targets = rng.uniform(-0.4, 0.4, size=shape), rng.uniform(-0.4, 0.4, size=shape)
        here = task.evaluate_batch(envs, bases, targets, np.arange(4) % envs, SimConfig(steps=100), threads=1)
        assert [float(f).hex() for f in here.fitness] == runs[0][name]


def test_a_pickled_task_makes_its_own_environment_and_gives_the_same_numbers():
    bases, targets = sheets(CHEETAH_DIR, 2, seed=8, n=2)
    before = CHEETAH_DIR.evaluate_batch(2, bases, targets, [0, 1], SHORT).fitness
    copy = pickle.loads(pickle.dumps(CHEETAH_DIR))
    assert copy._simulator is None
    np.testing.assert_array_equal(copy.evaluate_batch(2, bases, targets, [0, 1], SHORT).fitness, before)


@pytest.mark.parametrize(
    "task, envs, cues",
    [
        (CHEETAH_DIR, 2, [(1.0,), (-1.0,)]),
        (ANT_DIR, 1, [(1.0,)]),
        (ANT_DIR, 2, [(1.0,), (-1.0,)]),
        (ANT_DIR, 3, [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0)]),
        (ANT_DIR, 4, [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)]),
    ],
    ids=str,
)
def test_the_cue_tells_the_environments_apart(task, envs, cues):
    assert task.shape(envs) == (task.body.observations + len(cues[0]), task.body.actuators)
    base, target = sheets(task, envs, seed=9, scale=0.3)
    fitness = []
    for env, cue in enumerate(cues):
        replay = task.replay(envs, base[0], target[0], env, SimConfig(steps=40))
        np.testing.assert_array_equal(
            replay.arrays["sensors"][:, task.body.observations :], np.tile(cue, (replay.steps, 1))
        )
        fitness.append(replay.fitness)
    assert len(set(fitness)) == len(cues)  # the same genome scores differently in each environment


def test_the_zero_controller_scores_the_baseline():
    assert CHEETAH_DIR.baseline(2, SimConfig()).tolist() == [-0.24637265958603155, 0.24637265958603155]
    ant = ANT_DIR.baseline(4, SimConfig())
    assert ant.tolist() == [993.1369644847209, 993.1369644847086, 993.1369644847088, 993.1369644847208]


class BadlyGearedCheetah(MujocoTask):
    """HalfCheetah with 30 times its motors' gear: strong actions blow the simulation up after a while."""

    def make_environment(self):
        env = super().make_environment()
        env.unwrapped.model.actuator_gear[:, 0] *= 30.0
        return env


def test_a_simulation_driven_unstable_counts_a_fault():
    task = BadlyGearedCheetah("unstable-cheetah", "test", CHEETAH_DIR.body, CHEETAH_DIR.directions)
    config = SimConfig(steps=200)
    bases, targets = sheets(task, 2, seed=11, n=5)
    bases[4] = targets[4] = 0.0  # no force: stays sound
    env = [0, 1, 0, 1, 0]
    result = task.evaluate_batch(2, bases, targets, env, config, threads=2)
    assert result.faults.tolist() == [True, False, True, True, False]
    for k in (0, 2, 3):
        replay = task.replay(2, bases[k], targets[k], env[k], config)
        # MuJoCo reset the cheetah part-way: the steps before the fault are scored, that step is not
        assert replay.fault is not None and "mjWARN_BAD" in replay.fault and f"step {replay.steps} " in replay.fault
        assert 0 < replay.steps < config.steps and len(replay.arrays["rewards"]) == replay.steps
        assert replay.fitness == sum(replay.arrays["rewards"].tolist()) == result.fitness[k]
    assert task.replay(2, bases[1], targets[1], 1, config).steps == config.steps
    # the healthy task's own model is untouched
    assert not CHEETAH_DIR.evaluate_batch(2, bases[:4], targets[:4], env[:4], config).faults.any()


C = CHEETAH_DIR.evaluate_batch
ZERO = np.zeros((1, 18, 6))


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: C(2, np.zeros((2, 5, 8)), None, 0, SHORT), r"bases must have shape \(N, 18, 6\), got \(2, 5, 8\)"),
        (lambda: ANT_DIR.evaluate_batch(3, np.zeros((1, 28, 8)), None, 0, SHORT), r"\(N, 29, 8\), got \(1, 28, 8\)"),
        (lambda: C(2, ZERO, np.zeros((2, 18, 6)), 0, SHORT), r"targets must have shape \(1, 18, 6\)"),
        (lambda: C(2, ZERO + 1.5, None, 0, SHORT), r"bases\[0\]\[0, 0\] = 1.5 is outside \[-1, 1\]"),
        (lambda: C(2, ZERO + np.nan, None, 0, SHORT), r"bases\[0\]\[0, 0\] = nan is NaN"),
        (
            lambda: C(2, np.zeros((2, 18, 6)), None, [0, 2], SHORT),
            r"envs\[1\] = 2 is not an environment of cheetah-dir at E = 2 \(0 forward, 1 backward\)",
        ),
        (lambda: ANT_DIR.replay(2, np.zeros((28, 8)), None, 3, SHORT), r"env = 3 is not an environment of ant-dir"),
        (lambda: C(2, ZERO, None, 0.5, SHORT), r"envs must be an integer environment index 0..1, got 0.5"),
        (lambda: CHEETAH_DIR.shape(3), r"task cheetah-dir has E = 1 to 2 environments, got 3"),
        (lambda: ANT_DIR.shape(0), r"task ant-dir has E = 1 to 4 environments, got 0"),
        (lambda: C(2, ZERO, None, 0, SimConfig(dt=0.01)), r"task cheetah-dir does not take SimConfig.dt"),
        (lambda: C(2, ZERO, None, 0, SHORT, timings=ZERO), r"timings is only for schedule 'timed'"),
        (lambda: C(2, ZERO, None, 0, SimConfig(schedule="timed")), r"schedule 'timed' needs timings: the 18x6 onsets"),
        (lambda: C(2, ZERO, None, 0, SHORT, threads=0), r"threads = 0 must be at least 1"),
    ],
)
def test_bad_input_is_a_one_line_error(call, message):
    with pytest.raises(ValueError, match=message) as error:
        call()
    assert "\n" not in str(error.value)


def test_without_gymnasium_the_tasks_say_how_to_install():
    script = textwrap.dedent(
        """
        import sys
        sys.modules["gymnasium"] = None  # as if it were not installed
        import numpy as np
        from devcomp import sim, tasks
        task = tasks.get("ant-dir")
        print(task.shape(4))
        for call in (task.check_available, lambda: task.evaluate_batch(2, np.zeros((1, 28, 8)), None, 0, None),
                     lambda: task.baseline(2, sim.SimConfig())):
            try:
                call()
            except tasks.TaskUnavailable as error:
                print(error)
        print(tasks.get("quadruped").baseline(1, sim.SimConfig(steps=10)))
        """
    )
    out = subprocess.run([sys.executable, "-c", script], check=True, capture_output=True, text=True).stdout.splitlines()
    assert out[0] == "(29, 8)"
    unavailable = "task ant-dir needs Gymnasium with MuJoCo (gymnasium is missing): pip install 'devcomp[tasks]'"
    assert out[1:4] == [unavailable] * 3
    assert len(out) == 5


def test_no_mujoco_log_file_is_written(tmp_path):
    script = "from devcomp import tasks; tasks.get('cheetah-dir').check_available()"
    subprocess.run([sys.executable, "-c", script], check=True, cwd=tmp_path, capture_output=True)
    assert list(tmp_path.iterdir()) == []


def test_the_tasks_are_registered_with_what_they_take():
    assert {"cheetah-dir", "ant-dir", "ant-dir-full"} <= set(tasks.names())
    assert ANT_DIR_FULL.env_names == ANT_DIR.env_names and ANT_DIR_FULL.shape(4) == ANT_DIR.shape(4)
    assert CHEETAH_DIR.env_names == ("forward", "backward")
    assert ANT_DIR.env_names == ("+x", "-x", "+y", "-y")
    for task in (CHEETAH_DIR, ANT_DIR, ANT_DIR_FULL):
        assert task.accepts == {
            "steps",
            "tau",
            "schedule",
            "onset",
            "steepness",
            "exponent",
            "motor",
            "observations",
            "faults",
        }
        task.check_config(SimConfig(steps=50, tau=0.2, schedule="power", exponent=3.0))


def test_the_weight_schedule_is_the_episodes():
    base, target = sheets(ANT_DIR, 3, seed=12, scale=0.2)
    config = SimConfig(steps=30, schedule="sigmoid")
    weights = ANT_DIR.weight_schedule(3, base[0], target[0], config)
    assert weights.shape == (30, 29, 8)
    np.testing.assert_array_equal(weights[0], base[0])
    np.testing.assert_array_equal(weights[-1], target[0])
    # the network of the episode with those weights: m(t) = tanh(m(t-1) + tau W(t)^T s(t))
    replay = ANT_DIR.replay(3, base[0], target[0], 2, config)
    s, m = replay.arrays["sensors"], replay.arrays["motors"]
    previous = np.zeros(8)
    for t in range(replay.steps):
        expected = np.tanh(previous + config.tau * (s[t] @ weights[t]))
        np.testing.assert_allclose(m[t], expected, rtol=0, atol=1e-14)
        previous = m[t]


@pytest.mark.parametrize("command", ["experiment", "study"])
def test_without_gymnasium_the_commands_refuse_a_mujoco_task_in_one_line_and_write_nothing(tmp_path, command):
    argv = {
        "experiment": ["--task", "cheetah-dir", "--treatment", "dc", "--out", "run"],
        "study": ["run", "--task", "cheetah-dir", "--preset", "tiny", "--out", "study"],
    }[command]
    module = {"experiment": "devcomp.cli.experiment", "study": "devcomp.cli.study"}[command]
    script = f"import sys; sys.modules['gymnasium'] = None; from {module} import main; sys.exit(main({argv!r}))"
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 2, done.stderr
    assert (
        done.stderr.strip()
        .splitlines()[-1]
        .endswith("task cheetah-dir needs Gymnasium with MuJoCo (gymnasium is missing): pip install 'devcomp[tasks]'")
    )
    assert list(tmp_path.iterdir()) == []
