"""The panel of developing weights w(t) that the quadruped's and any task's time series share."""

from __future__ import annotations

import numpy as np

from .look import JOINT_NAMES, SENSOR_NAMES

__all__ = ["synapse_name", "weights_panel"]


def synapse_name(i: int, o: int, shape: tuple[int, ...]) -> str:
    """The quadruped's synapses by sensor and joint; another controller's by input and output index."""
    if shape == (len(SENSOR_NAMES), len(JOINT_NAMES)):
        return f"{SENSOR_NAMES[i]} -> {JOINT_NAMES[o]}"
    return f"input {i} -> output {o}"


def weights_panel(ax, weights: np.ndarray, synapses: int) -> None:
    """w(t) ((T, inputs, outputs)) of the synapses whose weight moves most between the first and the last step."""
    flat = weights.reshape(len(weights), -1)
    moved = np.abs(flat[-1] - flat[0])
    for k in np.argsort(-moved, kind="stable")[:synapses]:
        i, o = divmod(int(k), weights.shape[2])
        ax.plot(np.arange(len(flat)), flat[:, k], linewidth=1.2, label=synapse_name(i, o, weights.shape[1:]))
    ax.set_ylabel("weight w(t)")
    ax.set_ylim(-1.05, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=3, fontsize=7, loc="upper right", title="developing synapses that move most", title_fontsize=7)
