"""Developmental schedules: the config and its dict, the core's weights against a
Python reimplementation, exact ends, monotone ramps, and the fitness invariants."""

import argparse
import dataclasses
import math
import pickle

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from devcomp import SimConfig, _core, evaluate, evaluate_batch
from devcomp.cli import arguments
from devcomp.sim import SCHEDULE_DEFAULTS, SCHEDULES, weight_schedule

# The published robot's dict, as run directories and study files hold it.
PUBLISHED_DICT_KEYS = [
    "dt",
    "gravity",
    "steps",
    "tau",
    "joint_range",
    "motor_speed",
    "motor_force",
    "touch",
    "light_clip",
    "slip",
    "max_contacts",
    "max_extent",
    "fault_fitness",
]

CONFIGS = {
    "linear": SimConfig(),
    "step": SimConfig(schedule="step", onset=0.3),
    "sigmoid": SimConfig(schedule="sigmoid", onset=0.4, steepness=12.0),
    "power": SimConfig(schedule="power", exponent=3.0),
    "timed": SimConfig(schedule="timed"),
}


def pairs(n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, size=(n, 2, 5, 8))


def onsets(seed, shape=(5, 8)):
    return np.random.default_rng(seed).uniform(0, 1, size=shape)


def timing_for(config, seed=0):
    return onsets(seed) if config.schedule == "timed" else None


# -- A Python reimplementation of every schedule, from docs/simulation.md. --


def python_schedule(w0, we, config, timing=None):
    T = config.steps
    last = T - 1
    out = np.empty((T, 5, 8))
    if config.schedule == "linear":
        for t in range(T):
            a, b = 1.0 - t / last, 1.0 - (last - t) / last
            out[t] = a * w0 + b * we
        return out
    if config.schedule in ("step", "timed"):
        onset = np.full((5, 8), config.onset) if config.schedule == "step" else timing
        for t in range(T):
            out[t] = np.where(t < onset * last, w0, we)
        return out
    if config.schedule == "sigmoid":

        def logistic(x):
            return 1.0 / (1.0 + math.exp(-config.steepness * (x - config.onset)))

        low, high = logistic(0.0), logistic(1.0)
        s = [(logistic(t / last) - low) / (high - low) for t in range(T)]
    else:
        s = [(t / last) ** config.exponent for t in range(T)]
    s[0], s[-1] = 0.0, 1.0
    for t in range(1, T - 1):
        s[t] = min(max(s[t], s[t - 1]), 1.0)
    for t in range(T):
        if s[t] == 0.0:
            out[t] = w0
        elif s[t] == 1.0:
            out[t] = we
        else:
            out[t] = np.clip(w0 + s[t] * (we - w0), np.minimum(w0, we), np.maximum(w0, we))
    return out


# -- The config --


def test_the_schedules_are_listed_once_in_the_core():
    """cpp/devcomp/config.hpp's DEVCOMP_SCHEDULES is the list: sim.SCHEDULES and --schedule read it."""
    assert SCHEDULES == _core.SCHEDULES
    assert list(SCHEDULES)[0] == "linear"  # the published one, first
    parser = argparse.ArgumentParser()
    arguments.add_schedule_arguments(parser)
    (choice,) = [a for a in parser._actions if a.dest == "schedule"]
    assert tuple(choice.choices) == tuple(SCHEDULES)
    # this file's own table covers every schedule
    assert list(CONFIGS) == list(SCHEDULES)


def test_the_published_config_dict_is_unchanged():
    d = SimConfig().to_dict()
    assert list(d) == PUBLISHED_DICT_KEYS
    assert SimConfig(**d) == SimConfig()
    assert SimConfig(**d).schedule == "linear"


@pytest.mark.parametrize("name", list(CONFIGS))
def test_to_dict_holds_the_schedule_and_only_its_parameters_and_round_trips(name):
    config = CONFIGS[name]
    d = config.to_dict()
    expected = PUBLISHED_DICT_KEYS + ([] if name == "linear" else ["schedule", *SCHEDULES[name]])
    assert list(d) == expected
    assert SimConfig(**d) == config
    assert pickle.loads(pickle.dumps(config)) == config
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.onset = 0.1


