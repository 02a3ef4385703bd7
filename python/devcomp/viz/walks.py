"""The quadruped's walks as static figures: torso paths top down, and sensor and motor traces."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ..sim import Environment, SimConfig
from .inputs import env_name, fitness_text, labelled, one_evaluation
from .look import ENV_COLOURS, JOINT_NAMES, LEG_COLOURS, LIGHT_COLOUR, LINESTYLES, TOUCH_NAMES, environment_of
from .weights import weights_panel

__all__ = ["trajectory_plot", "timeseries_plot"]


def trajectory_plot(
    behaviour,
    env=0,
    *,
    target=None,
    config: SimConfig | None = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
) -> Figure:
    """Top-down torso paths with the lights, start and end points, and each fitness in the legend.

    Left: the arena with the lights, at true scale. Right: the same paths
    zoomed, since a robot moves centimetres to metres while the lights are
    3 m away; a dotted arrow from the start points at each light (named in the legend). Colour is the
    environment; within one environment the first evaluation is drawn solid and
    the next dashed (replay passes static, then developing).
    """
    pairs = labelled(behaviour, env, target, config, labels)
    fig = Figure(figsize=(12, 6.8), layout="constrained")
    arena, zoom = fig.subplots(1, 2)
    count: dict[int, int] = {}
    lights: dict[int, tuple[Environment, str, np.ndarray]] = {}
    for label, evaluation in pairs:
        environment = environment_of(evaluation)
        key = -1 if environment is None else environment.index
        colour = ENV_COLOURS[key % len(ENV_COLOURS)]
        style = LINESTYLES[count.get(key, 0) % len(LINESTYLES)]
        count[key] = count.get(key, 0) + 1
        position = evaluation.recording().position
        if environment is not None:
            lights[key] = (environment, colour, position[0, :2])
        path = position[:, :2]
        for ax in (arena, zoom):
            ax.plot(
                path[:, 0],
                path[:, 1],
                linestyle=style,
                color=colour,
                linewidth=1.5,
                label=f"{label}: {fitness_text(evaluation)}",
            )
            ax.plot(*path[0], "o", color=colour, markersize=6, markerfacecolor="white")
            ax.plot(*path[-1], "s", color=colour, markersize=6)

    # the zoomed view frames the paths only (at least 10 cm across)
    every = np.concatenate([e.recording().position[:, :2] for _, e in pairs])
    centre = (every.min(axis=0) + every.max(axis=0)) / 2
    half = max(0.05, 0.6 * float(np.max(every.max(axis=0) - every.min(axis=0))))
    zoom.set_xlim(centre[0] - half, centre[0] + half)
    zoom.set_ylim(centre[1] - half, centre[1] + half)
    for environment, colour, start in lights.values():
        (x, y, _), (sx, sy, _) = environment.light_position, environment.light_size
        arena.add_patch(
            Rectangle((x - sx / 2, y - sy / 2), sx, sy, facecolor=LIGHT_COLOUR, edgecolor=colour, linewidth=2, zorder=3)
        )
        arena.annotate(
            f"light ({environment.name})", (x, y), textcoords="offset points", xytext=(0, 10), ha="center", fontsize=8
        )
        towards = np.array([x, y]) - start
        tip = start + towards / max(np.linalg.norm(towards), 1e-12) * 0.5 * half
        zoom.annotate("", tip, start, arrowprops=dict(arrowstyle="->", color=colour, linestyle=":"))
        # the arrow is named in the legend: a label on the panel could sit on a path
        arena.plot([], [], ":", color=colour, label=f"dotted arrow (zoomed): toward light ({environment.name})")

    # marker legend entries: shapes only, in grey
    arena.plot([], [], "o", color="grey", markerfacecolor="white", label="start")
    arena.plot([], [], "s", color="grey", label="end")
    arena.set_aspect("equal", adjustable="datalim")
    arena.margins(0.1)
    # below both panels, where it hides no light
    fig.legend(*arena.get_legend_handles_labels(), loc="outside lower center", ncol=2, fontsize=8)
    zoom.set_aspect("equal")
    for ax, name in ((arena, "arena"), (zoom, "paths, zoomed")):
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(name)
    fig.suptitle(title or "torso path, top down")
    return fig


def _touch_runs(column: np.ndarray) -> list[tuple[int, int]]:
    """(start, length) of each stretch of steps with the foot touching (value > 0)."""
    touching = np.concatenate([[False], column > 0, [False]])
    edges = np.flatnonzero(np.diff(touching.astype(np.int8)))
    return [(int(a), int(b - a)) for a, b in zip(edges[::2], edges[1::2])]


def timeseries_plot(
    behaviour,
    env=0,
    *,
    target=None,
    config: SimConfig | None = None,
    title: str | None = None,
    weights: np.ndarray | None = None,
    synapses: int = 6,
) -> Figure:
    """Light, the four feet as a gait diagram, the eight joint angles and the eight motor outputs;
    with `weights` ((T, 5, 8), `devcomp.sim.weight_schedule`), a panel of the developing weights:
    the `synapses` that move most, so the program that ran can be seen."""
    evaluation = one_evaluation(behaviour, env, target, config)
    r = evaluation.recording()
    steps = np.arange(len(r.light))
    ratios = [1, 0.8, 1.4, 1.4] + ([1.2] if weights is not None else [])
    fig = Figure(figsize=(9, 9 + 2 * (weights is not None)), layout="constrained")
    axes = fig.subplots(len(ratios), 1, sharex=True, gridspec_kw={"height_ratios": ratios})
    ax_light, ax_gait, ax_angle, ax_motor = axes[:4]
    if weights is not None:
        weights_panel(axes[4], np.asarray(weights), synapses)
    ax_light.plot(steps, r.light, color="black", linewidth=1)
    ax_light.set_ylabel("light 1/d²")

    for k in range(len(TOUCH_NAMES)):
        ax_gait.broken_barh(_touch_runs(r.touch[:, k]), (k - 0.4, 0.8), color=LEG_COLOURS[k])
    ax_gait.set_yticks(range(len(TOUCH_NAMES)), TOUCH_NAMES)
    ax_gait.set_ylim(len(TOUCH_NAMES) - 0.5, -0.5)
    ax_gait.set_ylabel("touching")

    for ax, values, unit in (
        (ax_angle, np.degrees(r.joint_angles), "joint angle (°)"),
        (ax_motor, r.motors, "motor output"),
    ):
        for o, name in enumerate(JOINT_NAMES):
            ax.plot(
                steps, values[:, o], color=LEG_COLOURS[o // 2], linestyle=LINESTYLES[o % 2], linewidth=1, label=name
            )
        ax.set_ylabel(unit)
    ax_motor.set_ylim(-1.05, 1.05)
    ax_angle.legend(ncol=4, fontsize=7, loc="upper right")
    axes[-1].set_xlabel("step")
    ax_motor.set_xlim(0, max(len(steps) - 1, 1))
    for ax in (ax_light, ax_angle, ax_motor):
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"{env_name(evaluation)}: {fitness_text(evaluation)}")
    return fig
