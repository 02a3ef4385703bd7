"""Tasks: the body a run evolves a controller for, as a registry like treatments, selection and
mutation (docs/extending.md). `quadruped` (the published robot) is the default; `cheetah-dir`,
`ant-dir` and `ant-dir-full` are MuJoCo bodies through Gymnasium (the `tasks` extra), registered
always and refused with the install to run when Gymnasium is missing.

    from devcomp.tasks import Task, register
    register(MyTask())
"""

from __future__ import annotations

from ..registry import Registry
from .base import Replay, Task, TaskUnavailable
from .mujoco import ANT_DIR, ANT_DIR_FULL, CHEETAH_DIR
from .quadruped import QUADRUPED

DEFAULT = "quadruped"


def _defined_by(task: Task):
    """What defines a task: its class, or for a task that is an instance of a general class (a
    MujocoTask) the `definition` it names, so that it comes from the module that made it."""
    return getattr(task, "definition", None) or type(task)


_REGISTRY: Registry[Task] = Registry("task", Task, defined_by=_defined_by)


def register(task: Task) -> Task:
    """Add a task; the same name again is refused unless it is the same definition."""
    if not task.name or not task.env_names:
        raise ValueError(f"a task needs a name and at least one environment, got {task.name!r}, {task.env_names!r}")
    return _REGISTRY.register(task)


def unregister(name: str) -> None:
    """Remove a task (for tests that register a toy one)."""
    _REGISTRY.unregister(name)


def get(name: str) -> Task:
    """The registered task `name`; a ValueError naming the registered ones otherwise."""
    return _REGISTRY.get(name)


def names() -> tuple[str, ...]:
    return _REGISTRY.names()


register(QUADRUPED)
register(CHEETAH_DIR)
register(ANT_DIR)
register(ANT_DIR_FULL)

__all__ = ["DEFAULT", "Replay", "Task", "TaskUnavailable", "get", "names", "register", "unregister"]