def test_omitted_parameters_take_their_documented_defaults():
    assert SimConfig(schedule="step").onset == SCHEDULE_DEFAULTS["onset"] == 0.5
    sigmoid = SimConfig(schedule="sigmoid")
    assert (sigmoid.onset, sigmoid.steepness) == (0.5, 10.0)
    assert SimConfig(schedule="power").exponent == 2.0
    assert SimConfig(schedule="step") == SimConfig(schedule="step", onset=0.5)
    assert SimConfig(schedule="step").to_dict()["onset"] == 0.5
    # Stored as plain floats, so the dict is JSON.
    assert type(SimConfig(schedule="step", onset=np.float32(0.25)).onset) is float
    assert type(SimConfig(schedule="step", onset=1).onset) is float


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"schedule": "linear", "onset": 0.5}, r"SimConfig.onset = 0.5 is invalid: schedule 'linear' takes no onset"),
        (
            {"schedule": "timed", "exponent": 2},
            r"SimConfig.exponent = 2 is invalid: schedule 'timed' takes no exponent",
        ),
        ({"schedule": "power", "steepness": 1.0}, r"SimConfig.steepness = 1 is invalid: schedule 'power' takes no"),
        ({"schedule": "step", "steepness": 1.0}, r"SimConfig.steepness = 1 is invalid: schedule 'step' takes no"),
        ({"schedule": "step", "onset": 1.5}, r"SimConfig.onset = 1.5 is invalid: must be in \[0, 1\]"),
        ({"schedule": "step", "onset": -0.1}, r"SimConfig.onset = -0.1 is invalid: must be in \[0, 1\]"),
        ({"schedule": "sigmoid", "onset": math.nan}, r"SimConfig.onset = nan is invalid"),
        ({"schedule": "sigmoid", "steepness": 0}, r"SimConfig.steepness = 0 is invalid: must be a positive"),
        ({"schedule": "sigmoid", "steepness": -3.0}, r"SimConfig.steepness = -3 is invalid"),
        ({"schedule": "sigmoid", "steepness": math.inf}, r"SimConfig.steepness = inf is invalid"),
        (
            {"schedule": "sigmoid", "steepness": 1e-300},
            r"SimConfig.steepness = 1e-300 is invalid: must be large enough",
        ),
        ({"schedule": "power", "exponent": 0.0}, r"SimConfig.exponent = 0 is invalid: must be a positive"),
        ({"schedule": "power", "exponent": math.nan}, r"SimConfig.exponent = nan is invalid"),
        ({"schedule": "cubic"}, r"SimConfig.schedule = 'cubic' is invalid: must be one of linear, step, sigmoid"),
        ({"schedule": None}, r"SimConfig.schedule must be one of"),
        ({"schedule": "step", "onset": True}, r"SimConfig.onset must be of type float, got True"),
        ({"schedule": "step", "onset": "0.5"}, r"SimConfig.onset must be of type float, got '0.5'"),
    ],
)
def test_bad_schedule_parameters_name_the_field_and_value(fields, message):
    with pytest.raises(ValueError, match=message):
        SimConfig(**fields)


# -- The weights of every step --


@pytest.mark.parametrize("name", list(CONFIGS))
def test_the_core_schedule_equals_the_python_reimplementation(name):
    config = dataclasses.replace(CONFIGS[name], steps=400)
    for k, (w0, we) in enumerate(pairs(3, seed=1)):
        timing = timing_for(config, seed=k)
        np.testing.assert_array_equal(weight_schedule(w0, we, config, timing), python_schedule(w0, we, config, timing))


@pytest.mark.parametrize("name", ["step", "sigmoid", "power", "timed"])
def test_ends_are_exactly_w0_and_we(name):
    config = CONFIGS[name]
    for w0, we in pairs(4, seed=2):
        timing = np.clip(onsets(3), 1e-9, 1.0) if name == "timed" else None  # onset 0 skips W0
        w = weight_schedule(w0, we, config, timing)
        assert w[0].tobytes() == w0.tobytes() and w[-1].tobytes() == we.tobytes()


def test_linear_ends_equal_w0_and_we_and_its_static_case_is_the_published_arithmetic():
    w0, we = pairs(1, seed=4)[0]
    w = weight_schedule(w0, we)
    np.testing.assert_array_equal(w[0], w0)
    np.testing.assert_array_equal(w[-1], we)
    static = weight_schedule(w0, w0)
    assert (static != w0).any()  # a*w + b*w is not always w: the published static arithmetic
    np.testing.assert_allclose(static, np.broadcast_to(w0, static.shape), rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["step", "sigmoid", "power", "timed"])
def test_static_weights_are_exactly_constant_on_every_other_schedule(name):
    w = pairs(1, seed=5)[0, 0]
    schedule = weight_schedule(w, w, CONFIGS[name], timing_for(CONFIGS[name]))
    assert all(step.tobytes() == w.tobytes() for step in schedule)


def assert_monotone(w, w0, we):
    direction = np.sign(we - w0)
    assert np.all(np.diff(w, axis=0) * direction >= 0)
    assert np.all(np.diff(w, axis=0)[:, direction == 0] == 0)


@settings(max_examples=60, deadline=None)
@given(onset=st.floats(0, 1), steepness=st.floats(1e-3, 1e4), steps=st.integers(2, 120), seed=st.integers(0, 99))
def test_sigmoid_is_monotone_with_exact_ends(onset, steepness, steps, seed):
    w0, we = pairs(1, seed)[0]
    config = SimConfig(steps=steps, schedule="sigmoid", onset=onset, steepness=steepness)
    w = weight_schedule(w0, we, config)
    assert w[0].tobytes() == w0.tobytes() and w[-1].tobytes() == we.tobytes()
    assert_monotone(w, w0, we)


