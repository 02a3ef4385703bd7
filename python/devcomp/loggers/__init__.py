"""Loggers: experiment trackers a run's progress is sent to (`LOGGERS`, the `logger` registry).

A logger is told a run, never asked: a run with one is byte for byte the run without. Its
interface is four calls, made in order from one thread that is not the engine's:

- `Logger.open(uri, config, group=, name=, resume=)`: a run starts with its config (or, given
  `resume`, the id `open` returned before, continues); returns a `Tracked`;
- `Tracked.generations(rows)`: the rows of the generation table completed since the last call
  (one call per generation when the tracker keeps up, several rows when it lags);
- `Tracked.finish(champion, files, complete)`: the run champion and the run's files at the end
  (complete False: stopped early, to be resumed).

`group` groups a study's runs (the study's directory name; None for a lone run) and `name` is the
run's name in it. `track` drives a logger for the engine: it sends off the engine's path (a
thread and a queue), keeps the tracker's run id in the logger's own file beside the run's
(`TRACKING`), so that a resumed run continues the tracker's run, and turns a tracker that fails
or cannot be reached into one `TrackingWarning`, after which the run goes on untracked.
"""

from . import mlflow as _mlflow  # registers the built-in (it imports MLflow only when used)
from .base import LOGGERS, Logger, Tracked, TrackingWarning, get, names
from .tracking import FINISH_TIMEOUT, TRACKING, Tracking, row_values, track

del _mlflow

__all__ = [
    "FINISH_TIMEOUT",
    "LOGGERS",
    "Logger",
    "TRACKING",
    "Tracked",
    "Tracking",
    "TrackingWarning",
    "get",
    "names",
    "row_values",
    "track",
]
