"""devcomp: developmental compression against catastrophic forgetting (Beaulieu, Kriegman, Bongard, GECCO 2018).

`devcomp.sim` simulates (the native core), `devcomp.tasks`, `devcomp.treatments`,
`devcomp.selection`, `devcomp.mutation` and `devcomp.loggers` are the registries a researcher
extends (docs/extending.md; a logger: docs/study.md),
`devcomp.evolution` evolves, `devcomp.study` runs many runs and `devcomp.analysis` /
`devcomp.report` analyse them, `devcomp.viz` draws (imported on its own, so that
`import devcomp` needs no matplotlib). This face holds what a notebook starts with: the
simulator's API (`evaluate`, `evaluate_batch`, `SimConfig`, `ENVIRONMENTS`, ...), the
treatments' `TREATMENTS` and `make_treatment`, and the packages `evolution` (a run) and
`runio` (a run's files: `runio.read_table`, `runio.read_champion`).

The modules stand in layers, bottom to top. A module imports only from its own layer or
below, never from above, and no modules import each other round in a circle (checked by
tests/py/test_layers.py, which holds this list as its table):

0. the simulator and what everything shares: `_core` (the native core), `checks` (the input checks
   every simulator call shares), `sim`, `registry`
   (named plug-ins), `stats` (bootstrap intervals and tests), `_version`, `interrupt` (SIGINT and
   SIGTERM as Ctrl-C, landing only where it is safe; the engine answers it by saving its last
   generation).
1. the plug-ins a researcher adds to: `tasks` (the body: the quadruped, MuJoCo bodies), `selection`,
   `mutation`, `treatments`.
2. the run files: `runio` (every file of a run directory, its names, the writer's lock), and
   `loggers` (the experiment trackers a run is sent to, `mlflow`; their file beside the run's).
3. the evolution engine: `evolution` (one run: evolve, checkpoint, resume).
4. studies and analysis: `study.model`, `study.presets`, `study.status`, `study.run`, `study.worker`,
   `study.runners`, `study.lock`, `study.monitor` (many runs, on a pool or Dask), `cluster`
   (where Dask puts them), `analysis` (a study's runs read into tables and tests),
   `study.plan` (a whole-budget study's sequential plan), `study.simcache` (simulations a study's
   runs share), `drift` (mutation alone, the null model).
5. what is drawn and written for people: `viz` (figures), `web` (the 3-D page), `report`
   (report.md, compare), `replay.champion` (a champion re-simulated and checked),
   `replay.pictures` (a replay drawn), `replay.render` (a MuJoCo body's replay drawn headless).
6. the command lines: `cli` (`cli.arguments`, the flags they share; `cli.experiment`,
   `cli.study`, `cli.status`, `cli.replay`; `devcomp`, the console command) and the modules
   that run them as `python -m`: `experiment`, `study.__main__`, `replay.__main__`.

A package's `__init__` is a face over its modules: `devcomp` (this one) stands at layer 3,
so that `import devcomp` loads the engine and nothing above it; `devcomp.study` at 4 and
`devcomp.replay` at 5 are the faces of their libraries, each package one layer but for its
`__main__`, which stands with the command it runs.
"""

from . import evolution, mutation, runio, selection, treatments
from ._version import __version__
from .sim import (
    ENVIRONMENTS,
    BatchResult,
    Environment,
    Evaluation,
    SimConfig,
    evaluate,
    evaluate_batch,
    weight_schedule,
)
from .treatments import TREATMENTS, make_treatment

__all__ = [
    "BatchResult",
    "ENVIRONMENTS",
    "Environment",
    "Evaluation",
    "SimConfig",
    "TREATMENTS",
    "evaluate",
    "evaluate_batch",
    "evolution",
    "make_treatment",
    "mutation",
    "runio",
    "selection",
    "treatments",
    "weight_schedule",
    "__version__",
]
