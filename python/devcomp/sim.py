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
from dataclasses import dataclass
from typing import NamedTuple, cast

import numpy as np

from . import _core, checks
from .checks import default_threads as default_threads  # the cores a call uses by default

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

#: The developmental schedules and the parameters each takes, read from the core's one
#: list (cpp/devcomp/config.hpp). "linear" is the published one; see docs/simulation.md.
SCHEDULES = dict(_core.SCHEDULES)
#: The value a schedule parameter takes when the schedule needs it and it is omitted.
SCHEDULE_DEFAULTS = {"onset": 0.5, "steepness": 10.0, "exponent": 2.0}
_SCHEDULE_FIELDS = ("schedule", "onset", "steepness", "exponent")
#: The settings only a task other than the quadruped takes, and their values; None: unstated,
#: which a MuJoCo task reads as "torque", "raw" and "scored" (docs/tasks.md, "Settings").
_TASK_SETTINGS = {"motor": ("servo", "torque"), "observations": ("scaled", "raw"), "faults": ("rank-last", "scored")}
#: The quadruped's body: the SimConfig fields that no other task reads.
BODY_FIELDS = (
    "dt",
    "gravity",
    "joint_range",
    "motor_speed",
    "motor_force",
    "touch",
    "light_clip",
    "slip",
    "max_contacts",
    "max_extent",
    "fault_fitness",
)


class Environment(NamedTuple):
    index: int  # type: ignore[assignment]  # a field, shadowing tuple.index on purpose
    name: str
    light_position: tuple
    light_size: tuple


#: The four light environments, in the order E = 1..4 uses them.
ENVIRONMENTS = tuple(
    Environment(i, name, tuple(centre), tuple(size)) for i, (name, centre, size) in enumerate(_core.ENVIRONMENTS)
)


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

    `faults` ("rank-last" or "scored") is how the engine ranks a genome with a faulted
    simulation: below every genome without one ("rank-last", what a new MuJoCo run states), or
    by its score like any other ("scored", what an unstated one means); the quadruped refuses it
    (its faulted simulation scores fault_fitness, the least a simulation can).

    `motor` ("servo" or "torque") and `observations` ("scaled" or "raw") are a MuJoCo task's
    settings (docs/tasks.md); the quadruped refuses them. None leaves them unstated, which a
    MuJoCo task reads as "torque" and "raw", what every config written before them meant; a new
    run states them (`Task.new_run_config`). `to_dict()` leaves unstated ones out, and a config
    that states one leaves out the quadruped's body fields (BODY_FIELDS) at their defaults.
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
    motor: str | None = None
    observations: str | None = None
    faults: str | None = None

    def __post_init__(self):
        for name, values in _TASK_SETTINGS.items():
            if getattr(self, name) not in (None, *values):
                raise ValueError(f"SimConfig.{name} must be one of {values} or None, got {getattr(self, name)!r}")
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
                value = float(checks.exact_number(f"SimConfig.{name}", value, "float"))
            object.__setattr__(self, name, value)
        if self.light_clip is not None:
            checks.exact_number("SimConfig.light_clip", self.light_clip, "float")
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
            elif field.name in _TASK_SETTINGS:
                continue  # a task's own (devcomp.tasks.mujoco), not the core's config
            else:
                # "int" or "float": annotations are strings under `from __future__ import annotations`
                kind = cast(str, field.type)
                setattr(native, field.name, checks.exact_number(f"SimConfig.{field.name}", value, kind))
        native.validate()
        return native

    def to_dict(self) -> dict:
        """The fields as a dict, `SimConfig(**d)` gives the config back.

        A linear (published) schedule is the default, written as absence, so
        the published robot's dict is fixed; any other schedule adds
        "schedule" and only the parameters it takes, after the other fields.
        """
        d = dataclasses.asdict(self)
        takes = SCHEDULES[self.schedule]
        for name in _SCHEDULE_FIELDS:
            if self.schedule == "linear" or (name != "schedule" and name not in takes):
                del d[name]
        # Unstated task settings are absent; a config that states one is a MuJoCo task's, which
        # never reads the quadruped's body, so its body fields are written only off their defaults.
        stated = [name for name in _TASK_SETTINGS if d[name] is not None]
        for name in _TASK_SETTINGS:
            if d[name] is None:
                del d[name]
        if stated:
            for name in BODY_FIELDS:
                if d[name] == getattr(_DEFAULT_BODY, name):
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


