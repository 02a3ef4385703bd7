"""See what a genome does: top-down paths, sensor and motor traces, a rendered walk.

One idea: matplotlib pictures of recorded walks, and the robot's look they share with
devcomp.web (legs, names, colours, body poses from the recorded quaternions). The
browser page is devcomp.web; which pictures a replay writes is devcomp.replay.
Another task's replays (`devcomp.tasks.Replay`, per-step arrays of the task's own
choosing) are drawn by `task_replay_plot` and `task_timeseries_plot`; a MuJoCo body's
rendered frames are devcomp.replay.render.

Every function takes either recorded evaluations (`devcomp.evaluate(...,
record=True)`) or a 5x8 weight matrix plus `env` (and optionally `target` for
developing weights), which it simulates itself. Figures are plain
`matplotlib.figure.Figure` objects, never pyplot ones, so nothing needs a
display and a loop of plots leaks no global state. In a notebook:

    w = np.clip(np.random.default_rng(0).normal(size=(5, 8)), -1, 1)
    viz.trajectory_plot(w, env=[0, 1])        # both environments, top down
    viz.timeseries_plot(w, env=0); viz.animate(w, "walk.gif", env=0)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import cast

import numpy as np
from matplotlib import animation
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from mpl_toolkits.mplot3d.axes3d import Axes3D
from scipy.spatial.transform import Rotation

from .sim import (
    CAPSULE_LENGTH,
    CAPSULE_RADIUS,
    ENVIRONMENTS,
    HINGE_BODIES,
    TORSO_SIZE,
    TOUCH_BODIES,
    Environment,
    Evaluation,
    SimConfig,
    evaluate,
)
from .tasks import Replay

__all__ = [
    "TORSO_SIZE",
    "CAPSULE_RADIUS",
    "CAPSULE_LENGTH",
    "LEGS",
    "JOINT_NAMES",
    "TOUCH_NAMES",
    "rotation_matrices",
    "capsule_ends",
    "environment_of",
    "record",
    "trajectory_plot",
    "timeseries_plot",
    "pose_plot",
    "animate",
    "animation_frames",
    "can_write_mp4",
    "task_replay_plot",
    "task_timeseries_plot",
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


# ---------------------------------------------------------------- poses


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


# ---------------------------------------------------------------- inputs


def record(base, target=None, env=0, config: SimConfig | None = None) -> list[Evaluation]:
    """Simulate a genome with record=True in each environment of `env` (an int or a list)."""
    return [evaluate(base, target, env=int(e), config=config, record=True) for e in np.atleast_1d(env)]


def _labelled(behaviour, env, target, config, labels) -> list[tuple[str, Evaluation]]:
    """(label, evaluation) pairs from an Evaluation, a sequence or mapping of them, or weights."""
    if isinstance(behaviour, Evaluation):
        evaluations = [behaviour]
    elif isinstance(behaviour, Mapping):
        labels = list(behaviour) if labels is None else labels
        evaluations = list(behaviour.values())
    elif isinstance(behaviour, (list, tuple)) and behaviour and all(isinstance(b, Evaluation) for b in behaviour):
        evaluations = list(behaviour)
    else:
        evaluations = record(behaviour, target, env, config)
    for evaluation in evaluations:
        evaluation.recording()  # a ValueError if it has no per-step record
    if labels is None:
        labels = [_env_name(e) for e in evaluations]
    if len(labels) != len(evaluations):
        raise ValueError(f"{len(labels)} labels for {len(evaluations)} evaluations")
    return list(zip(labels, evaluations))


def _one(behaviour, env, target, config) -> Evaluation:
    pairs = _labelled(behaviour, env, target, config, None)
    if len(pairs) != 1:
        raise ValueError(f"expected one evaluation or one environment, got {len(pairs)}")
    return pairs[0][1]


def _env_name(evaluation: Evaluation) -> str:
    env = environment_of(evaluation)
    return "unknown environment" if env is None else env.name


def _fitness_text(evaluation: Evaluation) -> str:
    text = f"fitness {evaluation.fitness:.6f}"
    return text + " (fault)" if evaluation.fault else text


# ---------------------------------------------------------------- static figures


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
    3 m away; a dotted arrow from the start points at each light. Colour is the
    environment; within one environment the first evaluation is drawn solid and
    the next dashed (replay passes static, then developing).
    """
    pairs = _labelled(behaviour, env, target, config, labels)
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
                label=f"{label}: {_fitness_text(evaluation)}",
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
        zoom.annotate(f"to light ({environment.name})", tip, fontsize=8, color=colour)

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


