"""The simulator API never silently changes a value: what converts exactly is
taken (and gives the same bits), anything else is a ValueError that names the
argument and, for an element, its index and value."""

import numpy as np
import pytest

from devcomp import SimConfig, evaluate, evaluate_batch
from devcomp.sim import weight_schedule

SHORT = SimConfig(steps=30)
TIMED = SimConfig(steps=30, schedule="timed")
Z = np.zeros((5, 8))
Z2 = np.zeros((2, 5, 8))
HALF = np.full((5, 8), 0.5)
HALF2 = np.full((2, 5, 8), 0.5)


def with_value(array, index, value, dtype=None):
    array = np.array(array, dtype=dtype)
    array[index] = value
    return array


CASES = [
    # weight matrices: not a real float array
    ("base None", lambda: evaluate(None), r"^base must be a real float array of shape \(5, 8\), got None$"),
    ("base complex", lambda: evaluate(Z + 1j), r"^base must be a real float array of shape \(5, 8\), got complex128$"),
    ("base complex zero imaginary", lambda: evaluate(Z.astype(complex)), r"^base must be .*, got complex128$"),
    ("base bool", lambda: evaluate(Z.astype(bool)), r"^base must be a real float array of shape \(5, 8\), got bool$"),
    ("base strings", lambda: evaluate(Z.astype(str)), r"^base must be a real float array .*, got str"),
    ("base objects", lambda: evaluate([[None] * 8] * 5), r"^base must be a real float array .*, got object$"),
    ("base dict", lambda: evaluate({}), r"^base must be a real float array .*, got dict$"),
    (
        "base ragged",
        lambda: evaluate([[0.0] * 8, [0.0]]),
        r"^base must be a real float array .*, got a list that is not an array",
    ),
    ("base shape", lambda: evaluate(np.zeros((5, 7))), r"^base must have shape \(5, 8\), got \(5, 7\)$"),
    (
        "target complex",
        lambda: evaluate(Z, Z + 0.5j),
        r"^target must be a real float array of shape \(5, 8\), got complex128$",
    ),
    ("target bool", lambda: evaluate(Z, np.ones((5, 8), bool)), r"^target must be .*, got bool$"),
    ("bases None", lambda: evaluate_batch(None), r"^bases must be a real float array of shape \(N, 5, 8\), got None$"),
    (
        "bases complex",
        lambda: evaluate_batch(Z2 * 1j),
        r"^bases must be a real float array of shape \(N, 5, 8\), got complex128$",
    ),
    (
        "targets bool",
        lambda: evaluate_batch(Z2, Z2.astype(bool)),
        r"^targets must be a real float array of shape \(2, 5, 8\), got bool$",
    ),
    ("schedule base complex", lambda: weight_schedule(Z * 1j), r"^base must be .*, got complex128$"),
    # weight values: index and value
    ("base above 1", lambda: evaluate(with_value(Z, (2, 3), 1.5)), r"^base\[2, 3\] = 1.5 is outside \[-1, 1\]$"),
    ("base inf", lambda: evaluate(with_value(Z, (0, 7), -np.inf)), r"^base\[0, 7\] = -inf is outside \[-1, 1\]$"),
    ("target NaN", lambda: evaluate(Z, with_value(Z, (4, 0), np.nan)), r"^target\[4, 0\] = nan is NaN$"),
    (
        "bases element",
        lambda: evaluate_batch(with_value(Z2, (1, 3, 2), 0.1 - 2)),
        r"^bases\[1\]\[3, 2\] = -1.9 is outside",
    ),
    (
        "base int not a float64",
        lambda: evaluate(with_value(Z, (1, 1), 2**60 + 1, np.int64)),
        r"^base\[1, 1\] = 1152921504606846977 does not convert exactly to a float64$",
    ),
    (
        "base long double",
        lambda: evaluate(np.full((5, 8), np.longdouble(1) / 3)),
        r"^base\[0, 0\] = 0.333.* does not convert exactly to a float64$",
    ),
    # environments
    ("env 4", lambda: evaluate(Z, env=4), r"^env = 4 is not an environment \(0 front, 1 back, 2 right, 3 left\)$"),
    ("env 2**32", lambda: evaluate(Z, env=2**32), r"^env = 4294967296 is not an environment"),
    ("env 2**64", lambda: evaluate(Z, env=2**64), r"^env = 18446744073709551616 is not an environment"),
    ("env uint64", lambda: evaluate(Z, env=np.uint64(2**63)), r"^env = 9223372036854775808 is not an environment"),
    ("env -1", lambda: evaluate(Z, env=-1), r"^env = -1 is not an environment"),
    ("env float", lambda: evaluate(Z, env=1.0), r"^env must be an integer environment index 0..3, got 1.0$"),
    ("env bool", lambda: evaluate(Z, env=True), r"^env must be an integer environment index 0..3, got True$"),
    ("envs scalar 2**32", lambda: evaluate_batch(Z2, envs=2**32), r"^envs = 4294967296 is not an environment"),
    (
        "envs int64 + 2**32",
        lambda: evaluate_batch(Z2, envs=np.array([0, 1], np.int64) + 2**32),
        r"^envs\[0\] = 4294967296 is not an environment",
    ),
    (
        "envs second + 2**32",
        lambda: evaluate_batch(Z2, envs=np.array([0, 1 + 2**32], np.int64)),
        r"^envs\[1\] = 4294967297 is not an environment",
    ),
    (
        "envs uint64",
        lambda: evaluate_batch(Z2, envs=np.array([3, 2**64 - 1], np.uint64)),
        r"^envs\[1\] = 18446744073709551615 is not an environment",
    ),
    (
        "envs Python int beyond int64",
        lambda: evaluate_batch(Z2, envs=[0, 2**70]),
        r"^envs\[1\] = 1180591620717411303424 is not an environment",
    ),
    (
        "envs negative",
        lambda: evaluate_batch(Z2, envs=np.array([-1, 0], np.int8)),
        r"^envs\[0\] = -1 is not an environment",
    ),
    ("envs 4", lambda: evaluate_batch(Z2, envs=[0, 4]), r"^envs\[1\] = 4 is not an environment"),
    (
        "envs floats",
        lambda: evaluate_batch(Z2, envs=[0.0, 1.0]),
        r"^envs must hold integer environment indices, got dtype float64$",
    ),
    (
        "envs bools",
        lambda: evaluate_batch(Z2, envs=[True, False]),
        r"^envs must hold integer environment indices, got dtype bool$",
    ),
    (
        "envs shape",
        lambda: evaluate_batch(Z2, envs=[0, 1, 2]),
        r"^envs must be an int or have shape \(2,\), got \(3,\)$",
    ),
    # threads
    (
        "threads 2**31",
        lambda: evaluate_batch(Z2, threads=2**31),
        r"^threads = 2147483648 is more than the core takes \(2147483647\)$",
    ),
    (
        "threads 2**64",
        lambda: evaluate_batch(Z2, threads=2**64),
        r"^threads = 18446744073709551616 is more than the core takes",
    ),
    ("threads 0", lambda: evaluate_batch(Z2, threads=0), r"^threads = 0 must be at least 1$"),
    ("threads -2**40", lambda: evaluate_batch(Z2, threads=-(2**40)), r"^threads = -1099511627776 must be at least 1$"),
    (
        "threads float",
        lambda: evaluate_batch(Z2, threads=2.0),
        r"^threads must be a positive integer or None, got 2.0$",
    ),
    (
        "threads bool",
        lambda: evaluate_batch(Z2, threads=True),
        r"^threads must be a positive integer or None, got True$",
    ),
    # record, config
    ("record string", lambda: evaluate(Z, record="no"), r"^record must be True or False, got 'no'$"),
    ("record int", lambda: evaluate(Z, record=1), r"^record must be True or False, got 1$"),
    ("config dict", lambda: evaluate(Z, config={"steps": 10}), r"^config must be a devcomp.SimConfig, got dict$"),
    # timing
    (
        "timing for linear",
        lambda: evaluate(Z, config=SHORT, timing=HALF),
        r"^timing is only for schedule 'timed', not 'linear'$",
    ),
    (
        "timing missing",
        lambda: evaluate(Z, config=TIMED),
        r"^schedule 'timed' needs timing: the 5x8 onsets in \[0, 1\]",
    ),
    (
        "timing above 1",
        lambda: evaluate(Z, config=TIMED, timing=with_value(HALF, (2, 3), 1.5)),
        r"^timing\[2, 3\] = 1.5 is outside \[0, 1\]$",
    ),
    (
        "timing negative",
        lambda: evaluate(Z, config=TIMED, timing=with_value(HALF, (0, 0), -0.25)),
        r"^timing\[0, 0\] = -0.25 is outside \[0, 1\]$",
    ),
    (
        "timing NaN",
        lambda: evaluate(Z, config=TIMED, timing=with_value(HALF, (4, 7), np.nan)),
        r"^timing\[4, 7\] = nan is NaN$",
    ),
    (
        "timing inf",
        lambda: evaluate(Z, config=TIMED, timing=with_value(HALF, (1, 2), np.inf)),
        r"^timing\[1, 2\] = inf is outside",
    ),
    (
        "timing complex",
        lambda: evaluate(Z, config=TIMED, timing=HALF + 0j),
        r"^timing must be a real float array of shape \(5, 8\), got complex128$",
    ),
    (
        "timing bool",
        lambda: evaluate(Z, config=TIMED, timing=HALF > 0),
        r"^timing must be a real float array .*, got bool$",
    ),
    (
        "timing shape",
        lambda: evaluate(Z, config=TIMED, timing=np.zeros((8, 5))),
        r"^timing must have shape \(5, 8\), got \(8, 5\)$",
    ),
    (
        "timings for step",
        lambda: evaluate_batch(Z2, config=SimConfig(steps=30, schedule="step"), timings=HALF2),
        r"^timings is only for schedule 'timed', not 'step'$",
    ),
    ("timings missing", lambda: evaluate_batch(Z2, config=TIMED), r"^schedule 'timed' needs timings"),
    (
        "timings element",
        lambda: evaluate_batch(Z2, config=TIMED, timings=with_value(HALF2, (1, 0, 6), 2.0)),
        r"^timings\[1\]\[0, 6\] = 2 is outside \[0, 1\]$",
    ),
    (
        "timings NaN",
        lambda: evaluate_batch(Z2, config=TIMED, timings=with_value(HALF2, (0, 3, 3), np.nan)),
        r"^timings\[0\]\[3, 3\] = nan is NaN$",
    ),
    (
        "timings shape",
        lambda: evaluate_batch(Z2, config=TIMED, timings=np.zeros((3, 5, 8))),
        r"^timings must have shape \(2, 5, 8\), got \(3, 5, 8\)$",
    ),
    (
        "timings strings",
        lambda: evaluate_batch(Z2, config=TIMED, timings=HALF2.astype(str)),
        r"^timings must be a real float array .*, got str",
    ),
    (
        "schedule timing for linear",
        lambda: weight_schedule(Z, config=SHORT, timing=HALF),
        r"^timing is only for schedule 'timed'",
    ),
    (
        "schedule timing element",
        lambda: weight_schedule(Z, config=TIMED, timing=with_value(HALF, (3, 1), 7.0)),
        r"^timing\[3, 1\] = 7 is outside \[0, 1\]$",
    ),
]


