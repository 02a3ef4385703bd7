"""The simulator: one robot, one environment, one 1000-step run, in native code.

`evaluate` runs one simulation; `evaluate_batch` runs many on a C++ thread pool
with the GIL released. Both give bit-identical results for the same inputs,
whatever the thread count. The physics follows docs/simulation.md.

Inputs are taken only when they convert to the core's types exactly (integers,
float16/32/64, any memory order); anything else (complex, bool, strings, an
environment or thread count beyond the core's range) is a ValueError naming the
argument, and for arrays the index and value.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from typing import NamedTuple, cast

import numpy as np

from . import _core

N_SENSORS = _core.N_SENSORS
N_MOTORS = _core.N_MOTORS
N_BODIES = _core.N_BODIES
WEIGHT_SHAPE = (N_SENSORS, N_MOTORS)

# The robot's shape, from the core: torso box size; capsule radius and length
# between cap centres (along body z); the lower-leg body of each touch sensor;
# the (body1, body2) of each hinge, in motor order.
TORSO_SIZE = _core.TORSO_SIZE
CAPSULE_RADIUS = _core.CAPSULE_RADIUS
CAPSULE_LENGTH = _core.CAPSULE_LENGTH
TOUCH_BODIES = _core.TOUCH_BODIES
HINGE_BODIES = _core.HINGE_BODIES

_NATIVE_DEFAULTS = _core.SimConfig()
_TOUCH_ENCODINGS = ("binary", "signed")
_INT32_MAX = 2**31 - 1

#: The developmental schedules and the parameters each takes, read from the core's one
#: list (cpp/devcomp/config.hpp). "linear" is the published one; see docs/simulation.md.
SCHEDULES = dict(_core.SCHEDULES)
#: The value a schedule parameter takes when the schedule needs it and it is omitted.
SCHEDULE_DEFAULTS = {"onset": 0.5, "steepness": 10.0, "exponent": 2.0}
_SCHEDULE_FIELDS = ("schedule", "onset", "steepness", "exponent")


class Environment(NamedTuple):
    index: int  # type: ignore[assignment]  # a field, shadowing tuple.index on purpose
    name: str
    light_position: tuple
    light_size: tuple


#: The four light environments, in the order E = 1..4 uses them.
ENVIRONMENTS = tuple(
    Environment(i, name, tuple(centre), tuple(size)) for i, (name, centre, size) in enumerate(_core.ENVIRONMENTS)
)


def _exact_number(where: str, value, kind: str):
    """`value` if it is a real number that the core's `kind` ("int" or "float") holds exactly."""
    if kind == "int":
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
            raise ValueError(f"{where} must be of type int, got {value!r}")
        if not -_INT32_MAX - 1 <= value <= _INT32_MAX:
            raise ValueError(f"{where} = {value} is out of the core's int range")
        return value
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where} must be of type float, got {value!r}")
    try:
        converted = float(value)
    except OverflowError:
        converted = math.inf
    if not (converted == value or math.isnan(converted)):
        raise ValueError(f"{where} = {value!r} does not convert exactly to a float64")
    return value


