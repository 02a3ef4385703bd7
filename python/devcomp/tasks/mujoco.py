"""MuJoCo bodies from Gymnasium as tasks: one C++ call runs one whole episode on Gymnasium's own model,
with Gymnasium's reset, observation and reward to the bit, and MuJoCo stepped directly (docs/tasks.md).

`cheetah-dir` is HalfCheetah-v5 going forward or backward; `ant-dir` is Ant-v5 (without contact
forces in the observation) going +x, -x, +y or -y. The controller is the paper's network, its
sensors the unscaled observation and a direction cue. Gymnasium and MuJoCo (the `tasks` extra) are
imported when a task is first used; without them every use raises TaskUnavailable naming the install.

The core does not link MuJoCo: it calls mj_step, mj_forward, mj_resetData and mj_rnePostConstraint
through pointers taken here from the libmujoco that the `mujoco` package loaded, on the mjModel and
mjData addresses of its objects, with raw pointers to the mjData arrays it uses, whose sizes,
types and strides are checked here first. Each task makes its Gymnasium environment once per
process, and one MjData per thread of a batch, all sharing the environment's const mjModel.
"""

from __future__ import annotations

import collections
import ctypes
import glob
import math
import os
import sys
import threading
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .. import _core, checks, sim
from ..sim import BatchResult, SimConfig
from .base import Replay, Task, TaskUnavailable

INSTALL = "pip install 'devcomp[tasks]'"

#: The last messages MuJoCo warned with (HalfCheetah's XML deprecation, an unstable simulation's
#: reset). They are captured so that MuJoCo writes no MUJOCO_LOG.TXT into the working directory.
WARNINGS: collections.deque[str] = collections.deque(maxlen=100)

#: The warning counters whose increase in a step is a fault: MuJoCo found a bad position,
#: velocity or acceleration and reset the simulation silently.
FAULT_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")


#: kd = SERVO_DAMPING * kp: the servo pushes the joint's velocity toward (target - angle) / 0.2 s
SERVO_DAMPING = 0.2
#: a scaled observation element is clip((o - mean) / (SCALE_SDS * max(sd, SD_FLOOR)), -1, 1)
SCALE_SDS = 3.0
SD_FLOOR = 0.01
OBSERVATION_CLIP = 1.0
#: what a new run states (Task.new_run_config); an unstated setting is the one before it existed
NEW_RUN = {"motor": "servo", "observations": "scaled", "faults": "rank-last"}
UNSTATED = {"motor": "torque", "observations": "raw"}


def settings(config: SimConfig) -> tuple[str, str]:
    """(motor, observations) of `config` on a MuJoCo task: an unstated one is "torque" or "raw"."""
    motor = UNSTATED["motor"] if config.motor is None else config.motor
    observations = UNSTATED["observations"] if config.observations is None else config.observations
    return motor, observations


@dataclass(frozen=True)
class TaskDefinition:
    """Where a MujocoTask is defined, as the registry reads a definition."""

    __module__: str
    __qualname__: str


@dataclass(frozen=True)
class Within:
    """A range a healthy state keeps: low <= x <= high (strict: low < x < high) for x in
    state[first:first + count], the state being qpos then qvel (Gymnasium's state_vector())."""

    first: int
    count: int
    low: float
    high: float
    strict: bool = False


@dataclass(frozen=True)
class Direction:
    """One environment: the way the body must go."""

    name: str
    axis: int  # 0 x, 1 y
    sign: float  # +1.0 or -1.0


@dataclass(frozen=True)
class Body:
    """A Gymnasium MuJoCo environment: its observation, and its reward as Gymnasium v5's terms,
    (velocity + healthy) - (control + contact), each present or not (docs/tasks.md, "Reward")."""

    env_id: str
    make_kwargs: tuple[tuple[str, Any], ...]
    observations: int  # len(obs): qpos[observed_qpos_from:] then qvel
    actuators: int
    observed_qpos_from: int
    ctrl_cost_weight: float
    #: the velocity term: of this body's xpos along the environment's axis, or (None) of
    #: qpos[velocity_qpos] (x only)
    velocity_body: int | None = None
    velocity_qpos: int = 0
    #: the healthy term (present when either is asked): healthy_reward while every range
    #: holds, and qpos and qvel are finite with healthy_finite
    healthy_ranges: tuple[Within, ...] = ()
    healthy_finite: bool = False
    healthy_reward: float = 0.0
    terminate_when_unhealthy: bool = False
    #: the contact term, present when its weight is not 0
    contact_cost_weight: float = 0.0
    contact_force_range: tuple[float, float] = (-1.0, 1.0)
    #: the observation's qvel is clip(qvel, -limit, limit) (Hopper's and Walker2d's 10)
    observed_qvel_limit: float = math.inf
    #: the servo's kd / kp in seconds (docs/tasks.md, "The motor")
    servo_damping: float = SERVO_DAMPING
    #: the calibration's mean and standard deviation of each observation element
    #: (scripts/calibrate_tasks.py); () until calibrated
    observation_mean: tuple[float, ...] = ()
    observation_sd: tuple[float, ...] = ()


