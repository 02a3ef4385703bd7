"""Any task's replays (`devcomp.tasks.Replay`, per-step arrays of the task's own choosing) as figures."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure

from ..tasks import Replay
from .look import ENV_COLOURS, LINESTYLES
from .weights import weights_panel

__all__ = ["RETURN_ARRAYS", "PATH_ARRAYS", "task_replay_plot", "task_timeseries_plot"]

#: arrays a task's replay may name that the overview draws in a panel of their own
RETURN_ARRAYS = ("rewards", "reward")
PATH_ARRAYS = ("torso_xy", "xy", "position_xy")


def _fitness_of(record: Replay) -> str:
    text = f"fitness {record.fitness:.6f}"
    return text + f" (fault: {record.fault})" if record.fault else text


def _named(arrays: dict, names: Sequence[str]) -> str | None:
    return next((n for n in names if n in arrays), None)


def task_replay_plot(
    records: Sequence[Replay], labels: Sequence[str], envs: Sequence[int] | None = None, title: str = ""
) -> Figure:
    """A task's replays side by side from whatever per-step arrays they hold: the sum of rewards so
    far (an array `rewards`), the path top down (`torso_xy`, (T, 2)), and each other 1-D array over
    the steps. Colour is the environment (`envs`, each replay's index; default: one each); within
    one environment the first replay solid and the next dashed (replay passes static, then developing)."""
    envs = list(range(len(records))) if envs is None else list(envs)
    if not len(labels) == len(envs) == len(records):
        raise ValueError(f"{len(labels)} labels and {len(envs)} environments for {len(records)} replays")
    arrays = records[0].arrays if records else {}
    reward, path = _named(arrays, RETURN_ARRAYS), _named(arrays, PATH_ARRAYS)
    lines = [n for n, a in arrays.items() if np.ndim(a) == 1 and n != reward]
    panels = ([reward] if reward else []) + lines
    fig = Figure(figsize=(12 if path else 8, 1.5 + 2.6 * max(1, len(panels))), layout="constrained")
    grid = fig.add_gridspec(max(1, len(panels)), 2 if path else 1)
    axes = [fig.add_subplot(grid[k, 0]) for k in range(len(panels))]
    top_down = fig.add_subplot(grid[:, 1]) if path else None
    styles: dict[int, int] = {}
    for record, label, env in zip(records, labels, envs):
        colour = ENV_COLOURS[env % len(ENV_COLOURS)]
        style = LINESTYLES[styles.get(env, 0) % len(LINESTYLES)]
        styles[env] = styles.get(env, 0) + 1
        text = f"{label}: {_fitness_of(record)}"
        for ax, name in zip(axes, panels):
            values = np.asarray(record.arrays[name], dtype=float)
            ax.plot(np.cumsum(values) if name == reward else values, color=colour, linestyle=style, lw=1.2, label=text)
        if top_down is not None and path is not None:
            xy = np.asarray(record.arrays[path], dtype=float)
            top_down.plot(xy[:, 0], xy[:, 1], color=colour, linestyle=style, lw=1.5, label=text)
            top_down.plot(*xy[0], "o", color=colour, markersize=6, markerfacecolor="white")
            top_down.plot(*xy[-1], "s", color=colour, markersize=6)
    for ax, name in zip(axes, panels):
        ax.set_ylabel("sum of rewards so far" if name == reward else name)
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color="0.6", lw=0.8)  # fitness and positions below zero are as real as above
    if axes:
        axes[-1].set_xlabel("step")
        axes[0].legend(fontsize=7, loc="best")
    if top_down is not None:
        top_down.set_title("path, top down (start o, end ■)")
        top_down.set_xlabel("x")
        top_down.set_ylabel("y")
        top_down.set_aspect("equal", adjustable="datalim")
        top_down.grid(True, alpha=0.3)
        if not axes:
            top_down.legend(fontsize=7)
    if not axes and top_down is None:
        ax = fig.add_subplot(grid[0, 0])
        ax.text(0.5, 0.5, "the task's replay records no per-step arrays", ha="center", transform=ax.transAxes)
        ax.set_axis_off()
    fig.suptitle(title or "replay")
    return fig


def task_timeseries_plot(
    record: Replay, title: str = "", weights: np.ndarray | None = None, synapses: int = 6
) -> Figure:
    """One replay's per-step arrays, a panel each (a 2-D array's columns as thin lines), and with
    `weights` ((T, inputs, outputs)) the developing synapses that move most."""
    names = list(record.arrays)
    rows = len(names) + (weights is not None)
    fig = Figure(figsize=(9, 1.5 + 2.0 * max(1, rows)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(max(1, rows), 1, sharex=True))
    for ax, name in zip(axes, names):
        values = np.asarray(record.arrays[name], dtype=float)
        ax.plot(values.reshape(len(values), -1), lw=0.8 if values.ndim > 1 else 1.2)
        ax.set_ylabel(name if values.ndim == 1 else f"{name} ({values.shape[1]} columns)")
        ax.grid(True, alpha=0.3)
    if weights is not None:
        weights_panel(axes[len(names)], np.asarray(weights), synapses)
    if not rows:
        axes[0].text(0.5, 0.5, "the task's replay records no per-step arrays", ha="center", transform=axes[0].transAxes)
    axes[-1].set_xlabel("step")
    fig.suptitle(title or _fitness_of(record))
    return fig