@dataclass(frozen=True)
class SimConfig:
    """Simulator parameters. `SimConfig()` is the published robot.

    The defaults are read from the native core, so they are defined once.
    `touch="signed"` and `joint_range=math.pi / 2` are the paper's prose variants;
    `light_clip` caps the 1/d^2 light sensor (None: unclipped, as published).

    `schedule` is how the weights develop from base (t = 0) to target (t = T-1),
    one of SCHEDULES: "linear" (published), "step" (onset), "sigmoid" (onset,
    steepness), "power" (exponent) or "timed" (a per-synapse `timing` passed to
    evaluate).
    A parameter the schedule takes and that is omitted gets its
    SCHEDULE_DEFAULTS value when the config is made; one it does not take must
    stay None. `to_dict()` leaves the schedule out when it is linear.
    """

    dt: float = _NATIVE_DEFAULTS.dt
    gravity: float = _NATIVE_DEFAULTS.gravity
    steps: int = _NATIVE_DEFAULTS.steps
    tau: float = _NATIVE_DEFAULTS.tau
    joint_range: float = _NATIVE_DEFAULTS.joint_range
    motor_speed: float = _NATIVE_DEFAULTS.motor_speed
    motor_force: float = _NATIVE_DEFAULTS.motor_force
    touch: str = "binary"
    light_clip: float | None = None
    slip: float = _NATIVE_DEFAULTS.slip
    max_contacts: int = _NATIVE_DEFAULTS.max_contacts
    max_extent: float = _NATIVE_DEFAULTS.max_extent
    fault_fitness: float = _NATIVE_DEFAULTS.fault_fitness
    schedule: str = "linear"
    onset: float | None = None
    steepness: float | None = None
    exponent: float | None = None

    def __post_init__(self):
        if self.touch not in _TOUCH_ENCODINGS:
            raise ValueError(f"SimConfig.touch must be one of {_TOUCH_ENCODINGS}, got {self.touch!r}")
        if not isinstance(self.schedule, str):
            raise ValueError(f"SimConfig.schedule must be one of {tuple(SCHEDULES)}, got {self.schedule!r}")
        _core.SimConfig().schedule = self.schedule  # the core names an unknown schedule
        for name in _SCHEDULE_FIELDS[1:]:
            value = getattr(self, name)
            if value is None and name in SCHEDULES[self.schedule]:
                value = SCHEDULE_DEFAULTS[name]
            if value is not None:  # stored as a plain float, so that to_dict() writes JSON
                value = float(_exact_number(f"SimConfig.{name}", value, "float"))
            object.__setattr__(self, name, value)
        if self.light_clip is not None:
            _exact_number("SimConfig.light_clip", self.light_clip, "float")
            if not self.light_clip > 0:
                raise ValueError(f"SimConfig.light_clip must be positive or None, got {self.light_clip!r}")
        # Everything else is checked by the core, which names the field.
        self._native()

    def _native(self) -> _core.SimConfig:
        native = _core.SimConfig()
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name == "touch":
                native.signed_touch = value == "signed"
            elif field.name == "light_clip":
                native.light_clip = math.inf if value is None else float(value)
            elif field.name in _SCHEDULE_FIELDS:
                setattr(native, field.name, value)  # checked in __post_init__
            else:
                # "int" or "float": annotations are strings under `from __future__ import annotations`
                kind = cast(str, field.type)
                setattr(native, field.name, _exact_number(f"SimConfig.{field.name}", value, kind))
        native.validate()
        return native

    def to_dict(self) -> dict:
        """The fields as a dict, `SimConfig(**d)` gives the config back.

        A linear (published) schedule is left out, so the published robot's
        dict is the same as before schedules existed; any other schedule adds
        "schedule" and only the parameters it takes, after the other fields.
        """
        d = dataclasses.asdict(self)
        takes = SCHEDULES[self.schedule]
        for name in _SCHEDULE_FIELDS:
            if self.schedule == "linear" or (name != "schedule" and name not in takes):
                del d[name]
        return d


class Recording(NamedTuple):
    """The per-step arrays of an evaluation run with record=True (`Evaluation.recording()`)."""

    light: np.ndarray  # (T,)
    touch: np.ndarray  # (T, 4)
    position: np.ndarray  # (T, 3) torso centre at sensing time
    joint_angles: np.ndarray  # (T, 8)
    motors: np.ndarray  # (T, 8)
    body_positions: np.ndarray  # (T, 10, 3) bodies 0-8 and the light box
    body_quaternions: np.ndarray  # (T, 10, 4) (w, x, y, z), ODE's order


class Evaluation(NamedTuple):
    """One simulation's outcome. The per-step arrays are None unless record=True."""

    fitness: float
    fault: str | None
    light: np.ndarray | None = None  # (T,)
    touch: np.ndarray | None = None  # (T, 4)
    position: np.ndarray | None = None  # (T, 3) torso centre at sensing time
    joint_angles: np.ndarray | None = None  # (T, 8)
    motors: np.ndarray | None = None  # (T, 8)
    body_positions: np.ndarray | None = None  # (T, 10, 3) bodies 0-8 and the light box
    body_quaternions: np.ndarray | None = None  # (T, 10, 4) (w, x, y, z), ODE's order

    def recording(self) -> Recording:
        """The per-step arrays; a ValueError for an evaluation run without record=True."""
        arrays = [
            a
            for a in (
                self.light,
                self.touch,
                self.position,
                self.joint_angles,
                self.motors,
                self.body_positions,
                self.body_quaternions,
            )
            if a is not None
        ]
        if len(arrays) != len(Recording._fields):
            raise ValueError("this evaluation holds no per-step record: evaluate it with record=True")
        return Recording(*arrays)