def _modules(task: str):
    """(gymnasium, mujoco), imported on first use; TaskUnavailable naming the install otherwise."""
    try:
        import gymnasium
        import mujoco
    except ImportError as error:
        raise TaskUnavailable(f"task {task} needs Gymnasium with MuJoCo ({error.name} is missing): {INSTALL}") from None
    except RuntimeError as error:  # mujoco checks MUJOCO_GL as it is imported
        raise TaskUnavailable(bad_gl(error)) from None
    _capture_warnings(mujoco)
    return gymnasium, mujoco


def bad_gl(error: BaseException) -> str:
    """What an invalid MUJOCO_GL, refused by `import mujoco`, is told as: the value and what to do."""
    return (
        f"MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r} is not a value MuJoCo takes ({error}): unset it "
        "(simulating needs no renderer; replay renders with egl), or give egl, osmesa or glfw"
    )


_captured = False


def _capture_warnings(mujoco) -> None:
    global _captured
    if not _captured:
        mujoco.set_mju_user_warning(WARNINGS.append)
        _captured = True


def _library_functions(mujoco) -> tuple[int, int, int, int]:
    """The addresses of mj_step, mj_forward, mj_resetData, mj_rnePostConstraint in the libmujoco
    the `mujoco` package loaded (the same file, so the same library in this process)."""
    folder = os.path.dirname(mujoco.__file__)
    paths = sorted(glob.glob(os.path.join(folder, "libmujoco.so*")))
    try:
        with open("/proc/self/maps") as maps:  # Linux: the files this process has mapped
            loaded = {os.path.realpath(line.split()[-1]) for line in maps if "libmujoco" in line}
        paths = [p for p in paths if os.path.realpath(p) in loaded]
    except OSError:
        pass
    path = paths[0] if len(paths) == 1 else None
    if path is None:
        raise TaskUnavailable(
            f"the mujoco package in {folder} loaded no one libmujoco found there; reinstall it: {INSTALL}"
        )
    lib = ctypes.CDLL(path)
    names = ("mj_step", "mj_forward", "mj_resetData", "mj_rnePostConstraint")
    return tuple(ctypes.cast(getattr(lib, n), ctypes.c_void_p).value for n in names)  # type: ignore[return-value]


def _view(data, name: str, shape: tuple[int, ...], dtype=np.float64) -> int:
    """The address of an mjData array, checked to be the C-contiguous block the core assumes, and a
    view into the mjData (the same address when read again), not a copy."""
    array = getattr(data, name)
    view = array.ctypes.data == getattr(data, name).ctypes.data
    if array.dtype != dtype or array.shape != shape or not array.flags["C_CONTIGUOUS"] or not view:
        raise RuntimeError(
            f"MjData.{name} is {array.dtype} {array.shape} (contiguous: {array.flags['C_CONTIGUOUS']}, "
            f"a view: {view}), the core needs a C-contiguous {np.dtype(dtype)} {shape} view"
        )
    return int(array.ctypes.data)


def _native_data(mujoco, model, data) -> _core.MujocoData:
    number = data.warning.number  # mjWarningStat {int lastinfo; int number;}: every 8 bytes
    if number.dtype != np.int32 or number.shape != (int(mujoco.mjtWarning.mjNWARNING),) or number.strides != (8,):
        raise RuntimeError(
            f"MjData.warning.number is {number.dtype} {number.shape} strides {number.strides}, "
            "the core needs int32 every 8 bytes"
        )
    return _core.MujocoData(
        data=int(data._address),
        qpos=_view(data, "qpos", (model.nq,)),
        qvel=_view(data, "qvel", (model.nv,)),
        ctrl=_view(data, "ctrl", (model.nu,)),
        xpos=_view(data, "xpos", (model.nbody, 3)),
        cfrc_ext=_view(data, "cfrc_ext", (model.nbody, 6)),
        warning_number=int(number.ctypes.data),
        warning_stride=number.strides[0] // number.itemsize,
    )


