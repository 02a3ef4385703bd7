"""One MuJoCo task's simulation in this process, on Gymnasium's own model. The core does not link
MuJoCo: it calls mj_step, mj_forward, mj_resetData and mj_rnePostConstraint through pointers taken
here from the libmujoco that the `mujoco` package loaded, on the mjModel and mjData addresses of
its objects, with raw pointers to the mjData arrays it uses, whose sizes, types and strides are
checked here first. Each task makes its Gymnasium environment once per process, and one MjData
per thread of a batch, all sharing the environment's const mjModel."""

from __future__ import annotations

import collections
import ctypes
import glob
import os
from typing import Any, Protocol

import numpy as np

from ... import _core
from ...sim import SimConfig
from ..base import TaskUnavailable
from .body import Body, Direction
from .settings import OBSERVATION_CLIP, settings

INSTALL = "pip install 'devcomp[tasks]'"

#: The last messages MuJoCo warned with (HalfCheetah's XML deprecation, an unstable simulation's
#: reset). They are captured so that MuJoCo writes no MUJOCO_LOG.TXT into the working directory.
WARNINGS: collections.deque[str] = collections.deque(maxlen=100)

#: The warning counters whose increase in a step is a fault: MuJoCo found a bad position,
#: velocity or acceleration and reset the simulation silently.
FAULT_WARNINGS = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")


def gymnasium_and_mujoco(task: str):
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


class Simulated(Protocol):
    """What the simulator reads of a task (a MujocoTask): its body, directions, cue and scaling."""

    name: str
    body: Body
    directions: tuple[Direction, ...]

    def make_environment(self) -> Any: ...

    def cue(self, envs: int, env: int) -> tuple[float, ...]: ...

    def observation_scaling(self) -> tuple[list[float], list[float]]: ...


class Simulator:
    """One task's MuJoCo in this process: its Gymnasium environment (made once), the model's
    native description at each E, and one MjData per thread."""

    def __init__(self, task: Simulated):
        gymnasium, mujoco = gymnasium_and_mujoco(task.name)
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

    def servos(self, task: Simulated) -> list[_core.MujocoServo]:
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

    def native_body(self, task: Simulated, envs: int, config: SimConfig) -> _core.MujocoBody:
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
