"""A replay drawn: the pictures of a champion's re-simulated simulations (`devcomp.replay.champion`).

    write_pictures(replayed, out, animate_env=0)   # trajectories.png, timeseries-*.png, walk-ENV.gif

On the quadruped the plots come from the recorded Evaluation and the animation is `viz.animate`; on
another task the plots are drawn from the per-step arrays its replay records, and the animation is
the MuJoCo body rendered headless (`devcomp.replay.render`; a task without a body has none).
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

from .. import runio, viz
from .champion import Replayed

#: the frame stride of an episode long enough (100 frames of a 1000-step episode)
DEFAULT_EVERY = 10
#: an animation has at least this many frames where its episode has that many steps
MIN_FRAMES = 30


def frame_stride(steps: int, every: int | None = None) -> int:
    """The steps between an animation's frames: `every` if given, else DEFAULT_EVERY, made
    smaller for a short episode so that it has MIN_FRAMES frames (or, when the episode is
    shorter, one frame per step)."""
    if every is not None:
        return every
    return max(1, min(DEFAULT_EVERY, steps // MIN_FRAMES))


def animated_steps(replayed: Sequence[Replayed], env: int) -> int:
    """The steps of the episode an animation of `env` shows (a MuJoCo episode may end early)."""
    r = _animated(replayed, env)
    if r.evaluation is not None:
        return len(r.evaluation.recording().light)
    arrays = r.record.arrays if r.record is not None else {}
    return len(arrays["qpos"]) if "qpos" in arrays else 0


def animation_note(steps: int, every: int) -> str:
    """What an animation drew: its frames and the episode's steps."""
    frames = len(range(0, steps, every))
    stride = "every step" if every == 1 else f"every {_ordinal(every)} step"
    return f"{frames} frame{'s' if frames != 1 else ''} of the episode's {steps} steps ({stride})"


def _saver(out: Path, written: list[Path]):
    """save(fig, name): the figure as out/name, listed in `written`; a failed write is a WriteError."""

    def save(fig, name):
        path = out / name
        buffer = io.BytesIO()
        fig.savefig(buffer, format=Path(name).suffix[1:], dpi=100)
        runio.atomic_write(path, buffer.getvalue())  # whole or absent, as the run files
        written.append(path)

    return save


def write_pictures(
    replayed: Sequence[Replayed],
    out,
    animate_env: int | None = None,
    every: int | None = None,
    fps: int = 10,
    title: str = "",
) -> list[Path]:
    """trajectories.png, timeseries-ENV-KIND.png per simulation, walk-ENV.gif/.mp4 of one static one
    (a frame every `every` steps; None: `frame_stride` of the episode)."""
    if replayed and replayed[0].evaluation is None:
        return write_task_pictures(replayed, out, animate_env, every, fps, title)
    out = _out_dir(out)
    written: list[Path] = []
    title = f"{title}\n" if title else ""
    save = _saver(out, written)

    save(
        viz.trajectory_plot(
            [r.evaluation for r in replayed],
            labels=[f"{r.env_name}, {r.label}" for r in replayed],
            title=f"{title}torso paths, top down",
        ),
        "trajectories.png",
    )
    for r in replayed:
        save(
            viz.timeseries_plot(
                r.evaluation, title=f"{title}{r.env_name}, {r.label}: fitness {r.fitness:.6f}", weights=r.weights
            ),
            f"timeseries-{r.env_name}-{r.kind}.png",
        )
    if animate_env is not None:
        r = _animated(replayed, animate_env)
        label = f"{r.env_name}, {r.label}: fitness {r.fitness:.6f}"
        suffixes = [".gif"] + ([".mp4"] if viz.can_write_mp4() else [])

        evaluation = r.evaluation
        assert evaluation is not None  # the quadruped's replays all record one (write_pictures' first line)

        def animation(tmp: Path) -> None:
            stride = frame_stride(len(evaluation.recording().light), every)
            viz.animate(evaluation, tmp, every=stride, fps=fps, title=label)

        for suffix in suffixes:
            written.append(runio.atomic_write_with(out / f"walk-{r.env_name}{suffix}", animation))
    return written


def _out_dir(out) -> Path:
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise runio.WriteError(exc.filename or out, exc, "create") from None
    return out


def _animated(replayed: Sequence[Replayed], env: int) -> Replayed:
    """The static simulation in `env`, the one an animation shows."""
    shown = [r for r in replayed if r.env == env and not r.developmental]
    if not shown:
        raise ValueError(f"environment {env} was not replayed; pick one of {sorted({r.env for r in replayed})}")
    return shown[0]


def write_task_pictures(
    replayed: Sequence[Replayed],
    out,
    animate_env: int | None = None,
    every: int | None = None,
    fps: int = 10,
    title: str = "",
) -> list[Path]:
    """The pictures of a task other than the quadruped, from its replays' per-step arrays:
    trajectories.png (every simulation), timeseries-ENV-KIND.png (each), and for a MuJoCo body
    walk-ENV.gif of the static simulation in `animate_env`, rendered headless (replay.render)."""
    from . import render  # Gymnasium, only for a body to draw

    out = _out_dir(out)
    title = f"{title}\n" if title else ""
    records = [r.record for r in replayed if r.record is not None]
    if len(records) != len(replayed):
        raise ValueError("write_task_pictures draws the replays of a task other than the quadruped")
    written: list[Path] = []
    save = _saver(out, written)

    labels = [f"{r.env_name}, {r.label}" for r in replayed]
    save(
        viz.task_replay_plot(records, labels, [r.env for r in replayed], f"{title}what each simulation did"),
        "trajectories.png",
    )
    for r, record in zip(replayed, records):
        save(
            viz.task_timeseries_plot(
                record, f"{title}{r.env_name}, {r.label}: fitness {r.fitness:.6f}", weights=r.weights
            ),
            f"timeseries-{r.env_name}-{r.kind}.png",
        )
    environment = render.gymnasium_environment(replayed[0].task)
    if animate_env is not None and environment is not None:
        r = _animated(replayed, animate_env)
        arrays = r.record.arrays if r.record is not None else {}
        if "qpos" not in arrays or "qvel" not in arrays:
            raise ValueError(f"task {r.task.name}'s replay records no qpos and qvel to render; --no-animation")
        path = out / f"walk-{r.env_name}.gif"
        every = frame_stride(len(arrays["qpos"]), every)
        pictures = render.frames(*environment, arrays["qpos"], arrays["qvel"], every=every)
        label = f"{r.env_name}, {r.label}: fitness {r.fitness:.3f}"
        try:
            written.append(render.write_gif(pictures, path, fps, label, every))
        except OSError as exc:
            raise runio.WriteError(path, exc) from exc
    return written


def _ordinal(n: int) -> str:
    """2nd, 3rd, 11th, 21st."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"
