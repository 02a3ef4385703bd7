"""MujocoTask: a Gymnasium MuJoCo body that must go in one of its directions, as a Task (its
settings, shapes, batches of episodes and replays), simulated by .simulator."""

from __future__ import annotations

import sys
import threading
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ... import _core, checks, sim
from ...sim import BatchResult, SimConfig
from ..base import Replay, Task
from .body import Body, Direction
from .settings import NEW_RUN, SCALE_SDS, SD_FLOOR
from .simulator import Simulator, gymnasium_and_mujoco


@dataclass(frozen=True)
class TaskDefinition:
    """Where a MujocoTask is defined, as the registry reads a definition."""

    __module__: str
    __qualname__: str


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
        self._simulator: Simulator | None = None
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
        gymnasium, _ = gymnasium_and_mujoco(self.name)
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

    def _simulate(self) -> Simulator:
        with self._lock:
            if self._simulator is None:
                self._simulator = Simulator(self)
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