def _synapse_name(i: int, o: int, shape: tuple[int, ...]) -> str:
    """The quadruped's synapses by sensor and joint; another controller's by input and output index."""
    if shape == (len(SENSOR_NAMES), len(JOINT_NAMES)):
        return f"{SENSOR_NAMES[i]} -> {JOINT_NAMES[o]}"
    return f"input {i} -> output {o}"


def _weights_panel(ax, weights: np.ndarray, synapses: int) -> None:
    """w(t) ((T, inputs, outputs)) of the synapses whose weight moves most between the first and the last step."""
    flat = weights.reshape(len(weights), -1)
    moved = np.abs(flat[-1] - flat[0])
    for k in np.argsort(-moved, kind="stable")[:synapses]:
        i, o = divmod(int(k), weights.shape[2])
        ax.plot(np.arange(len(flat)), flat[:, k], linewidth=1.2, label=_synapse_name(i, o, weights.shape[1:]))
    ax.set_ylabel("weight w(t)")
    ax.set_ylim(-1.05, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=3, fontsize=7, loc="upper right", title="developing synapses that move most", title_fontsize=7)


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
    evaluation = _one(behaviour, env, target, config)
    r = evaluation.recording()
    steps = np.arange(len(r.light))
    ratios = [1, 0.8, 1.4, 1.4] + ([1.2] if weights is not None else [])
    fig = Figure(figsize=(9, 9 + 2 * (weights is not None)), layout="constrained")
    axes = fig.subplots(len(ratios), 1, sharex=True, gridspec_kw={"height_ratios": ratios})
    ax_light, ax_gait, ax_angle, ax_motor = axes[:4]
    if weights is not None:
        _weights_panel(axes[4], np.asarray(weights), synapses)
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
    fig.suptitle(title or f"{_env_name(evaluation)}: {_fitness_text(evaluation)}")
    return fig


# ---------------------------------------------------------------- any task's replays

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
        _weights_panel(axes[len(names)], np.asarray(weights), synapses)
    if not rows:
        axes[0].text(0.5, 0.5, "the task's replay records no per-step arrays", ha="center", transform=axes[0].transAxes)
    axes[-1].set_xlabel("step")
    fig.suptitle(title or _fitness_of(record))
    return fig


# ---------------------------------------------------------------- the 3-D scene


def _box_faces(size) -> np.ndarray:
    """(6, 4, 3) faces of a box centred at the origin, in its body frame."""
    half = np.asarray(size, dtype=float) / 2
    corner = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    quads = [(0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5)]
    return corner[np.array(quads)]


def _capsule_faces(segments: int = 10, rings: int = 3) -> np.ndarray:
    """(F, 4, 3) quads of a capsule along body z: a cylinder between the caps, two hemispheres."""
    around = np.linspace(0, 2 * np.pi, segments + 1)
    # polar angle from +z pole to -z pole; each cap shifted by +/- L/2
    top = np.linspace(0, np.pi / 2, rings + 1)
    polar = np.concatenate([top, np.pi - top[::-1]])
    shift = np.where(polar <= np.pi / 2, CAPSULE_LENGTH / 2, -CAPSULE_LENGTH / 2)
    r = CAPSULE_RADIUS
    grid = np.stack(
        [
            r * np.sin(polar)[:, None] * np.cos(around)[None],
            r * np.sin(polar)[:, None] * np.sin(around)[None],
            np.broadcast_to((r * np.cos(polar) + shift)[:, None], (len(polar), len(around))),
        ],
        -1,
    )
    quads = [
        np.stack([grid[i, j], grid[i, j + 1], grid[i + 1, j + 1], grid[i + 1, j]])
        for i in range(len(polar) - 1)
        for j in range(segments)
    ]
    return np.array(quads)


