"""A MuJoCo body's definition: its Gymnasium environment, observation and reward terms (Body),
the ranges a healthy state keeps (Within) and the ways it is asked to go (Direction)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

#: kd = SERVO_DAMPING * kp: the servo pushes the joint's velocity toward (target - angle) / 0.2 s
SERVO_DAMPING = 0.2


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
