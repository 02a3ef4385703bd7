"""Each finished developmental run of a study against drift, as docs/results/paper-table.md reads them.

    python docs/results/studies/drift_check.py STUDY_DIR

A line a run: the champion's compression at generation 0 and at the end, how many of its weights
differ from generation 0's champion, and drift with no selection at the lower (champion changes) and
the upper (one mutation a generation) count of the mutations its lineage can have taken, mean and
central 95%, with `drift.verdict`. A run whose last champion differs from generation 0's in more
than half its weights descends from another generation-0 genome, one not on record: it is read
against drift from fresh draws (`drift.drift_from_random`, 4000 lineages) instead of from its own
start (`drift.drift`, 2000 lineages).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from devcomp import drift, runio
from devcomp.study import model


def bands(cell, champions: np.ndarray, mutation: str, task: str, own: bool) -> list[drift.Drift]:
    """Drift at the lower and the upper count of the run's lineage, from its own start if `own`."""
    counts = drift.lineage_counts(champions)
    out = []
    for n in (int(counts.lower[-1]), int(counts.upper[-1])):
        if own:
            out.append(drift.drift(cell.treatment, cell.envs, champions[0], n, mutation, task=task))
        else:
            out.append(drift.drift_from_random(cell.treatment, cell.envs, n, mutation, task=task))
    return out


def check(study_dir: Path) -> None:
    study = model.load_study(study_dir)
    for cell in study.cells():
        t = study.treatment(cell.treatment, cell.envs)
        if not t.developmental or model.run_status(study, study_dir, cell).state != "finished":
            continue
        run = model.run_dir(study_dir, cell)
        champions = runio.read_champions(run)
        differing = int(np.sum(champions[-1] != champions[0]))
        own = differing <= champions[0].size / 2
        lower, upper = bands(cell, champions, runio.read_config(run).mutation, study.task, own)
        start, end = t.compression(champions[0]), t.compression(champions[-1])
        null = "its own lineage, drift from its generation-0 champion"
        if not own:
            null = "another lineage, drift from random genomes"
        text = "; ".join(f"{d.mean:.2f} [{d.low:.2f}, {d.high:.2f}] at {d.mutations}" for d in (lower, upper))
        print(
            f"{run.name}: {start:.2f} -> {end:.2f}, {differing} of {champions[0].size} weights differ ({null}): "
            f"{text}: {drift.verdict(end, lower, upper)}"
        )


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    check(Path(sys.argv[1]))