class BatchResult(NamedTuple):
    fitness: np.ndarray  # (N,) float64
    faults: np.ndarray  # (N,) bool


_DEFAULT_CONFIG = SimConfig()


def _native_config(config: SimConfig | None) -> _core.SimConfig:
    if config is None:
        config = _DEFAULT_CONFIG
    if not isinstance(config, SimConfig):
        raise ValueError(f"config must be a devcomp.SimConfig, got {type(config).__name__}")
    return config._native()


def _as_float64(name: str, value, shape: str) -> np.ndarray:
    """C-contiguous float64, as the core takes it, if `value` converts to it exactly.

    Integers up to 2**53 and float16/32/64 do, in any memory order; complex,
    bool, strings and objects do not. The core checks the values.
    """
    refusal = f"{name} must be a real float array of shape {shape}, got"
    if value is None:
        raise ValueError(f"{refusal} None")
    try:
        array = np.asarray(value)
    except ValueError as error:  # a ragged nested list
        raise ValueError(f"{refusal} a {type(value).__name__} that is not an array: {error}") from None
    if array.dtype.kind not in "iuf":
        # The dtype for arrays and lists ("complex128", "bool", "str96", "object"), else the type ("dict").
        array_like = isinstance(value, (np.ndarray, list, tuple)) or array.dtype != object
        what = array.dtype.name if array_like else type(value).__name__
        raise ValueError(f"{refusal} {what}")
    converted = np.ascontiguousarray(array, dtype=np.float64)
    if array.dtype.kind in "iu":  # beyond 2**53 not every integer is a float64
        inexact = (array > 2**53) | (array < -(2**53))
        for index in map(tuple, np.argwhere(inexact)):
            inexact[index] = int(converted[index]) != int(array[index])
    elif array.dtype.itemsize > 8:  # long double
        inexact = (converted != array) & ~np.isnan(array)
    else:
        return converted
    if inexact.any():
        index = tuple(int(i) for i in np.argwhere(inexact)[0])
        raise ValueError(f"{name}{list(index)} = {array[index]!s} does not convert exactly to a float64")
    return converted