_SUN = np.array([0.35, -0.55, 1.0]) / np.linalg.norm([0.35, -0.55, 1.0])


def _shaded(colour, faces: np.ndarray) -> np.ndarray:
    """One RGBA per face, darker the further the face turns from the sun (two-sided)."""
    normal = np.cross(faces[:, 2] - faces[:, 0], faces[:, 3] - faces[:, 1])
    length = np.linalg.norm(normal, axis=1)
    cosine = np.abs(normal @ _SUN) / np.where(length > 0, length, 1)
    rgba = np.tile(to_rgba(colour), (len(faces), 1))
    rgba[:, :3] *= (0.45 + 0.55 * cosine)[:, None]
    return rgba


class _Scene:
    """A 3-D axes showing one recorded step at a time; `show(t)` moves everything there.

    The artists are made once and updated per frame, which is several times
    faster than redrawing the axes. The camera is a fixed viewing direction
    translated to follow the torso; the ground is a world-fixed checkerboard,
    so walking shows as the tiles sliding past.
    """

    def __init__(self, evaluation: Evaluation, size: float, dpi: int, view: float, title: str):
        self.evaluation = evaluation
        self.record = evaluation.recording()
        self.view = view
        self.fig = Figure(figsize=(size, size), dpi=dpi)
        # add_axes is typed as returning a 2-D Axes; projection="3d" makes an Axes3D
        self.ax = ax = cast(Axes3D, self.fig.add_axes((0, 0, 1, 0.92), projection="3d", computed_zorder=False))
        ax.set_axis_off()
        ax.view_init(elev=28, azim=-60)
        ax.set_box_aspect((1, 1, 0.5), zoom=1.25)
        # ground below the robot always: draw order, not depth sorting
        self.ground = Poly3DCollection([], zorder=0, edgecolor="none", axlim_clip=True)
        self.bodies = Poly3DCollection([], zorder=1, edgecolor="none", axlim_clip=True)
        ax.add_collection3d(self.ground)
        ax.add_collection3d(self.bodies)
        (self.to_light,) = ax.plot([], [], [], color=LIGHT_COLOUR, linewidth=2, zorder=0.5)
        self.fig.text(0.02, 0.965, title, fontsize=8, va="center")
        self.caption = self.fig.text(0.02, 0.925, "", fontsize=8, va="center", family="monospace")

        env = environment_of(evaluation)
        light_size = env.light_size if env is not None else (0.2, 0.2, 0.2)
        capsule = _capsule_faces()
        # per body: its faces in the body frame and its colour
        self.shapes = [(_box_faces(TORSO_SIZE), TORSO_COLOUR)]
        leg_colour = {body: LEG_COLOURS[k] for k, (_, upper, lower) in enumerate(LEGS) for body in (upper, lower)}
        self.shapes += [(capsule, leg_colour[b]) for b in range(1, 9)]
        self.shapes += [(_box_faces(light_size), LIGHT_COLOUR)]

    def show(self, t: int) -> None:
        e = self.record
        rotation = rotation_matrices(e.body_quaternions[t])
        faces = [e.body_positions[t, b] + local @ rotation[b].T for b, (local, _) in enumerate(self.shapes)]
        colours = [_shaded(colour, f) for f, (_, colour) in zip(faces, self.shapes)]
        self.bodies.set_verts(list(np.concatenate(faces)))
        self.bodies.set_facecolor(np.concatenate(colours))

        cx, cy = e.position[t, :2]
        v = self.view
        self.ax.set_xlim(cx - v, cx + v)
        self.ax.set_ylim(cy - v, cy + v)
        self.ax.set_zlim(0, v)
        self._ground(cx, cy)

        # a ground line toward the light, which is usually out of view
        towards = e.body_positions[t, 9, :2] - (cx, cy)
        distance = np.linalg.norm(towards)
        tip = np.array([cx, cy]) + towards / max(distance, 1e-12) * min(0.8 * v, distance)
        self.to_light.set_data_3d([cx, tip[0]], [cy, tip[1]], [0.001, 0.001])
        self.caption.set_text(f"step {t:4d}/{len(e.light)}  light {e.light[t]:.4f}  d {distance:.2f} m")

    def _ground(self, cx: float, cy: float, tile: float = 0.1) -> None:
        v = self.view
        ix = np.arange(np.floor((cx - v) / tile), np.ceil((cx + v) / tile))
        iy = np.arange(np.floor((cy - v) / tile), np.ceil((cy + v) / tile))
        gx, gy = (g.ravel() for g in np.meshgrid(ix, iy, indexing="ij"))
        # clip the tiles to the view square so the edge tiles are not hidden whole
        x0, x1 = np.clip(gx * tile, cx - v, cx + v), np.clip((gx + 1) * tile, cx - v, cx + v)
        y0, y1 = np.clip(gy * tile, cy - v, cy + v), np.clip((gy + 1) * tile, cy - v, cy + v)
        zero = np.zeros_like(x0)
        quads = np.stack(
            [
                np.stack([x0, y0, zero], -1),
                np.stack([x1, y0, zero], -1),
                np.stack([x1, y1, zero], -1),
                np.stack([x0, y1, zero], -1),
            ],
            1,
        )
        dark = (gx + gy).astype(int) % 2 == 0
        self.ground.set_verts(list(quads))
        self.ground.set_facecolor(np.where(dark[:, None], [0.72, 0.72, 0.70, 1], [0.86, 0.86, 0.84, 1]))