_DEFAULT_CONFIG = _DEFAULT_BODY = SimConfig()


def native_config(config: SimConfig | None) -> _core.SimConfig:
    """The core's config of `config` (None: the published robot); a ValueError for anything that
    is not a SimConfig."""
    if config is None:
        config = _DEFAULT_CONFIG
    if not isinstance(config, SimConfig):
        raise ValueError(f"config must be a devcomp.SimConfig, got {type(config).__name__}")
    return config._native()


def _matrix(name: str, value) -> np.ndarray:
    return checks.shaped(name, value, WEIGHT_SHAPE)


def _stack(name: str, value, n: int | None = None) -> np.ndarray:
    """A stack of weight matrices, (N, 5, 8); `n` fixes N when given."""
    return checks.shaped(name, value, (-1 if n is None else n,) + WEIGHT_SHAPE)


_ENVIRONMENT_NAMES = tuple(e.name for e in ENVIRONMENTS)


def _env_index(value, what: str = "env") -> int:
    """A quadruped environment index, one of its four lights."""
    return checks.env_index(value, what, _ENVIRONMENT_NAMES)


def evaluate(
    base, target=None, env: int = 0, config: SimConfig | None = None, record: bool = False, timing=None
) -> Evaluation:
    """Simulate one robot for `config.steps` steps in environment `env`.

    The weights develop from `base` at t = 0 to `target` at t = T-1 on `config.schedule`
    (linear unless set).

    Parameters
    ----------
    base : array_like, (5, 8)
        The weights at t = 0, W[i, o] from sensor neuron i to the motor of joint o.
    target : array_like, (5, 8), or None
        The weights at t = T-1; None: static weights (`base` throughout).
    env : int
        The environment, an index into `ENVIRONMENTS` (0 to 3).
    config : SimConfig or None
        The simulator's settings; None: the published robot's.
    record : bool
        Whether to keep the per-step arrays (light, touch, poses, ...) in the result.
    timing : array_like, (5, 8), or None
        The per-synapse onsets in [0, 1] of SimConfig(schedule="timed"): required for it and
        refused for the other schedules.

    Returns
    -------
    Evaluation
        The fitness, the fault (None unless the simulation went wrong) and, with `record`, the
        per-step arrays.

    Raises
    ------
    ValueError
        If an array has the wrong shape or values, `env` is not an environment, `config` is not a
        SimConfig, or `timing` does not go with the schedule; the message names the value.
    """
    base = _matrix("base", base)
    target = base if target is None else _matrix("target", target)
    timing = None if timing is None else _matrix("timing", timing)
    fitness, fault, arrays = _core.evaluate(
        base, target, _env_index(env), native_config(config), checks.flag("record", record), timing
    )
    return Evaluation(fitness, fault, **(arrays or {}))


def evaluate_batch(
    bases, targets=None, envs=0, config: SimConfig | None = None, threads: int | None = None, timings=None
) -> BatchResult:
    """Run N simulations in one native call on `threads` threads.

    Results are bit-identical to N calls of `evaluate`, whatever the thread count.

    Parameters
    ----------
    bases : array_like, (N, 5, 8)
        Each simulation's weights at t = 0 (as `evaluate`'s `base`).
    targets : array_like, (N, 5, 8), or None
        Each simulation's weights at t = T-1; None: static weights.
    envs : int or array_like of int, (N,)
        One environment for all, or one per simulation.
    config : SimConfig or None
        The simulator's settings, shared by all; None: the published robot's.
    threads : int or None
        Native threads to run on; None: every core.
    timings : array_like, (N, 5, 8), or None
        Per-synapse onsets for SimConfig(schedule="timed"), else None.

    Returns
    -------
    BatchResult
        `fitness` ((N,) float64) and `faults` ((N,) bool).

    Raises
    ------
    ValueError
        If an array has the wrong shape or values, an environment index or `threads` is out of
        range, or `config` is not a SimConfig; the message names the value and its index.
    """
    bases = _stack("bases", bases)
    n = bases.shape[0]
    targets = bases if targets is None else _stack("targets", targets, n)
    timings = None if timings is None else _stack("timings", timings, n)
    envs = checks.env_indices(envs, n, _ENVIRONMENT_NAMES)
    fitness, faults = _core.evaluate_batch(
        bases, targets, envs, native_config(config), checks.thread_count(threads), timings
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
    return _core.weight_schedule(base, target, native_config(config), timing)