def _shaped(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    """`value` as C-contiguous float64 of `shape`, where -1 is a length of any size (N)."""
    expected = "(" + ", ".join("N" if s < 0 else str(s) for s in shape) + ")"
    array = _as_float64(name, value, expected)
    if array.ndim != len(shape) or any(s >= 0 and a != s for a, s in zip(array.shape, shape)):
        raise ValueError(f"{name} must have shape {expected}, got {array.shape}")
    return array


def _matrix(name: str, value) -> np.ndarray:
    return _shaped(name, value, WEIGHT_SHAPE)


def _stack(name: str, value, n: int | None = None) -> np.ndarray:
    """A stack of weight matrices, (N, 5, 8); `n` fixes N when given."""
    return _shaped(name, value, (-1 if n is None else n,) + WEIGHT_SHAPE)


_ENVIRONMENT_NAMES = tuple(e.name for e in ENVIRONMENTS)


def _not_an_environment(what: str, value, names: tuple[str, ...], of: str) -> ValueError:
    # The core's wording (check_environment), for values it could not even receive.
    allowed = ", ".join(f"{i} {name}" for i, name in enumerate(names))
    return ValueError(f"{what} = {value} is not an environment{of} ({allowed})")


def _env_index(value, what: str = "env", names: tuple[str, ...] = _ENVIRONMENT_NAMES, of: str = "") -> int:
    """An environment index among `names` (the quadruped's four unless given); `of` names whose
    environments they are in the error (" of ant-dir at E = 2")."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{what} must be an integer environment index 0..{len(names) - 1}, got {value!r}")
    if not 0 <= value < len(names):
        raise _not_an_environment(what, value, names, of)
    return int(value)


def _env_indices(envs, n: int, names: tuple[str, ...] = _ENVIRONMENT_NAMES, of: str = "") -> np.ndarray:
    """(n,) int32 environment indices from an int or n integers, each checked before narrowing."""
    if np.ndim(envs) == 0:
        return np.full(n, _env_index(envs, "envs", names, of), dtype=np.int32)
    raw = np.asarray(envs)
    if raw.shape != (n,):
        raise ValueError(f"envs must be an int or have shape ({n},), got {raw.shape}")
    if raw.dtype == object:  # e.g. Python ints beyond int64: check each one
        return np.array([_env_index(e, f"envs[{k}]", names, of) for k, e in enumerate(raw)], dtype=np.int32)
    if raw.size and not np.issubdtype(raw.dtype, np.integer):
        raise ValueError(f"envs must hold integer environment indices, got dtype {raw.dtype}")
    bad = np.flatnonzero((raw < 0) | (raw >= len(names)))
    if bad.size:
        raise _not_an_environment(f"envs[{bad[0]}]", raw[bad[0]], names, of)
    return np.ascontiguousarray(raw, dtype=np.int32)


def _thread_count(threads) -> int:
    if threads is None:
        return default_threads()
    if isinstance(threads, (bool, np.bool_)) or not isinstance(threads, (int, np.integer)):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    if threads < 1:
        raise ValueError(f"threads = {threads} must be at least 1")
    if threads > _INT32_MAX:
        raise ValueError(f"threads = {threads} is more than the core takes ({_INT32_MAX})")
    return int(threads)


def _flag(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def default_threads() -> int:
    """Cores this process may run on (respects CPU affinity)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def evaluate(
    base, target=None, env: int = 0, config: SimConfig | None = None, record: bool = False, timing=None
) -> Evaluation:
    """Simulate one robot for `config.steps` steps in environment `env`.

    `base` and `target` are 5x8 weight matrices, W[i, o] from sensor neuron i to
    the motor of joint o; the weights develop from base at t = 0 to target at
    t = T-1 on `config.schedule` (linear unless set). `target=None` means static
    weights. `timing`: the 5x8 onsets in [0, 1] of SimConfig(schedule="timed"),
    required for it and refused for the other schedules.
    """
    base = _matrix("base", base)
    target = base if target is None else _matrix("target", target)
    timing = None if timing is None else _matrix("timing", timing)
    fitness, fault, arrays = _core.evaluate(
        base, target, _env_index(env), _native_config(config), _flag("record", record), timing
    )
    return Evaluation(fitness, fault, **(arrays or {}))


def evaluate_batch(
    bases, targets=None, envs=0, config: SimConfig | None = None, threads: int | None = None, timings=None
) -> BatchResult:
    """Run N simulations in one native call on `threads` threads (None: every core).

    `bases`, `targets`: (N, 5, 8); `envs`: an int or (N,) ints; `timings`: (N, 5, 8)
    onsets for SimConfig(schedule="timed"), else None. Results are bit-identical
    to N calls of `evaluate`, whatever the thread count.
    """
    bases = _stack("bases", bases)
    n = bases.shape[0]
    targets = bases if targets is None else _stack("targets", targets, n)
    timings = None if timings is None else _stack("timings", timings, n)
    envs = _env_indices(envs, n)
    fitness, faults = _core.evaluate_batch(
        bases, targets, envs, _native_config(config), _thread_count(threads), timings
    )
    return BatchResult(fitness, faults)


def weight_schedule(base, target=None, config: SimConfig | None = None, timing=None) -> np.ndarray:
    """The weights of every step, (T, 5, 8), as the core computes them in a simulation.

    Arguments as for `evaluate`. Row t is W(t): row 0 equals `base` and row T-1
    equals `target` for every schedule. In between, a static (base = target)
    linear schedule is a*w + b*w as published, which can differ from w in the
    last bit; the other schedules give exactly w (docs/simulation.md).
    """
    base = _matrix("base", base)
    target = base if target is None else _matrix("target", target)
    timing = None if timing is None else _matrix("timing", timing)
    return _core.weight_schedule(base, target, _native_config(config), timing)
