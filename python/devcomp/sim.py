"""The simulator: one robot, one environment, one 1000-step run, in native code.

`evaluate` runs one simulation; `evaluate_batch` runs many on a C++ thread pool
with the GIL released. Both give bit-identical results for the same inputs,
whatever the thread count. The physics follows docs/simulation.md.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from typing import NamedTuple, Optional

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


class Environment(NamedTuple):
    index: int
    name: str
    light_position: tuple
    light_size: tuple


#: The four light environments, in the order E = 1..4 uses them.
ENVIRONMENTS = tuple(
    Environment(i, name, tuple(centre), tuple(size))
    for i, (name, centre, size) in enumerate(_core.ENVIRONMENTS)
)


@dataclass(frozen=True)
class SimConfig:
    """Simulator parameters. `SimConfig()` is the published robot.

    The defaults are read from the native core, so they are defined once.
    `touch="signed"` and `joint_range=math.pi / 2` are the paper's prose variants;
    `light_clip` caps the 1/d^2 light sensor (None: unclipped, as published).
    """

    dt: float = _NATIVE_DEFAULTS.dt
    gravity: float = _NATIVE_DEFAULTS.gravity
    steps: int = _NATIVE_DEFAULTS.steps
    tau: float = _NATIVE_DEFAULTS.tau
    joint_range: float = _NATIVE_DEFAULTS.joint_range
    motor_speed: float = _NATIVE_DEFAULTS.motor_speed
    motor_force: float = _NATIVE_DEFAULTS.motor_force
    touch: str = "binary"
    light_clip: Optional[float] = None
    slip: float = _NATIVE_DEFAULTS.slip
    max_contacts: int = _NATIVE_DEFAULTS.max_contacts
    max_extent: float = _NATIVE_DEFAULTS.max_extent
    fault_fitness: float = _NATIVE_DEFAULTS.fault_fitness

    def __post_init__(self):
        if self.touch not in _TOUCH_ENCODINGS:
            raise ValueError(f"SimConfig.touch must be one of {_TOUCH_ENCODINGS}, got {self.touch!r}")
        if self.light_clip is not None and not self.light_clip > 0:
            raise ValueError(f"SimConfig.light_clip must be positive or None, got {self.light_clip!r}")
        # Everything else is checked by the core, which names the field.
        self._native()

    def _native(self) -> "_core.SimConfig":
        native = _core.SimConfig()
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name == "touch":
                native.signed_touch = value == "signed"
            elif field.name == "light_clip":
                native.light_clip = math.inf if value is None else float(value)
            else:
                try:
                    setattr(native, field.name, value)
                except TypeError:
                    raise ValueError(f"SimConfig.{field.name} must be of type {field.type}, got {value!r}") from None
        native.validate()
        return native

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


class Evaluation(NamedTuple):
    """One simulation's outcome. The per-step arrays are None unless record=True."""

    fitness: float
    fault: Optional[str]
    light: Optional[np.ndarray] = None          # (T,)
    touch: Optional[np.ndarray] = None          # (T, 4)
    position: Optional[np.ndarray] = None       # (T, 3) torso centre at sensing time
    joint_angles: Optional[np.ndarray] = None   # (T, 8)
    motors: Optional[np.ndarray] = None         # (T, 8)
    body_positions: Optional[np.ndarray] = None     # (T, 10, 3) bodies 0-8 and the light box
    body_quaternions: Optional[np.ndarray] = None   # (T, 10, 4) (w, x, y, z), ODE's order


class BatchResult(NamedTuple):
    fitness: np.ndarray  # (N,) float64
    faults: np.ndarray   # (N,) bool


_DEFAULT_CONFIG = SimConfig()


def _native_config(config: Optional[SimConfig]) -> "_core.SimConfig":
    if config is None:
        config = _DEFAULT_CONFIG
    if not isinstance(config, SimConfig):
        raise ValueError(f"config must be a devcomp.SimConfig, got {type(config).__name__}")
    return config._native()


def _as_float64(value) -> np.ndarray:
    """C-contiguous float64, as the core takes it; the core checks the values."""
    return np.ascontiguousarray(value, dtype=np.float64)


def _matrix(name: str, value) -> np.ndarray:
    array = _as_float64(value)
    if array.shape != WEIGHT_SHAPE:
        raise ValueError(f"{name} must have shape {WEIGHT_SHAPE}, got {array.shape}")
    return array


def _stack(name: str, value, n: Optional[int] = None) -> np.ndarray:
    """A stack of weight matrices, (N, 5, 8); `n` fixes N when given."""
    array = _as_float64(value)
    if array.ndim != 3 or array.shape[1:] != WEIGHT_SHAPE or (n is not None and array.shape[0] != n):
        expected = "N" if n is None else str(n)
        raise ValueError(f"{name} must have shape ({expected}, {WEIGHT_SHAPE[0]}, {WEIGHT_SHAPE[1]}), got {array.shape}")
    return array


def _env_index(value, what: str = "env") -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{what} must be an integer environment index 0..{len(ENVIRONMENTS) - 1}, got {value!r}")
    return int(value)


def default_threads() -> int:
    """Cores this process may run on (respects CPU affinity)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def evaluate(base, target=None, env: int = 0, config: Optional[SimConfig] = None,
             record: bool = False) -> Evaluation:
    """Simulate one robot for `config.steps` steps in environment `env`.

    `base` and `target` are 5x8 weight matrices, W[i, o] from sensor neuron i to
    the motor of joint o; the weights develop linearly from base at t = 0 to
    target at t = T-1. `target=None` means static weights.
    """
    base = _matrix("base", base)
    target = base if target is None else _matrix("target", target)
    fitness, fault, arrays = _core.evaluate(base, target, _env_index(env), _native_config(config), bool(record))
    return Evaluation(fitness, fault, **(arrays or {}))


def evaluate_batch(bases, targets=None, envs=0, config: Optional[SimConfig] = None,
                   threads: Optional[int] = None) -> BatchResult:
    """Run N simulations in one native call on `threads` threads (None: every core).

    `bases`, `targets`: (N, 5, 8); `envs`: an int or (N,) ints. Results are
    bit-identical to N calls of `evaluate`, whatever the thread count.
    """
    bases = _stack("bases", bases)
    n = bases.shape[0]
    targets = bases if targets is None else _stack("targets", targets, n)
    if np.ndim(envs) == 0:
        envs = np.full(n, _env_index(envs, "envs"), dtype=np.int32)
    else:
        raw = np.asarray(envs)
        if raw.shape != (n,):
            raise ValueError(f"envs must be an int or have shape ({n},), got {raw.shape}")
        if raw.size and not np.issubdtype(raw.dtype, np.integer):
            raise ValueError(f"envs must hold integer environment indices, got dtype {raw.dtype}")
        envs = np.ascontiguousarray(raw, dtype=np.int32)
    if threads is None:
        threads = default_threads()
    elif isinstance(threads, bool) or not isinstance(threads, (int, np.integer)):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    fitness, faults = _core.evaluate_batch(bases, targets, envs, _native_config(config), int(threads))
    return BatchResult(fitness, faults)
