"""Studies: many runs (variants x E x seeds), on this machine or a Dask cluster, and their analysis.

    python -m devcomp.study run --preset repro-e2 --out studies/repro-e2
    python -m devcomp.study analyze studies/repro-e2        # tables, tests, figures: STUDY_DIR/report/

A study directory holds `study.json` (the grid and the shared settings), one run
directory per cell under `runs/` in the experiment's own format, and `log.jsonl`
(one line per run attempt: how long it took, on how many threads). Running the
same study again skips finished runs and resumes interrupted ones from their
checkpoints. Modules, each one concern: `model` (the grid, presets, cost model,
run status), `runners` (local pool, Dask, lock, progress), `cli` (the command);
the analysis is `devcomp.analysis` (tables) and `devcomp.report` (figures, report.md).
See docs/study.md.
"""

from .cli import PROG, build_parser, main
from .model import (
    LOCK,
    LOG,
    PRESETS,
    RECENT_SIMULATIONS,
    REPORT,
    RUNS,
    STUDY_FILE,
    STUDY_FORMAT,
    Cell,
    RunStatus,
    Study,
    StudyPreset,
    Variant,
    cell_cost,
    expected_share,
    load_study,
    read_log,
    read_progress,
    run_dir,
    run_order,
    run_status,
)
from .runners import Summary, adopt, interrupt_on_signals, prepare, run_one, run_study

__all__ = [
    "LOCK",
    "LOG",
    "PRESETS",
    "PROG",
    "RECENT_SIMULATIONS",
    "REPORT",
    "RUNS",
    "STUDY_FILE",
    "STUDY_FORMAT",
    "Cell",
    "RunStatus",
    "Study",
    "StudyPreset",
    "Summary",
    "Variant",
    "adopt",
    "build_parser",
    "cell_cost",
    "expected_share",
    "interrupt_on_signals",
    "load_study",
    "read_progress",
    "main",
    "prepare",
    "read_log",
    "run_dir",
    "run_one",
    "run_order",
    "run_status",
    "run_study",
]
