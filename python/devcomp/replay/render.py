"""A MuJoCo body's replay as pictures: its recorded states drawn by Gymnasium's own renderer, headless.

The renderer is a function of the Gymnasium environment (its id and the constructor arguments the
task makes it with) and the recorded qpos and qvel: each shown step's state is put into the
environment's MjData, `mujoco.mj_forward` computes the positions from it, and Gymnasium's
`render_mode="rgb_array"` draws the frame with the model's tracking camera (`track`). Nothing is simulated here, so
the picture is of exactly the replay that was checked against the run's record.

Rendering is headless through EGL (`MUJOCO_GL=egl`, set here unless the caller set it: Gymnasium
reads it when the renderer is made); Debian's libegl1, libegl-mesa0, libgl1-mesa-dri and libgbm1
provide it. ffmpeg is not assumed: the animation is a GIF (pillow).
"""

from __future__ import annotations

import collections
import os
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .. import runio
from ..tasks import Task, TaskUnavailable
from ..tasks.mujoco import bad_gl

INSTALL = "pip install 'devcomp[tasks]'"
EGL_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1"
#: the frame size, small enough for a GIF of a hundred frames to stay a few megabytes
WIDTH, HEIGHT = 320, 240
#: the camera that follows the body in the XML of Gymnasium's MuJoCo bodies (HalfCheetah, Ant, ...)
CAMERA = "track"
#: MuJoCo's warnings while rendering (HalfCheetah's XML deprecation), kept here where no handler
#: was installed before, so that MuJoCo writes no MUJOCO_LOG.TXT into the working directory
WARNINGS: collections.deque[str] = collections.deque(maxlen=100)


def gymnasium_environment(task: Task) -> tuple[str, dict[str, Any]] | None:
    """(Gymnasium id, constructor arguments) of the environment a MuJoCo task simulates, as the
    task makes it (reset_noise_scale 0 and its own arguments); None for a task with no MuJoCo body."""
    body = getattr(task, "body", None)
    env_id = getattr(body, "env_id", None)
    if not isinstance(env_id, str):
        return None
    return env_id, {"reset_noise_scale": 0.0, **dict(getattr(body, "make_kwargs", ()))}


def frames(
    env_id: str,
    kwargs: dict[str, Any],
    qpos,
    qvel,
    every: int = 10,
    width: int = WIDTH,
    height: int = HEIGHT,
    camera: str = CAMERA,
) -> list[np.ndarray]:
    """(height, width, 3) uint8 frames of the states qpos[t], qvel[t] for t = 0, every, 2 every, ...
    in `env_id` made with `kwargs`, seen by the model's camera `camera`. A one-line RuntimeError when the renderer
    cannot start (no EGL), naming the packages."""
    qpos, qvel = np.asarray(qpos, dtype=float), np.asarray(qvel, dtype=float)
    if qpos.ndim != 2 or qvel.ndim != 2 or len(qpos) != len(qvel) or not len(qpos):
        raise ValueError(f"qpos and qvel must be (T, nq) and (T, nv) with T > 0, got {qpos.shape} and {qvel.shape}")
    if every < 1:
        raise ValueError(f"every must be at least 1, got {every}")
    os.environ.setdefault("MUJOCO_GL", "egl")  # before the renderer is made, which reads it
    try:
        import gymnasium
        import mujoco
    except ImportError as error:
        raise TaskUnavailable(
            f"rendering {env_id} needs Gymnasium with MuJoCo ({error.name} is missing): {INSTALL}"
        ) from None
    except RuntimeError as error:  # mujoco checks MUJOCO_GL as it is imported
        raise TaskUnavailable(bad_gl(error)) from None
    if mujoco.get_mju_user_warning() is None:  # the MuJoCo tasks may have installed theirs
        mujoco.set_mju_user_warning(WARNINGS.append)
    # the model's own tracking camera: Gymnasium's default free camera stays where the body
    # started, which a running body leaves in a few hundred steps
    env = gymnasium.make(env_id, render_mode="rgb_array", width=width, height=height, camera_name=camera, **kwargs)
    try:
        quiet = warnings.catch_warnings()  # GLFW warns of a display it has not, before the error that says so
        quiet.__enter__()
        warnings.filterwarnings("ignore", module="glfw")
        env.reset(seed=0)
        unwrapped: Any = env.unwrapped  # a MujocoEnv: its model and data
        model, data = unwrapped.model, unwrapped.data
        if qpos.shape[1] != model.nq or qvel.shape[1] != model.nv:
            raise ValueError(
                f"{env_id} has nq = {model.nq} and nv = {model.nv}, the recording {qpos.shape[1]} and {qvel.shape[1]}"
            )
        pictures = []
        for t in range(0, len(qpos), every):  # as the quadruped's animation (viz.animation_frames)
            data.qpos[:], data.qvel[:] = qpos[t], qvel[t]
            mujoco.mj_forward(model, data)
            try:
                pictures.append(np.array(env.render(), dtype=np.uint8))
            except Exception as error:  # mujoco.FatalError, or an OpenGL error from the context
                _quiet_teardown()
                backend = os.environ.get("MUJOCO_GL", "")
                raise RuntimeError(
                    f"cannot render {env_id} headless with MUJOCO_GL={backend!r}: "
                    f"{str(error).splitlines()[0] if str(error) else type(error).__name__} "
                    f"({_needs(backend)}); --no-animation skips the animation"
                ) from None
        return pictures
    finally:
        env.close()
        quiet.__exit__(None, None, None)