@pytest.mark.parametrize("call, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_refused_by_name(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def genome_pair():
    rng = np.random.default_rng(0)
    return np.round(rng.uniform(-1, 1, size=(2, 5, 8)), 3)


@pytest.mark.parametrize(
    "convert",
    [
        lambda a: a.astype(np.float32).astype(np.float64),  # the reference itself, exactly a float32
        lambda a: a.astype(np.float32),
        lambda a: np.asfortranarray(a.astype(np.float32)),
        lambda a: np.asfortranarray(a.astype(np.float32).astype(np.float64)),
        lambda a: np.repeat(a.astype(np.float32).astype(np.float64), 2, axis=1)[:, ::2],  # a strided view
        lambda a: a.astype(np.float32).astype(np.float64).tolist(),
        lambda a: a.astype(np.float32).astype(np.longdouble),
    ],
    ids=["float64", "float32", "fortran float32", "fortran float64", "view", "list", "long double"],
)
def test_exact_conversions_give_the_same_bits(convert):
    ends = genome_pair().astype(np.float32).astype(np.float64)
    reference = evaluate(ends[0], ends[1], config=SHORT).fitness
    assert evaluate(convert(ends[0]), convert(ends[1]), config=SHORT).fitness == reference
    batch = evaluate_batch(convert(ends[:1]), convert(ends[1:]), config=SHORT, threads=1).fitness
    np.testing.assert_array_equal(batch, [reference])


@pytest.mark.parametrize("dtype", [np.int8, np.int64, np.uint8, np.float16])
def test_integer_and_half_weights_are_taken_exactly(dtype):
    values = np.sign(genome_pair())
    if np.dtype(dtype).kind == "u":
        values = np.abs(values)
    reference = evaluate(values[0], values[1], config=SHORT).fitness
    assert evaluate(values[0].astype(dtype), values[1].astype(dtype), config=SHORT).fitness == reference


def test_integer_environments_and_threads_of_any_integer_type_are_taken():
    ends = genome_pair()
    reference = evaluate_batch(ends, envs=np.array([2, 3]), config=SHORT, threads=1).fitness
    for envs in ([2, 3], np.array([2, 3], np.uint64), np.array([2, 3], np.int8), (np.int16(2), np.int64(3))):
        for threads in (1, np.int64(2), np.uint8(4)):
            np.testing.assert_array_equal(
                evaluate_batch(ends, envs=envs, config=SHORT, threads=threads).fitness, reference
            )
    assert evaluate(ends[1], env=np.uint64(3), config=SHORT).fitness == reference[1]
    assert evaluate(ends[0], config=SHORT, record=np.bool_(False)).light is None
