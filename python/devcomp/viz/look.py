"""The robot's look, shared by the figures and devcomp.web: legs, names, colours, and body poses
from the recorded quaternions."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..sim import CAPSULE_LENGTH, ENVIRONMENTS, HINGE_BODIES, TOUCH_BODIES, Environment, Evaluation

__all__ = [
    "LEGS",
    "TOUCH_NAMES",
    "JOINT_NAMES",
    "SENSOR_NAMES",
    "LEG_COLOURS",
    "TORSO_COLOUR",
    "LIGHT_COLOUR",
    "ENV_COLOURS",
    "LINESTYLES",
    "rotation_matrices",
    "capsule_ends",
    "environment_of",
]

#: The four legs in sensor order: (name, upper-leg body, lower-leg body). Leg k
#: carries touch sensor k and the hinges 2k (hip) and 2k+1 (knee); the bodies
#: come from the core's hinge table.
LEGS = tuple(
    (name, HINGE_BODIES[2 * k][1], HINGE_BODIES[2 * k + 1][1]) for k, name in enumerate(("+y", "-y", "+x", "-x"))
)
assert tuple(lower for _, _, lower in LEGS) == TOUCH_BODIES, "leg order must be the touch sensor order"
TOUCH_NAMES = tuple(f"foot {name}" for name, _, _ in LEGS)
JOINT_NAMES = tuple(f"{part} {name}" for name, _, _ in LEGS for part in ("hip", "knee"))
SENSOR_NAMES = TOUCH_NAMES + ("light",)  # the five inputs, in weight-row order

LEG_COLOURS = ("#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e")
TORSO_COLOUR = "#d62728"
LIGHT_COLOUR = "#f2c500"
ENV_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")
# Within one environment: static simulation solid, developing one dashed.
LINESTYLES = ("-", "--", ":", "-.")


def rotation_matrices(quaternions) -> np.ndarray:
    """(..., 4) unit quaternions (w, x, y, z), ODE's order, to (..., 3, 3) rotation matrices."""
    q = np.asarray(quaternions, dtype=float)
    matrices = Rotation.from_quat(q.reshape(-1, 4), scalar_first=True).as_matrix()
    return matrices.reshape(q.shape[:-1] + (3, 3))


def capsule_ends(evaluation: Evaluation) -> np.ndarray:
    """(T, 8, 2, 3): the two cap centres of capsules 1..8 at every step, centre -/+ L/2 along body z."""
    r = evaluation.recording()
    axis = rotation_matrices(r.body_quaternions[:, 1:9])[..., :, 2]
    centre = r.body_positions[:, 1:9]
    half = 0.5 * CAPSULE_LENGTH * axis
    return np.stack([centre - half, centre + half], axis=2)


def environment_of(evaluation: Evaluation) -> Environment | None:
    """The environment a recording ran in, read from the light box's first recorded position."""
    start = evaluation.recording().body_positions[0, 9]
    for env in ENVIRONMENTS:
        if np.allclose(start, env.light_position, atol=1e-9):
            return env
    return None
