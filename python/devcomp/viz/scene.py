"""The robot in 3-D: one recorded step as a figure, or the walk rendered to a GIF or MP4 offscreen."""

from __future__ import annotations

from pathlib import Path
from typing import cast

import numpy as np
from matplotlib import animation
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from mpl_toolkits.mplot3d.axes3d import Axes3D

from ..sim import CAPSULE_LENGTH, CAPSULE_RADIUS, TORSO_SIZE, Evaluation, SimConfig
from .inputs import env_name, fitness_text, one_evaluation
from .look import LEG_COLOURS, LEGS, LIGHT_COLOUR, TORSO_COLOUR, environment_of, rotation_matrices

__all__ = ["pose_plot", "animate", "animation_frames", "can_write_mp4"]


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
    evaluation = one_evaluation(behaviour, env, target, config)
    title = title or f"{env_name(evaluation)}: {fitness_text(evaluation)}"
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