def _scene(behaviour, env, target, config, size, dpi, view, title) -> _Scene:
    evaluation = _one(behaviour, env, target, config)
    title = title or f"{_env_name(evaluation)}: {_fitness_text(evaluation)}"
    return _Scene(evaluation, size, dpi, view, title)


def pose_plot(
    behaviour,
    step: int = -1,
    env=0,
    *,
    target=None,
    config: SimConfig | None = None,
    size: float = 5.0,
    dpi: int = 100,
    view: float = 0.3,
    title: str | None = None,
) -> Figure:
    """The robot in 3-D at one recorded step (default: the last), as the animation draws it."""
    scene = _scene(behaviour, env, target, config, size, dpi, view, title)
    scene.show(range(len(scene.record.light))[step])
    return scene.fig


def animation_frames(steps: int, every: int) -> range:
    """The recorded steps an animation shows: 0, every, 2*every, ... below `steps`."""
    if every < 1:
        raise ValueError(f"every must be a positive number of steps, got {every!r}")
    return range(0, steps, every)


def can_write_mp4() -> bool:
    """True when matplotlib finds an ffmpeg executable for MP4 output."""
    return animation.FFMpegWriter.isAvailable()


def animate(
    behaviour,
    path,
    env=0,
    *,
    target=None,
    config: SimConfig | None = None,
    every: int = 10,
    fps: int = 10,
    size: float = 4.0,
    dpi: int = 80,
    view: float = 0.3,
    title: str | None = None,
) -> Path:
    """Render the robot walking to `path` (.gif with Pillow, .mp4 with ffmpeg), offscreen.

    One frame every `every` steps (defaults: 100 frames of 320x320 pixels for a
    1000-step run, 10 s at 10 fps); `view` is the half-width in metres of the
    square the camera keeps centred on the torso.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    writer: animation.AbstractMovieWriter
    if suffix == ".gif":
        writer = animation.PillowWriter(fps=fps)
    elif suffix == ".mp4":
        if not can_write_mp4():
            raise RuntimeError(f"cannot write {path}: no ffmpeg executable found (write a .gif instead)")
        writer = animation.FFMpegWriter(fps=fps)
    else:
        raise ValueError(f"animation path must end in .gif or .mp4, got {path}")
    scene = _scene(behaviour, env, target, config, size, dpi, view, title)
    frames = animation_frames(len(scene.record.light), every)
    if not frames:
        raise ValueError("nothing to animate: the evaluation recorded no steps")
    with writer.saving(scene.fig, str(path), dpi):
        for t in frames:
            scene.show(t)
            writer.grab_frame()
    return path