@settings(max_examples=60, deadline=None)
@given(exponent=st.floats(1e-3, 1e3), steps=st.integers(2, 120), seed=st.integers(0, 99))
def test_power_is_monotone_with_exact_ends(exponent, steps, seed):
    w0, we = pairs(1, seed)[0]
    w = weight_schedule(w0, we, SimConfig(steps=steps, schedule="power", exponent=exponent))
    assert w[0].tobytes() == w0.tobytes() and w[-1].tobytes() == we.tobytes()
    assert_monotone(w, w0, we)


def test_the_sigmoid_is_centred_at_its_onset():
    w = weight_schedule(
        np.full((5, 8), -1.0), np.ones((5, 8)), SimConfig(steps=1001, schedule="sigmoid", onset=0.5, steepness=10.0)
    )
    assert w[500, 0, 0] == pytest.approx(0.0, abs=1e-15)
    w = weight_schedule(
        np.zeros((5, 8)), np.ones((5, 8)), SimConfig(steps=1001, schedule="sigmoid", onset=0.2, steepness=50.0)
    )
    assert 0.45 < w[200, 0, 0] < 0.55


def test_timed_switches_each_synapse_at_its_own_onset():
    w0, we = pairs(1, seed=6)[0]
    timing = onsets(7)
    timing[0, 0], timing[4, 7] = 0.0, 1.0
    config = CONFIGS["timed"]
    w = weight_schedule(w0, we, config, timing)
    for t in range(config.steps):
        before = t < timing * (config.steps - 1)
        np.testing.assert_array_equal(w[t], np.where(before, w0, we))
    assert (w[:, 0, 0] == we[0, 0]).all()
    assert (w[:-1, 4, 7] == w0[4, 7]).all() and w[-1, 4, 7] == we[4, 7]


@pytest.mark.parametrize("name", list(CONFIGS))
def test_the_simulation_uses_these_weights(name):
    """The recorded motors follow m(t) = tanh(m(t-1) + tau * sum_i W(t)[i, o] s_i(t)) with W from weight_schedule."""
    config = dataclasses.replace(CONFIGS[name], steps=80)
    w0, we = pairs(1, seed=8)[0]
    timing = timing_for(config, seed=9)
    result = evaluate(w0, we, env=1, config=config, record=True, timing=timing)
    w = weight_schedule(w0, we, config, timing)
    sensors = np.column_stack([result.touch, result.light])
    previous = np.zeros(8)
    for t in range(config.steps):
        for o in range(8):
            total = 0.0
            for i in range(5):
                total += w[t, i, o] * sensors[t, i]
            assert result.motors[t, o] == math.tanh(previous[o] + config.tau * total), (t, o)
        previous = result.motors[t]


# -- Fitness --


def test_a_schedule_changes_the_behaviour():
    w0, we = pairs(1, seed=10)[0]
    short = {name: dataclasses.replace(c, steps=200) for name, c in CONFIGS.items()}
    fitness = {name: evaluate(w0, we, config=c, timing=timing_for(c)).fitness for name, c in short.items()}
    assert len(set(fitness.values())) == len(fitness)


@pytest.mark.parametrize("steps", [300, 1000])
def test_weights_that_never_act_do_not_change_the_fitness(steps):
    """At onset 0 W0 is never used; at onset 1 We acts only at t = T-1, after the last light reading."""
    zeros, ones = np.zeros((5, 8)), np.ones((5, 8))
    step0 = SimConfig(steps=steps, schedule="step", onset=0.0)
    step1 = SimConfig(steps=steps, schedule="step", onset=1.0)
    timed = SimConfig(steps=steps, schedule="timed")
    count = 3 if steps < 1000 else 1
    for k, (a, b) in enumerate(pairs(count, seed=11 + steps)):
        c = pairs(1, seed=100 + k)[0, 0]
        env = k % 4
        first = {
            evaluate(a, b, env, step0).fitness,
            evaluate(c, b, env, step0).fitness,
            evaluate(a, b, env, timed, timing=zeros).fitness,
            evaluate(c, b, env, timed, timing=zeros).fitness,
            evaluate(b, env=env, config=step0).fitness,
        }
        assert len(first) == 1
        last = {
            evaluate(a, b, env, step1).fitness,
            evaluate(a, c, env, step1).fitness,
            evaluate(a, b, env, timed, timing=ones).fitness,
            evaluate(a, c, env, timed, timing=ones).fitness,
            evaluate(a, env=env, config=step1).fitness,
        }
        assert len(last) == 1


@pytest.mark.parametrize("threads", [1, 2, 4])
@pytest.mark.parametrize("name", list(CONFIGS))
def test_batch_equals_single_calls_for_every_schedule(name, threads):
    n = 6
    config = dataclasses.replace(CONFIGS[name], steps=120)
    ends = pairs(n, seed=12)
    timings = onsets(13, (n, 5, 8)) if name == "timed" else None
    envs = np.arange(n) % 4
    single = [
        evaluate(ends[k, 0], ends[k, 1], int(envs[k]), config, timing=None if timings is None else timings[k]).fitness
        for k in range(n)
    ]
    batch = evaluate_batch(ends[:, 0], ends[:, 1], envs, config, threads=threads, timings=timings)
    np.testing.assert_array_equal(batch.fitness, single)
