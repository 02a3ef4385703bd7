"""Where a whole study stands, read without touching it (a `study run` may be working on it):
every run's status, and what its log says the study has cost. What `study status` prints.
"""

from __future__ import annotations

from typing import NamedTuple

from .. import runio
from ..runio import RunDirError
from .model import Study, cell_cost, load_study, ms_per_simulation, read_log, run_dir, run_status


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
    warnings: tuple = ()  # what `study status` warns of (`code_warnings`)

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
    """Read a study's state without touching it (it may be running meanwhile): what `study status` shows.

    Parameters
    ----------
    study_dir : str or path
        The study directory.

    Returns
    -------
    Progress
        Every run's status (runs that cannot be read are listed with why), the cost its log
        records, the expected simulations still to run, and the warnings `study status` gives.

    Raises
    ------
    devcomp.runio.RunDirError
        If study.json is missing, damaged or not a usable study definition.
    """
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
        tuple(code_warnings(study_dir, study)),
    )


def _code(attempt: dict) -> tuple:
    sources = attempt.get("simulation_sources") or {}
    return sources.get("basis"), sources.get("sha256")


def _revision(attempt: dict) -> str:
    source = attempt.get("source")
    if not source:
        return f"devcomp {attempt.get('devcomp_version')}, not from a checkout"
    return f"commit {source['commit'][:12]}" + (", dirty" if source.get("dirty") else "")


def code_warnings(study_dir, study: Study) -> list[str]:
    """One line when the study's runs were made by simulation code that differs: the attempts'
    provenance.json records of the hash of the simulation code (runio.provenance), compared over
    every attempt of every run. Runs without the file are counted, not guessed
    at. Nothing when every recorded attempt ran the same code."""
    by_code: dict[tuple, dict] = {}  # code -> {"runs": set, "revisions": set}
    unknown = 0
    for cell in study.cells():
        attempts = runio.read_provenance(run_dir(study_dir, cell))
        if not attempts:
            unknown += (run_dir(study_dir, cell) / runio.CONFIG).exists()
        for a in attempts:
            seen = by_code.setdefault(_code(a), {"runs": set(), "revisions": set()})
            seen["runs"].add(cell.name)
            seen["revisions"].add(_revision(a))
    if len(by_code) < 2:
        return []
    versions = "; ".join(
        f"{sha[:12] if sha else 'unknown'} ({basis}; {', '.join(sorted(seen['revisions']))}) in "
        f"{len(seen['runs'])} run{'' if len(seen['runs']) == 1 else 's'}: {', '.join(sorted(seen['runs']))}"
        for (basis, sha), seen in sorted(by_code.items(), key=lambda kv: str(kv[0]))
    )
    more = f"; {unknown} more runs have no provenance.json" if unknown else ""
    return [
        f"the runs were made by {len(by_code)} versions of the simulation code, so they may not be "
        f"comparable: {versions}{more} (provenance.json in each run); `python -m devcomp.replay RUN_DIR` "
        "checks to the bit whether the code installed now simulates a run's champion as recorded"
    ]