class _Simulator:
    """One task's MuJoCo in this process: its Gymnasium environment (made once), the model's
    native description at each E, and one MjData per thread."""

    def __init__(self, task: MujocoTask):
        gymnasium, mujoco = _modules(task.name)
        env = task.make_environment()
        unwrapped = env.unwrapped
        model = unwrapped.model
        body = task.body
        got = (env.observation_space.shape, env.action_space.shape)
        if got != ((body.observations,), (body.actuators,)):
            raise RuntimeError(
                f"task {task.name}: {body.env_id} has observation and action shapes {got}, "
                f"not the ({body.observations},) and ({body.actuators},) this task is written for"
            )
        self.mujoco, self.env, self.model = mujoco, env, model
        self.functions = _library_functions(mujoco)
        self.init_qpos = [float(x) for x in unwrapped.init_qpos]
        self.init_qvel = [float(x) for x in unwrapped.init_qvel]
        self.frame_skip, self.dt = int(unwrapped.frame_skip), float(unwrapped.dt)
        self.data: list[tuple[Any, _core.MujocoData]] = []
        self.bodies: dict[tuple[int, str, str], _core.MujocoBody] = {}

    def servos(self, task: MujocoTask) -> list[_core.MujocoServo]:
        """Each actuator's servo on its joint (docs/tasks.md, "The motor"): the target range is
        the joint's jnt_range, its rest angle init_qpos put inside it, kp = (control range) /
        (joint range), kd = servo_damping * kp."""
        m, mujoco = self.model, self.mujoco
        servos = []
        for i in range(m.nu):
            joint = int(m.actuator_trnid[i, 0])
            if int(m.actuator_trntype[i]) != int(mujoco.mjtTrn.mjTRN_JOINT) or int(m.jnt_type[joint]) not in (
                int(mujoco.mjtJoint.mjJNT_HINGE),
                int(mujoco.mjtJoint.mjJNT_SLIDE),
            ):
                raise RuntimeError(f"task {task.name}: actuator {i} does not drive one hinge or slide joint")
            if not (m.jnt_limited[joint] and m.actuator_ctrllimited[i]):
                raise RuntimeError(f"task {task.name}: actuator {i} or its joint has no range for a servo")
            low, high = (float(x) for x in m.jnt_range[joint])
            ctrl_low, ctrl_high = (float(x) for x in m.actuator_ctrlrange[i])
            qpos, dof = int(m.jnt_qposadr[joint]), int(m.jnt_dofadr[joint])
            rest = min(max(self.init_qpos[qpos], low), high)
            kp = (ctrl_high - ctrl_low) / (high - low)
            kd = task.body.servo_damping * kp
            servos.append(_core.MujocoServo(qpos, dof, low, rest, high, kp, kd, ctrl_low, ctrl_high))
        return servos

    def native_body(self, task: MujocoTask, envs: int, config: SimConfig) -> _core.MujocoBody:
        motor, observations = settings(config)
        key = (envs, motor, observations)
        if key not in self.bodies:
            b, m = task.body, self.model
            native = _core.MujocoBody()
            native.model = int(m._address)
            native.set_functions(*self.functions)
            native.nq, native.nv, native.nu, native.nbody = m.nq, m.nv, m.nu, m.nbody
            native.frame_skip, native.dt = self.frame_skip, self.dt
            native.observed_qpos_from = b.observed_qpos_from
            native.init_qpos, native.init_qvel = self.init_qpos, self.init_qvel
            native.velocity_body = -1 if b.velocity_body is None else b.velocity_body
            native.velocity_qpos = b.velocity_qpos
            native.ctrl_cost_weight = b.ctrl_cost_weight
            native.torso = 1  # Gymnasium's main_body
            native.healthy_ranges = [
                _core.MujocoRange(r.first, r.count, r.low, r.high, r.strict) for r in b.healthy_ranges
            ]
            native.healthy_finite = b.healthy_finite
            native.healthy_reward = b.healthy_reward
            native.observed_qvel_limit = b.observed_qvel_limit
            native.contact_cost_weight = b.contact_cost_weight
            native.contact_force_low, native.contact_force_high = b.contact_force_range
            native.terminate_when_unhealthy = b.terminate_when_unhealthy
            native.fault_warnings = [int(getattr(self.mujoco.mjtWarning, w)) for w in FAULT_WARNINGS]
            native.fault_warning_names = list(FAULT_WARNINGS)
            native.set_directions(
                [(d.axis, d.sign, list(task.cue(envs, e))) for e, d in enumerate(task.directions[:envs])]
            )
            native.motor = getattr(_core.MujocoMotor, motor)
            if motor == "servo":
                native.servos = self.servos(task)
            if observations == "scaled":
                native.observation_centre, native.observation_scale = task.observation_scaling()
                native.observation_clip = OBSERVATION_CLIP
            native.validate()
            self.bodies[key] = native
        return self.bodies[key]

    def native_data(self, threads: int) -> list[_core.MujocoData]:
        while len(self.data) < threads:
            data = self.mujoco.MjData(self.model)
            self.data.append((data, _native_data(self.mujoco, self.model, data)))
        return [native for _, native in self.data[:threads]]


