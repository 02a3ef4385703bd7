"""Types of devcomp._core, the pybind11 binding of cpp/devcomp (python/src/_core.cpp).

Private: use devcomp.sim, which shapes and checks the inputs. The arrays here
must already be C-contiguous float64 (int32 for envs) of the shapes given.
"""

import numpy as np
import numpy.typing as npt

N_SENSORS: int
N_MOTORS: int
N_BODIES: int
TORSO_SIZE: tuple[float, float, float]
CAPSULE_RADIUS: float
CAPSULE_LENGTH: float
TOUCH_BODIES: tuple[int, int, int, int]
HINGE_BODIES: tuple[tuple[int, int], ...]
# (name, light centre, light size) of each environment, in index order.
ENVIRONMENTS: list[tuple[str, list[float], list[float]]]
# Each schedule's name and the names of the parameters it takes, in the core's order
# (cpp/devcomp/config.hpp's DEVCOMP_SCHEDULES, the one list of them).
SCHEDULES: dict[str, tuple[str, ...]]

class SimConfig:
    dt: float
    gravity: float
    steps: int
    tau: float
    joint_range: float
    motor_speed: float
    motor_force: float
    signed_touch: bool
    light_clip: float
    slip: float
    max_contacts: int
    max_extent: float
    fault_fitness: float
    # One of SCHEDULES; setting an unknown name raises ValueError.
    schedule: str
    onset: float | None
    steepness: float | None
    exponent: float | None
    def __init__(self) -> None: ...
    # Raises ValueError naming the field and value.
    def validate(self) -> None: ...

# (fitness, fault message or None, per-step arrays or None when record is False)
def evaluate(
    base: npt.NDArray[np.float64],
    target: npt.NDArray[np.float64],
    env: int,
    config: SimConfig,
    record: bool,
    timing: npt.NDArray[np.float64] | None,
) -> tuple[float, str | None, dict[str, npt.NDArray[np.float64]] | None]: ...

# (fitness (n,) float64, faults (n,) bool); runs with the GIL released.
def evaluate_batch(
    bases: npt.NDArray[np.float64],
    targets: npt.NDArray[np.float64],
    envs: npt.NDArray[np.int32],
    config: SimConfig,
    threads: int,
    timings: npt.NDArray[np.float64] | None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]: ...

# The weights of every step, (config.steps, inputs, outputs): (5, 8) unless shape is given.
def weight_schedule(
    base: npt.NDArray[np.float64],
    target: npt.NDArray[np.float64],
    config: SimConfig,
    timing: npt.NDArray[np.float64] | None,
    shape: tuple[int, int] | None = None,
) -> npt.NDArray[np.float64]: ...

# --- MuJoCo episodes (cpp/devcomp/mujoco_episode.hpp); devcomp.tasks.mujoco gives the addresses ---

class MujocoRange:
    # a range a healthy state keeps (cpp/devcomp/mujoco_episode.hpp)
    first: int
    count: int
    low: float
    high: float
    strict: bool
    def __init__(self, first: int, count: int, low: float, high: float, strict: bool) -> None: ...

class MujocoMotor:
    torque: MujocoMotor
    servo: MujocoMotor

class MujocoServo:
    # one actuator's servo on its joint (cpp/devcomp/mujoco_episode.hpp)
    qpos: int
    dof: int
    low: float
    rest: float
    high: float
    kp: float
    kd: float
    ctrl_low: float
    ctrl_high: float
    def __init__(
        self,
        qpos: int,
        dof: int,
        low: float,
        rest: float,
        high: float,
        kp: float,
        kd: float,
        ctrl_low: float,
        ctrl_high: float,
    ) -> None: ...

class MujocoBody:
    # the const mjModel* address
    model: int
    nq: int
    nv: int
    nu: int
    nbody: int
    frame_skip: int
    dt: float
    observed_qpos_from: int
    init_qpos: list[float]
    init_qvel: list[float]
    velocity_body: int
    velocity_qpos: int
    ctrl_cost_weight: float
    torso: int
    healthy_finite: bool
    healthy_ranges: list[MujocoRange]
    healthy_reward: float
    observed_qvel_limit: float
    contact_cost_weight: float
    contact_force_low: float
    contact_force_high: float
    terminate_when_unhealthy: bool
    motor: MujocoMotor
    servos: list[MujocoServo]
    observation_centre: list[float]
    observation_scale: list[float]
    observation_clip: float
    fault_warnings: list[int]
    fault_warning_names: list[str]
    # (inputs, outputs) of the controller: observation + cue, actuators
    shape: tuple[int, int]
    def __init__(self) -> None: ...
    # Addresses of mj_step, mj_forward, mj_resetData, mj_rnePostConstraint.
    def set_functions(self, step: int, forward: int, reset_data: int, rne_post_constraint: int) -> None: ...
    # Each environment as (axis 0 x / 1 y, sign +1 / -1, cue values).
    def set_directions(self, directions: list[tuple[int, float, list[float]]]) -> None: ...
    def validate(self) -> None: ...

class MujocoData:
    # Addresses into one mjData; warning_stride in ints.
    def __init__(
        self,
        data: int,
        qpos: int,
        qvel: int,
        ctrl: int,
        xpos: int,
        cfrc_ext: int,
        warning_number: int,
        warning_stride: int,
    ) -> None: ...

# (fitness, steps scored, ended, fault message or None, per-step arrays or None)
def mujoco_evaluate(
    body: MujocoBody,
    data: MujocoData,
    base: npt.NDArray[np.float64],
    target: npt.NDArray[np.float64],
    env: int,
    config: SimConfig,
    record: bool,
    timing: npt.NDArray[np.float64] | None,
) -> tuple[float, int, bool, str | None, dict[str, npt.NDArray[np.float64]] | None]: ...

# (fitness (n,) float64, faults (n,) bool), one thread per MjData; runs with the GIL released.
def mujoco_evaluate_batch(
    body: MujocoBody,
    data: list[MujocoData],
    bases: npt.NDArray[np.float64],
    targets: npt.NDArray[np.float64],
    envs: npt.NDArray[np.int32],
    config: SimConfig,
    timings: npt.NDArray[np.float64] | None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]: ...
