"""A study's report, written: the tables (CSV and Markdown), the figures and report.md of one study
into its report directory, the same bytes for the same study and seed."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..analysis import (
    Results,
    collect,
    cost_table,
    faults_table,
    fitness_table,
    runs_table,
    specialisation_table,
    tests_table,
)
from ..runio import atomic_write, output_dir
from ..study import model
from .figures import Figures
from .markdown import report_markdown


def analyze(
    study_dir,
    out=None,
    resamples: int = 10000,
    seed: int = 0,
    seeds: int | None = None,
    on_problem: Callable[[str], None] | None = None,
    require_finished: bool = False,
) -> Path:
    """Write the report of the study in `study_dir` into `out` and return `out`: `study analyze`
    and the Python API alike.

    The tables (CSV and Markdown), the figures and report.md; the same study and `seed` give the
    same bytes. Only finished runs are analysed.

    Parameters
    ----------
    study_dir : str or path
        The study directory (study.json and its runs).
    out : str, path or None
        The report directory; None: STUDY_DIR/report.
    resamples : int
        Bootstrap resamples of every interval.
    seed : int
        The seed of the report's bootstrap streams (`rngs`).
    seeds : int or None
        n: report seeds 0..n-1 only (a study cut part-way through a seed, at the seeds every cell
        holds); None: every seed.
    on_problem : callable or None
        Called with each run that could not be read, in order (as `analysis.collect`).
    require_finished : bool
        Refuse a study without a finished run (the command line's rule).

    Returns
    -------
    pathlib.Path
        `out`.

    Raises
    ------
    devcomp.analysis.NoFinishedRun
        With `require_finished`, if the study has no finished run.
    ValueError
        If `seeds` leaves no seed of the study.
    devcomp.runio.RunDirError
        If study.json is missing, damaged or not a usable study definition, or a report file
        cannot be written (`runio.WriteError`).
    OSError
        If the report directory cannot be created.
    """
    out = Path(out) if out is not None else Path(study_dir) / model.REPORT
    return write_report(collect(study_dir, seeds, on_problem, require_finished), out, resamples, seed)


def rngs(seed: int) -> tuple[np.random.Generator, np.random.Generator]:
    """The bootstrap streams of one study's report: its table's, and its figures'."""
    table, figures = np.random.SeedSequence(seed).spawn(2)
    return np.random.default_rng(table), np.random.default_rng(figures)


def write_report(results: Results, out: Path, resamples: int = 10000, seed: int = 0) -> Path:
    """Tables, figures and report.md of `results` into `out`; the same results give the same bytes."""
    with output_dir(out) as out:  # a report that fails half-way is taken back
        return _write_report(results, out, resamples, seed)


def _write_report(results: Results, out: Path, resamples: int, seed: int) -> Path:
    # one stream per purpose, so adding a figure does not move the table's intervals
    table_rng, figure_rng = rngs(seed)
    figures = Figures(results, out, figure_rng, resamples)
    tables = {
        "table": fitness_table(results, table_rng, resamples),
        "tests": tests_table(results),
        "specialisation": specialisation_table(results),
        "runs": runs_table(results),
        "faults": faults_table(results),
    }
    cost, cost_summary = cost_table(results)
    tables["cost"] = cost
    for name, t in tables.items():
        atomic_write(out / f"{name}.csv", t.csv())
        atomic_write(out / f"{name}.md", t.markdown().encode())
    drawn = [
        figures.fitness(),
        figures.specialisation(),
        figures.compression(),
        figures.dc_vs_reverse(),
        figures.champions(),
    ]
    best_runs = figures.best_runs()
    text = report_markdown(
        results,
        tables,
        cost_summary,
        [d for d in drawn if d],
        figures.notes,
        resamples,
        seed,
        best_runs,
        figures.linear,
    )
    atomic_write(out / "report.md", text.encode())
    return out