class MujocoTask(Task):
    """A Gymnasium MuJoCo body that must go in one of its `directions`, one controller for all.

    `module` is the module that defines the task, which a run records for its readers to import
    (default: the module that makes it, as `collections.namedtuple` finds its own).
    """

    accepts = frozenset(
        {"steps", "tau", "schedule", "onset", "steepness", "exponent", "motor", "observations", "faults"}
    )

    def __init__(self, name: str, label: str, body: Body, directions: tuple[Direction, ...], module: str | None = None):
        self.name, self.label, self.body, self.directions = name, label, body, tuple(directions)
        # The module that defines the task (by default the one that made it, as namedtuple finds
        # its own): a run of a task from a user's module records that module for its readers.
        module = sys._getframe(1).f_globals.get("__name__", "__main__") if module is None else module
        self.definition = TaskDefinition(module, f"MujocoTask[{name}]")
        self.env_names = tuple(d.name for d in self.directions)
        self._simulator: _Simulator | None = None
        self._lock = threading.Lock()  # one call at a time uses the MjData

    # A pool pickles the task to its workers: each makes its own environment there.
    def __getstate__(self):
        state = dict(self.__dict__)
        state["_simulator"] = None
        del state["_lock"]
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._lock = threading.Lock()

    def make_environment(self):
        """The Gymnasium environment whose model, reset state and frame skip the task uses; a
        subclass may change the model here (tests drive one unstable so)."""
        gymnasium, _ = _modules(self.name)
        return gymnasium.make(self.body.env_id, reset_noise_scale=0.0, **dict(self.body.make_kwargs))

    def check_available(self) -> None:
        self._simulate()

    def new_run_config(self, config: SimConfig) -> SimConfig:
        """`config` with an unstated motor and observations set to what a new run takes: the
        servo and scaled observations (NEW_RUN), raw ones for a body without a calibration."""
        motor = NEW_RUN["motor"] if config.motor is None else config.motor
        scaled = NEW_RUN["observations"] if self.calibrated else "raw"
        observations = scaled if config.observations is None else config.observations
        faults = NEW_RUN["faults"] if config.faults is None else config.faults  # a faulted genome ranks last
        return replace(config, motor=motor, observations=observations, faults=faults)

    @property
    def calibrated(self) -> bool:
        """Whether the body holds an observation calibration (one mean and sd an element)."""
        n = self.body.observations
        return len(self.body.observation_mean) == n and len(self.body.observation_sd) == n

    def check_config(self, config: SimConfig, named=()) -> None:
        super().check_config(config, named)
        if config.observations == "scaled" and not self.calibrated:
            raise ValueError(
                f"task {self.name} has no observation calibration for observations='scaled' "
                "(scripts/calibrate_tasks.py computes one); take observations='raw'"
            )

    def observation_scaling(self) -> tuple[list[float], list[float]]:
        """(centre, scale) of each observation element: the calibration's mean, and SCALE_SDS
        times its standard deviation floored at SD_FLOOR."""
        body = self.body
        if not self.calibrated:
            raise ValueError(f"task {self.name} has no observation calibration: observations='raw' runs it unscaled")
        return list(body.observation_mean), [SCALE_SDS * max(sd, SD_FLOOR) for sd in body.observation_sd]

    def _simulate(self) -> _Simulator:
        with self._lock:
            if self._simulator is None:
                self._simulator = _Simulator(self)
            return self._simulator

    def cue(self, envs: int, env: int) -> tuple[float, ...]:
        """The cue inputs in environment `env` at E = `envs`: the direction's sign where the first
        E directions lie on one axis, else the unit direction (x, y)."""
        direction = self.directions[env]
        if len({d.axis for d in self.directions[:envs]}) == 1:
            return (direction.sign,)
        return tuple(direction.sign if direction.axis == axis else 0.0 for axis in (0, 1))

    def shape(self, envs: int) -> tuple[int, int]:
        envs = self._check_envs(envs)
        return (self.body.observations + len(self.cue(envs, 0)), self.body.actuators)

    def _check_envs(self, envs) -> int:
        if (
            isinstance(envs, (bool, np.bool_))
            or not isinstance(envs, (int, np.integer))
            or not 1 <= envs <= self.max_envs
        ):
            raise ValueError(f"task {self.name} has E = 1 to {self.max_envs} environments, got {envs!r}")
        return int(envs)

    def _of(self, envs: int) -> tuple[tuple[str, ...], str]:
        """The environments at E = `envs`, and how an error names whose they are."""
        return self.env_names[:envs], f" of {self.name} at E = {envs}"

    def _native_config(self, config: SimConfig | None) -> _core.SimConfig:
        native = sim.native_config(config)  # names a config that is not a SimConfig
        self.check_config(SimConfig() if config is None else config)
        return native

    def evaluate_batch(self, envs, bases, targets, env, config, threads=None, timings=None) -> BatchResult:
        simulator = self._simulate()
        envs = self._check_envs(envs)
        inputs, outputs = self.shape(envs)
        bases = checks.shaped("bases", bases, (-1, inputs, outputs))
        n = bases.shape[0]
        targets = bases if targets is None else checks.shaped("targets", targets, (n, inputs, outputs))
        timings = None if timings is None else checks.shaped("timings", timings, (n, inputs, outputs))
        indices = checks.env_indices(env, n, *self._of(envs))
        native = self._native_config(config)
        threads = checks.thread_count(threads)
        with self._lock:
            body = simulator.native_body(self, envs, config or SimConfig())
            data = simulator.native_data(max(1, min(threads, n)))
            fitness, faults = _core.mujoco_evaluate_batch(body, data, bases, targets, indices, native, timings)
        return BatchResult(fitness, faults)

    def replay(self, envs, base, target, env, config, timing=None) -> Replay:
        """One episode with its per-step arrays: qpos (T, nq) and qvel (T, nv) at sensing time,
        sensors (T, inputs) as the network sensed them, motors (T, actuators) the network's motor
        values, controls (T, frame_skip * actuators) data.ctrl at each mj_step of the step, rewards (T,),
        torso_xy (T, 2)."""
        simulator = self._simulate()
        envs = self._check_envs(envs)
        inputs, outputs = self.shape(envs)
        base = checks.shaped("base", base, (inputs, outputs))
        target = base if target is None else checks.shaped("target", target, (inputs, outputs))
        timing = None if timing is None else checks.shaped("timing", timing, (inputs, outputs))
        index = checks.env_index(env, "env", *self._of(envs))
        native = self._native_config(config)
        with self._lock:
            body = simulator.native_body(self, envs, config or SimConfig())
            data = simulator.native_data(1)[0]
            fitness, steps, _, fault, arrays = _core.mujoco_evaluate(
                body, data, base, target, index, native, True, timing
            )
        return Replay(fitness, fault, steps, dict(arrays or {}))

    def weight_schedule(self, envs, base, target, config, timing=None) -> np.ndarray:
        """The weights of every step, (T, inputs, outputs), as an episode's network uses them: row 0
        is `base`, row T-1 `target` (devcomp.sim.weight_schedule for this task's shape)."""
        envs = self._check_envs(envs)
        shape = self.shape(envs)
        base = checks.shaped("base", base, shape)
        target = base if target is None else checks.shaped("target", target, shape)
        timing = None if timing is None else checks.shaped("timing", timing, shape)
        return _core.weight_schedule(base, target, self._native_config(config), timing, shape)

    def describe(self) -> dict[str, Any]:
        return {**super().describe(), "gymnasium": self.body.env_id}


