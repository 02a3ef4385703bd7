"""A toy task written as a user would write one in their own module (docs/extending.md): a point on a
line that should go right or left, sensing its position and a direction cue, moved by the paper's
network with one motor. Pure numpy; tests/py/test_tasks.py runs it through every layer that takes a
task (runs, resume, studies, analysis, replay)."""

from __future__ import annotations

import numpy as np

from devcomp import sim, tasks
from devcomp.tasks import Replay, Task


class PointLine(Task):
    name = "toy-line"
    label = "a point on a line (toy)"
    env_names = ("right", "left")
    accepts = frozenset({"steps", "tau"})  # the published linear schedule only

    def shape(self, envs):
        return (2, 1)  # inputs: position, cue; outputs: one velocity

    def _run(self, base, target, env, config, record=False):
        cue = 1.0 if env == 0 else -1.0
        steps, last = config.steps, config.steps - 1
        x, m, total, xs = 0.0, np.zeros(1), 0.0, []
        for t in range(steps):
            w = (1.0 - t / last) * base + (1.0 - (last - t) / last) * target  # the core's linear schedule
            m = np.tanh(m + config.tau * (w.T @ np.array([x, cue])))
            x += 0.05 * float(m[0])
            total += cue * x
            xs.append(x)
        return total / steps, np.array(xs)

    def evaluate_batch(self, envs, bases, targets, env, config, threads=None, timings=None):
        bases = np.asarray(bases, dtype=float)
        targets = bases if targets is None else np.asarray(targets, dtype=float)
        env = np.broadcast_to(env, len(bases))
        fitness = np.array([self._run(b, t, int(e), config)[0] for b, t, e in zip(bases, targets, env)])
        return sim.BatchResult(fitness, np.zeros(len(bases), dtype=bool))

    def replay(self, envs, base, target, env, config, timing=None):
        fitness, xs = self._run(np.asarray(base), np.asarray(target), env, config)
        return Replay(fitness, None, len(xs), {"position": xs})


TOY = tasks.register(PointLine())
