"""Studies: many runs (variants x E x seeds), on this machine or a Dask cluster, and their analysis.

    python -m devcomp.study run --preset repro-e2 --out studies/repro-e2
    python -m devcomp.study analyze studies/repro-e2        # tables, tests, figures: STUDY_DIR/report/

A study directory holds `study.json` (the grid and the shared settings), one run
directory per cell under `runs/` in the experiment's own format, and `log.jsonl`
(one line per run attempt: how long it took, on how many threads). Running the
same study again skips finished runs and resumes interrupted ones from their
checkpoints. Modules, each one concern: `model` (the grid, presets, cost model,
each run's status), `status` (the whole study's progress and cost), `run` (running
a study: prepare, adopt, run_study), `worker` (one run in a worker process),
`runners` (a local pool, Dask), `lock`, `monitor` (the progress display), `plan` (a
whole-budget study's sequential plan) and `simcache` (simulations its runs share); the analysis
is `devcomp.analysis` (tables) and `devcomp.report` (figures, report.md), the command
`devcomp.cli.study`. See docs/study.md.

This face and its modules are one layer (4, devcomp/__init__.py): the study's library.
"""

from .lock import is_running
from .model import (
    LOCK,
    LOG,
    REPORT,
    RUNS,
    STUDY_FILE,
    STUDY_FORMAT,
    Cell,
    RunStatus,
    Study,
    Variant,
    append_log,
    cell_cost,
    checkpoint_history,
    expected_share,
    load_study,
    ms_per_simulation,
    read_log,
    run_dir,
    run_order,
    run_status,
)
from .presets import PRESETS, StudyPreset
from .run import Summary, adopt, prepare, run_study
from .status import RECENT_SIMULATIONS, Progress, read_progress
from .worker import run_one

__all__ = [
    "LOCK",
    "LOG",
    "PRESETS",
    "RECENT_SIMULATIONS",
    "REPORT",
    "RUNS",
    "STUDY_FILE",
    "STUDY_FORMAT",
    "Cell",
    "Progress",
    "RunStatus",
    "Study",
    "StudyPreset",
    "Summary",
    "Variant",
    "adopt",
    "append_log",
    "cell_cost",
    "expected_share",
    "is_running",
    "load_study",
    "ms_per_simulation",
    "read_progress",
    "prepare",
    "checkpoint_history",
    "read_log",
    "run_dir",
    "run_one",
    "run_order",
    "run_status",
    "run_study",
]
