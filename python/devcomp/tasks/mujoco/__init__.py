"""MuJoCo bodies from Gymnasium as tasks: one C++ call runs one whole episode on Gymnasium's own model,
with Gymnasium's reset, observation and reward to the bit, and MuJoCo stepped directly (docs/tasks.md).

`cheetah-dir` is HalfCheetah-v5 going forward or backward; `ant-dir` is Ant-v5 (without contact
forces in the observation) going +x, -x, +y or -y; `ant-dir-full` is ant-dir with episodes never cut
short by a fall. The controller is the paper's network, its sensors the observation and a direction
cue. Gymnasium and MuJoCo (the `tasks` extra) are imported when a task is first used; without them
every use raises TaskUnavailable naming the install.

The modules: `body` (a body's definition), `settings` (the motor and observations a task takes),
`simulator` (MuJoCo driven by the core), `task` (MujocoTask) and `bodies` (the built-in tasks).
"""

from __future__ import annotations

from .bodies import ANT_DIR, ANT_DIR_FULL, CHEETAH_DIR, X, Y
from .body import SERVO_DAMPING, Body, Direction, Within
from .settings import NEW_RUN, OBSERVATION_CLIP, SCALE_SDS, SD_FLOOR, UNSTATED, settings
from .simulator import FAULT_WARNINGS, INSTALL, WARNINGS, bad_gl
from .task import MujocoTask, TaskDefinition

__all__ = [
    "ANT_DIR",
    "ANT_DIR_FULL",
    "CHEETAH_DIR",
    "FAULT_WARNINGS",
    "INSTALL",
    "NEW_RUN",
    "OBSERVATION_CLIP",
    "SCALE_SDS",
    "SD_FLOOR",
    "SERVO_DAMPING",
    "UNSTATED",
    "WARNINGS",
    "X",
    "Y",
    "Body",
    "Direction",
    "MujocoTask",
    "TaskDefinition",
    "Within",
    "bad_gl",
    "settings",
]