X, Y = 0, 1

CHEETAH_DIR = MujocoTask(
    "cheetah-dir",
    "HalfCheetah-v5 forward or backward (MuJoCo)",
    Body(
        "HalfCheetah-v5",
        (),
        observations=17,
        actuators=6,
        observed_qpos_from=1,
        ctrl_cost_weight=0.1,
        # scripts/calibrate_tasks.py
        observation_mean=(
            -0.13247706498216494,
            0.04085781713686018,
            0.03183858143862887,
            0.03463024891075883,
            0.004722187078789758,
            -0.06359567545964558,
            -0.03393807612240476,
            -0.08652497181206331,
            0.011082403064819196,
            -0.007332836827067111,
            -0.0009477567632309067,
            -0.00035943159658151076,
            -0.00551394116753803,
            -0.00866728559514791,
            -0.0020268706309715893,
            0.014940942494354245,
            0.007917744660866925,
        ),
        observation_sd=(
            0.04694647866085059,
            0.0792200108229627,
            0.1955963712102697,
            0.21283672988202113,
            0.18626027645072296,
            0.2547219110706515,
            0.23261557690631807,
            0.16693119921540253,
            0.16453297426291355,
            0.27253578154971164,
            0.2672462414986885,
            0.6897006428371728,
            0.7088807756019352,
            0.5918417367083765,
            0.7863695573449,
            0.9538826116006756,
            0.4590273218460898,
        ),
    ),
    (Direction("forward", X, 1.0), Direction("backward", X, -1.0)),
)

