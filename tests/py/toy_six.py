"""A toy task of six environments, more than the quadruped's four, written as a user would in their own
module (docs/extending.md): tests/py/toy_task.py's point on a line, its even environments cueing right
and its odd ones left. tests/py/test_cli.py runs it through every command line."""

from __future__ import annotations

from devcomp import tasks
from toy_task import PointLine


class PointSix(PointLine):
    name = "toy-six"
    label = "a point on a line, six cues (toy)"
    env_names = ("right", "left", "right-2", "left-2", "right-3", "left-3")

    def _run(self, base, target, env, config, record=False):
        return super()._run(base, target, env % 2, config, record)


SIX = tasks.register(PointSix())
