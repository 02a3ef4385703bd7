"""See what a genome does: top-down paths, sensor and motor traces, a rendered walk.

One idea: matplotlib pictures of recorded walks. The package's modules, one idea each:

- `look`: the robot's look that the figures share with devcomp.web (legs, names, colours,
  body poses from the recorded quaternions);
- `inputs`: what a figure takes (recorded evaluations, or a genome it simulates itself);
- `walks`: the quadruped's static figures, `trajectory_plot` and `timeseries_plot`;
- `weights`: the panel of developing weights those and a task's time series share;
- `replays`: another task's replays (`devcomp.tasks.Replay`, per-step arrays of the task's
  own choosing), drawn by `task_replay_plot` and `task_timeseries_plot`;
- `scene`: the robot in 3-D, `pose_plot` and `animate`.

The browser page is devcomp.web; which pictures a replay writes is devcomp.replay; a MuJoCo
body's rendered frames are devcomp.replay.render.

Every function takes either recorded evaluations (`devcomp.evaluate(...,
record=True)`) or a 5x8 weight matrix plus `env` (and optionally `target` for
developing weights), which it simulates itself. Figures are plain
`matplotlib.figure.Figure` objects, never pyplot ones, so nothing needs a
display and a loop of plots leaks no global state. In a notebook:

    w = np.clip(np.random.default_rng(0).normal(size=(5, 8)), -1, 1)
    viz.trajectory_plot(w, env=[0, 1])        # both environments, top down
    viz.timeseries_plot(w, env=0); viz.animate(w, "walk.gif", env=0)
"""

from .inputs import record
from .look import (
    ENV_COLOURS,
    JOINT_NAMES,
    LEG_COLOURS,
    LEGS,
    LIGHT_COLOUR,
    LINESTYLES,
    SENSOR_NAMES,
    TORSO_COLOUR,
    TOUCH_NAMES,
    capsule_ends,
    environment_of,
    rotation_matrices,
)
from .replays import PATH_ARRAYS, RETURN_ARRAYS, task_replay_plot, task_timeseries_plot
from .scene import animate, animation_frames, can_write_mp4, pose_plot
from .walks import timeseries_plot, trajectory_plot

__all__ = [
    "LEGS",
    "JOINT_NAMES",
    "TOUCH_NAMES",
    "SENSOR_NAMES",
    "LEG_COLOURS",
    "TORSO_COLOUR",
    "LIGHT_COLOUR",
    "ENV_COLOURS",
    "LINESTYLES",
    "RETURN_ARRAYS",
    "PATH_ARRAYS",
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