ANT_DIR = MujocoTask(
    "ant-dir",
    "Ant-v5 along +x, -x, +y or -y (MuJoCo)",
    Body(
        "Ant-v5",
        (("include_cfrc_ext_in_observation", False),),
        observations=27,
        actuators=8,
        observed_qpos_from=2,
        ctrl_cost_weight=0.5,
        velocity_body=1,  # the torso: Gymnasium's x_velocity and y_velocity
        healthy_ranges=(Within(2, 1, 0.2, 1.0),),  # z
        healthy_finite=True,
        healthy_reward=1.0,
        contact_cost_weight=5e-4,
        contact_force_range=(-1.0, 1.0),
        terminate_when_unhealthy=True,
        # scripts/calibrate_tasks.py
        observation_mean=(
            0.5194732067391595,
            0.8780703022453626,
            -0.00658578576355775,
            -0.005400471939940068,
            0.041214164723260505,
            -0.008472879751030131,
            0.8420430717007757,
            -0.028210269007821132,
            -0.7286692162558807,
            0.0088435669829572,
            -0.7752965235215514,
            -0.0030900262102401535,
            0.7460193256694447,
            0.013071411679349876,
            0.003929566151316696,
            -0.008123538653293691,
            -0.000801591017331418,
            -2.5273401659009343e-05,
            0.007110303375893539,
            -0.0011527780407637024,
            0.013994371753167463,
            -0.0005948516877740796,
            -0.011176312859326054,
            0.0008364520253355273,
            -0.011637090977516761,
            -0.0009069144095354046,
            0.011641382815960374,
        ),
        observation_sd=(
            0.05728368122387615,
            0.29767366544099555,
            0.06182116176721873,
            0.055431783284027314,
            0.36292871136389543,
            0.38433609967526505,
            0.27677684910789474,
            0.38095700290623524,
            0.2656426206699462,
            0.3876239846992328,
            0.2788262851521025,
            0.3985124168745617,
            0.2475806183782346,
            0.22437503896153396,
            0.18717644276762502,
            0.17686925660774017,
            0.27753620157552805,
            0.1920071631766154,
            0.27043337580594146,
            0.6608593642945739,
            0.6013774778749683,
            0.7494698991335187,
            0.5345006706934188,
            0.7456419703201863,
            0.4669217444206217,
            0.6674794553286303,
            0.5431025910755372,
        ),
    ),
    (Direction("+x", X, 1.0), Direction("-x", X, -1.0), Direction("+y", Y, 1.0), Direction("-y", Y, -1.0)),
)

# ant-dir with every episode its full length: a fall costs the healthy reward of the steps after it
# instead of ending the episode. Under ant-dir's termination, with the paper's network, the control
# cost of near-saturated motors exceeds the healthy reward, so falling at once beats staying up
# (docs/results/tasks.md); without termination every genome is scored over 1000 steps.
ANT_DIR_FULL = MujocoTask(
    "ant-dir-full",
    "Ant-v5 along +x, -x, +y or -y, episodes never cut short by a fall (MuJoCo)",
    replace(
        ANT_DIR.body,
        make_kwargs=ANT_DIR.body.make_kwargs + (("terminate_when_unhealthy", False),),
        terminate_when_unhealthy=False,
    ),
    ANT_DIR.directions,
)
