"""The settings a MuJoCo task takes beyond the core's: the motor and the observations, what a new
run and an unstated setting mean, and how a scaled observation is computed."""

from __future__ import annotations

from ...sim import SimConfig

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
