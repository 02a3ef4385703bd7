"""The simulator from Python: the golden case, the batch call, bad input, invariants."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

import devcomp
from devcomp import SimConfig, _core, evaluate, evaluate_batch

GOLDEN = json.loads((Path(__file__).parent / "data" / "golden.json").read_text())["cases"]
SHORT = SimConfig(steps=60)


def random_genomes(n, seed=0):
    rng = np.random.default_rng(seed)
    return np.clip(rng.normal(size=(n, 5, 8)), -1, 1)


@pytest.mark.parametrize("case", GOLDEN, ids=lambda c: f"env{c['env']}")
def test_golden_case_of_the_published_simulator(case):
    result = evaluate(np.array(case["weights"]), env=case["env"], record=True)
    assert result.fault is None
    # The published pipeline averaged the light values printed with 6 decimals.
    assert np.mean(np.round(result.light, 6)) == pytest.approx(case["fitness_exact_mean"], abs=1e-12)
    assert result.fitness == pytest.approx(case["fitness_exact_mean"], abs=1e-6)
    assert result.fitness == pytest.approx(case["fitness"], abs=2e-6)
    np.testing.assert_allclose(result.light[:5], case["light_first5"], atol=1e-6)
    np.testing.assert_allclose(result.light[-5:], case["light_last5"], atol=1e-6)
    np.testing.assert_allclose(result.position[-1], case["final_position"], atol=1e-6)
    np.testing.assert_array_equal((result.touch == 1).sum(axis=0), case["touch_counts"])


def test_record_shapes_and_first_step():
    result = evaluate(np.zeros((5, 8)), env=2, record=True)
    T = SimConfig().steps
    assert result.light.shape == (T,)
    assert result.touch.shape == (T, 4)
    assert result.position.shape == (T, 3)
    assert result.joint_angles.shape == (T, 8)
    assert result.motors.shape == (T, 8)
    assert result.body_positions.shape == (T, devcomp.sim.N_BODIES, 3)
    assert result.body_quaternions.shape == (T, devcomp.sim.N_BODIES, 4)
    np.testing.assert_array_equal(result.touch[0], 1.0)
    assert result.light[0] == pytest.approx(0.1110506502, abs=1e-10)
    assert result.fitness == pytest.approx(result.light.mean(), rel=1e-15)
    np.testing.assert_array_equal(result.body_positions[:, 0], result.position)
    # The light box of env 2 (right) sits at +x.
    assert result.body_positions[0, -1, 0] == pytest.approx(3.0)


def test_without_record_there_are_no_traces():
    result = evaluate(np.zeros((5, 8)), config=SHORT)
    assert result.light is None and result.motors is None


def test_environments_are_named_and_placed():
    names = [e.name for e in devcomp.ENVIRONMENTS]
    assert names == ["front", "back", "right", "left"]
    centres = np.array([e.light_position for e in devcomp.ENVIRONMENTS])
    np.testing.assert_array_equal(centres[:, :2], [[0, 3], [0, -3], [3, 0], [-3, 0]])


def test_target_none_is_static_and_development_matters():
    w0, we = random_genomes(2, seed=3)
    static = evaluate(w0, config=SHORT)
    assert evaluate(w0, w0.copy(), config=SHORT).fitness == static.fitness
    assert evaluate(w0, we, config=SHORT).fitness != static.fitness


@pytest.mark.parametrize("threads", [1, 2, 4])
def test_batch_equals_single_calls_bit_for_bit(threads):
    n = 10
    bases = random_genomes(n, seed=1)
    targets = random_genomes(n, seed=2)
    envs = np.arange(n) % 4
    config = SimConfig(steps=300)
    single = np.array([evaluate(bases[k], targets[k], int(envs[k]), config).fitness for k in range(n)])
    batch = evaluate_batch(bases, targets, envs, config, threads=threads)
    np.testing.assert_array_equal(batch.fitness, single)
    assert batch.fitness.dtype == np.float64 and batch.faults.dtype == np.bool_
    assert not batch.faults.any()


def test_batch_scalar_env_and_default_threads():
    bases = random_genomes(3)
    batch = evaluate_batch(bases, envs=1, config=SHORT)
    np.testing.assert_array_equal(batch.fitness, [evaluate(b, env=1, config=SHORT).fitness for b in bases])


def test_empty_batch():
    batch = evaluate_batch(np.zeros((0, 5, 8)))
    assert batch.fitness.shape == (0,) and batch.faults.shape == (0,)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: evaluate(np.zeros((5, 7))), r"base must have shape \(5, 8\)"),
        (lambda: evaluate(np.zeros((5, 8)), np.zeros((8, 5))), r"target must have shape"),
        (lambda: evaluate(np.full((5, 8), 1.5)), r"base\[0, 0\] = 1.5 is outside \[-1, 1\]"),
        (lambda: evaluate(np.zeros((5, 8)), np.where(np.eye(5, 8) > 0, np.nan, 0)), r"target\[0, 0\] = nan is NaN"),
        (lambda: evaluate(np.zeros((5, 8)), env=4), r"env = 4 is not an environment"),
        (lambda: evaluate(np.zeros((5, 8)), env=-1), r"env = -1 is not an environment"),
        (lambda: evaluate(np.zeros((5, 8)), env=1.0), r"env must be an integer"),
        (lambda: evaluate(np.zeros((5, 8)), config={"steps": 10}), r"config must be a devcomp.SimConfig"),
        (lambda: evaluate_batch(np.zeros((2, 5, 8)), threads=0), r"threads = 0 must be at least 1"),
        (lambda: evaluate_batch(np.zeros((2, 5, 8)), threads=1.5), r"threads must be a positive integer"),
        (lambda: evaluate_batch(np.zeros((2, 5, 8)), envs=[0, 9]), r"envs\[1\] = 9 is not an environment"),
        (lambda: evaluate_batch(np.zeros((2, 5, 8)), envs=[0, 1, 2]), r"envs must be an int or have shape \(2,\)"),
        (lambda: evaluate_batch(np.zeros((2, 5, 8)), envs=[0.5, 1]), r"envs must hold integer"),
        (lambda: evaluate_batch(np.zeros((2, 5, 8)), np.zeros((3, 5, 8))), r"targets must have shape \(2, 5, 8\)"),
        (lambda: evaluate_batch(np.zeros((5, 8))), r"bases must have shape \(N, 5, 8\)"),
        (
            lambda: evaluate_batch(np.stack([np.zeros((5, 8)), np.full((5, 8), -2.0)])),
            r"bases\[1\]\[0, 0\] = -2 is outside",
        ),
    ],
)
def test_bad_input_raises_value_error_naming_it(call, message):
    with pytest.raises(ValueError, match=message):
        call()


_Z = np.zeros((5, 8))


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda c: _core.evaluate(np.zeros((5, 7)), _Z, 0, c, False, None), r"base .* \(5, 8\), got \(5, 7\)"),
        (lambda c: _core.evaluate(_Z, np.zeros(40), 0, c, False, None), r"target .* \(5, 8\), got \(40,\)"),
        (lambda c: _core.evaluate(_Z, _Z, 0, c, False, np.zeros((8, 5))), r"timing .* \(5, 8\), got \(8, 5\)"),
        (
            lambda c: _core.evaluate_batch(_Z, _Z, np.zeros(1, np.int32), c, 1, None),
            r"bases .* \(N, 5, 8\), got \(5, 8\)",
        ),
        (
            lambda c: _core.evaluate_batch(np.zeros((2, 5, 8)), np.zeros((3, 5, 8)), np.zeros(2, np.int32), c, 1, None),
            r"targets .* \(2, 5, 8\), got \(3, 5, 8\)",
        ),
        (
            lambda c: _core.evaluate_batch(np.zeros((2, 5, 8)), np.zeros((2, 5, 8)), np.zeros(3, np.int32), c, 1, None),
            r"envs .* \(2,\), got \(3,\)",
        ),
        (lambda c: _core.weight_schedule(_Z, np.zeros((1, 5, 8)), c, None), r"target .* \(5, 8\), got \(1, 5, 8\)"),
    ],
)
def test_the_core_names_the_expected_and_the_received_shape(call, message):
    """devcomp.sim checks shapes first; the core, reached directly, still says what it wanted and got."""
    with pytest.raises(ValueError, match="^" + message.replace(".*", "must have shape") + "$"):
        call(_core.SimConfig())


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"steps": 1}, r"SimConfig.steps = 1 is invalid"),
        ({"dt": 0.0}, r"SimConfig.dt = 0 is invalid"),
        ({"dt": math.nan}, r"SimConfig.dt = nan is invalid"),
        ({"touch": "ternary"}, r"SimConfig.touch must be one of"),
        ({"light_clip": -1.0}, r"SimConfig.light_clip must be positive"),
        ({"joint_range": 4.0}, r"SimConfig.joint_range = 4 is invalid"),
        ({"max_contacts": 0}, r"SimConfig.max_contacts = 0 is invalid"),
        ({"steps": 10.5}, r"SimConfig.steps must be of type int, got 10.5"),
        ({"gravity": "down"}, r"SimConfig.gravity must be of type float, got 'down'"),
    ],
)
def test_bad_config_raises_value_error_naming_the_field(fields, message):
    with pytest.raises(ValueError, match=message):
        SimConfig(**fields)


def test_config_defaults_are_the_published_robot():
    config = SimConfig()
    assert config.steps == 1000 and config.gravity == -0.5 and config.tau == 0.3
    assert config.dt == float(np.float32(0.05))
    assert config.joint_range == pytest.approx(math.pi / 4)
    assert config.touch == "binary" and config.light_clip is None
    assert SimConfig(**config.to_dict()) == config


def test_light_clip_caps_every_light_value():
    # a cap below the light at t = 0 (0.11105, 1/d^2 at 3 m): the first reading is the cap itself
    w = random_genomes(1, seed=5)[0]
    assert evaluate(w, config=SimConfig(steps=2), record=True).light[0] > 0.111
    clipped = evaluate(w, config=SimConfig(steps=100, light_clip=0.111), record=True)
    assert clipped.light[0] == 0.111 and clipped.light.max() == 0.111
    assert clipped.light.min() < 0.111  # it did not just fill the trace with the cap
    assert clipped.fitness == pytest.approx(clipped.light.mean(), rel=1e-15)


def test_variants_change_the_behaviour():
    w = random_genomes(1, seed=6)[0]
    published = evaluate(w, config=SimConfig(steps=200)).fitness
    signed = evaluate(w, config=SimConfig(steps=200, touch="signed"), record=True)
    assert signed.fitness != published
    # a touch sensor reads +1 on contact and -1 off it (0 off it when binary)
    assert set(np.unique(signed.touch)) == {-1.0, 1.0}
    assert set(np.unique(evaluate(w, config=SimConfig(steps=200), record=True).touch)) == {0.0, 1.0}
    assert evaluate(w, config=SimConfig(steps=200, joint_range=math.pi / 2)).fitness != published


def test_fault_is_flagged_and_scored_with_the_fault_fitness():
    config = SimConfig(steps=50, max_extent=0.5, fault_fitness=-1.0)  # the light box is 3 m out
    result = evaluate(np.zeros((5, 8)), config=config, record=True)
    assert result.fault is not None and "step 0" in result.fault
    assert result.fitness == -1.0
    assert result.light.shape == (1,)
    batch = evaluate_batch(np.zeros((2, 5, 8)), config=config)
    np.testing.assert_array_equal(batch.faults, [True, True])
    np.testing.assert_array_equal(batch.fitness, [-1.0, -1.0])


weights = arrays(np.float64, (5, 8), elements=st.floats(-1, 1, allow_nan=False))


@settings(max_examples=25, deadline=None)
@given(base=weights, target=weights, env=st.integers(0, 3))
def test_random_genomes_give_finite_fitness_and_bounded_motors(base, target, env):
    result = evaluate(base, target, env, config=SimConfig(steps=120), record=True)
    assert math.isfinite(result.fitness)
    if result.fault is None:
        assert result.fitness > 0
        assert np.all(np.abs(result.motors) < 1)
        assert np.all(np.abs(result.joint_angles) < math.pi / 4 + 0.1)  # stops hold, up to ODE's softness


def test_the_typed_stub_describes_the_binding():
    """python/devcomp/_core.pyi names exactly what devcomp._core has, with the same parameters."""
    import ast
    import re
    from pathlib import Path

    package = Path(devcomp.__file__).parent
    assert (package / "py.typed").exists()
    stub = ast.parse((package / "_core.pyi").read_text())
    top = {}
    for node in stub.body:
        if isinstance(node, ast.AnnAssign):
            top[node.target.id] = node
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top[node.name] = node
    assert set(top) == {name for name in dir(_core) if not name.startswith("_")}
    for name, node in top.items():
        if isinstance(node, ast.FunctionDef):
            bound = re.match(rf"{name}\((.*)\) ->", getattr(_core, name).__doc__).group(1)
            assert [a.arg for a in node.args.args] == re.findall(r"(\w+): ", bound), name
    fields = {n.target.id for n in top["SimConfig"].body if isinstance(n, ast.AnnAssign)}
    methods = {n.name for n in top["SimConfig"].body if isinstance(n, ast.FunctionDef)} - {"__init__"}
    native = _core.SimConfig()
    assert fields | methods == {name for name in dir(native) if not name.startswith("_")}
    assert all(not callable(getattr(native, f)) for f in fields) and all(callable(getattr(native, m)) for m in methods)
