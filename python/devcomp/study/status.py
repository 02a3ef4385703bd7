"""Where a whole study stands, read without touching it (a `study run` may be working on it):
every run's status, and what its log says the study has cost. What `study status` prints.
"""

from __future__ import annotations

from typing import NamedTuple

from ..runio import RunDirError
from .model import Study, cell_cost, load_study, ms_per_simulation, read_log, run_status


class Progress(NamedTuple):
    """Where a whole study stands: every run's status, and what its log says it has cost."""

    study: Study
    statuses: dict  # Cell -> RunStatus, for the runs that could be read
    unreadable: dict  # Cell -> why not
    core_seconds: float  # every attempt in log.jsonl: interrupted ones and adopted runs' included
    simulations: int  # what those attempts simulated
    adopted: int  # runs copied in from other studies (their cost is counted as the cost tables do)
    left: float  # expected simulations still to run (cell_cost of the generations not yet done)
    recent_core_seconds: float  # the latest attempts holding RECENT_SIMULATIONS: what the ETA goes by
    recent_simulations: int
    cached: int = 0  # simulations the simulation cache answered instead (devcomp.study.simcache)

    @property
    def core_ms_per_simulation(self) -> float:
        return ms_per_simulation(self.core_seconds, self.simulations)

    @property
    def recent_core_ms_per_simulation(self) -> float:
        return ms_per_simulation(self.recent_core_seconds, self.recent_simulations)


# The ETA's rate comes from the latest attempts run here only: a study resumed on a slower (or busier)
# machine than its first sessions' would otherwise be promised their speed.
RECENT_SIMULATIONS = 20_000


def _core_seconds(attempt: dict) -> float:
    return attempt.get("seconds", 0.0) * attempt.get("threads", 1)


def _simulations(attempt: dict) -> int:
    """The simulations an attempt ran: those its run asked for, less those the cache answered."""
    return attempt.get("simulations", 0) - attempt.get("cached", 0)


def read_progress(study_dir) -> Progress:
    """Read a study's state without touching it (it may be running meanwhile)."""
    study = load_study(study_dir)
    statuses, unreadable = {}, {}
    for cell in study.cells():
        try:
            statuses[cell] = run_status(study, study_dir, cell)
        except RunDirError as exc:
            unreadable[cell] = str(exc)
    attempts = read_log(study_dir)
    left = sum(cell_cost(study, c) * (1 - s.completed / s.target) for c, s in statuses.items())
    left += sum(cell_cost(study, c) for c in unreadable)
    recent: list[dict] = []
    # the log is appended to as attempts end; an adopted run's record (its source's cost) is no rate of ours
    for attempt in reversed([r for r in attempts if not r.get("adopted_from")]):
        if sum(map(_simulations, recent)) >= RECENT_SIMULATIONS:
            break
        recent.append(attempt)
    return Progress(
        study,
        statuses,
        unreadable,
        sum(map(_core_seconds, attempts)),
        sum(map(_simulations, attempts)),
        len({r["run"] for r in attempts if r.get("adopted_from")}),
        left,
        sum(map(_core_seconds, recent)),
        sum(map(_simulations, recent)),
        sum(r.get("cached", 0) for r in attempts),
    )