def _needs(backend: str) -> str:
    """What the renderer `backend` (MUJOCO_GL) needs, for the message of one that could not start."""
    backend = backend.lower().strip()
    if backend == "egl":
        return f"EGL needs the Debian packages {EGL_PACKAGES}"
    if backend == "osmesa":
        return "OSMesa needs the Debian package libosmesa6; or unset MUJOCO_GL to render with EGL"
    if not backend:
        return "an empty MUJOCO_GL names no renderer; unset it to render headless with EGL"
    return f"{backend} renders through a display; unset MUJOCO_GL to render headless with EGL"


def _quiet_teardown() -> None:
    """After a renderer failed to start: its half-made GL context and viewer raise again as they are
    collected ("Exception ignored in ... __del__"), which says nothing the error does not. Drop
    those, from mujoco's and Gymnasium's objects only; anything else still reaches the hook."""
    previous = sys.unraisablehook

    def hook(unraisable) -> None:
        thing = unraisable.object  # the __del__ function, or the object
        owners = (getattr(thing, "__module__", None), getattr(type(thing), "__module__", None))
        if any(str(owner).split(".")[0] in ("mujoco", "gymnasium") for owner in owners):
            return
        previous(unraisable)

    if getattr(previous, "__name__", "") != "hook" or previous.__module__ != __name__:
        sys.unraisablehook = hook


def write_gif(pictures: Sequence[np.ndarray], path, fps: int = 10, title: str = "", every: int | None = None) -> Path:
    """The frames as an animated GIF at `fps` (written whole, atomically), each captioned with
    `title` and, given `every` (the steps between frames), its step."""
    import io

    from PIL import Image, ImageDraw

    if not pictures:
        raise ValueError("no frames to write")
    images = []
    for k, p in enumerate(pictures):
        image = Image.fromarray(np.asarray(p, dtype=np.uint8))
        caption = "  ".join(x for x in (title, "" if every is None else f"step {k * every}") if x)
        if caption:
            draw = ImageDraw.Draw(image)
            draw.rectangle((0, 0, image.width, 13), fill=(255, 255, 255))
            draw.text((3, 1), caption, fill=(0, 0, 0))
        images.append(image)
    buffer = io.BytesIO()
    # a GIF's delay is in hundredths of a second; loop forever
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    path = Path(path)
    runio.atomic_write(path, buffer.getvalue())
    return path
