"""What a study holds for its analysis: the finished runs of each variant at each E (`Group`), read
from the study directory by `collect` into `Results`.

Only finished runs are analysed (a partial run would pull the curves and the
champions toward an earlier generation); `Results.states` says how many there
are of how many. Rows are variants (a treatment with a selection method and a
mutation operator, see devcomp.study.Variant).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import drift, evolution, runio, tasks
from ..runio import RunDirError
from ..study import model, presets
from ..study.model import Study, Variant
from ..treatments import make_treatment
from .baselines import stand_still_fitness, zero_controller_fitness


@dataclass
class Group:
    """The finished runs of one variant at one E."""

    variant: Variant  # a plain treatment name is read as that treatment with its own methods
    envs: int
    env_names: tuple
    seeds: list[int] = field(default_factory=list)
    champion_fitness: list[np.ndarray] = field(default_factory=list)  # (E,) static, per run
    champion_faulted: list[bool] = field(default_factory=list)
    tables: list[np.ndarray] = field(default_factory=list)  # generations.csv per run
    distinct_genomes: list[int] = field(default_factory=list)  # in each run's final population
    # developmental runs: each champion lineage's start and mutation bracket, for drift (devcomp.drift)
    lineages: list[drift.LineageCounts] = field(default_factory=list)

    def __post_init__(self):
        if isinstance(self.variant, str):
            self.variant = Variant(self.variant)

    @property
    def runs(self) -> int:
        return len(self.seeds)

    @property
    def min_fitness(self) -> np.ndarray:
        return np.array([f.min() for f in self.champion_fitness])

    @property
    def max_fitness(self) -> np.ndarray:
        return np.array([f.max() for f in self.champion_fitness])

    @property
    def distinct(self) -> np.ndarray:
        """distinct_genomes per run, as floats: NaN for a Group built without run directories."""
        return np.array(self.distinct_genomes, dtype=float) if self.distinct_genomes else np.full(self.runs, math.nan)

    def column(self, name: str) -> np.ndarray:
        """(runs, generations) of one generations.csv column (finished runs all have the same length)."""
        return np.array([t[name] for t in self.tables], dtype=float)


@dataclass
class Results:
    study: Study
    study_dir: Path
    groups: dict[tuple[Variant, int], Group]
    states: dict[str, int]  # finished / partial / new (and OTHER_TASK, when there are any): counts over the grid
    log: list[dict]
    problems: list[str] = field(default_factory=list)  # runs that could not be read, and why
    left_out_seeds: tuple = ()  # the study's seeds that `collect(seeds=...)` did not read

    def __post_init__(self):
        self.groups = {(Variant(v) if isinstance(v, str) else v, e): g for (v, e), g in self.groups.items()}

    @property
    def variants(self) -> list[Variant]:
        """The variants in report order (the registry's order, then selection and mutation)."""
        return sorted({v for v, _ in self.groups}, key=Variant.sort_key)

    @property
    def task(self) -> tasks.Task:
        """The body the study's runs evolved for (devcomp.tasks): its baseline, environment names,
        and whether the paper's numbers belong beside it (`published`)."""
        return tasks.get(self.study.task)

    @property
    def stand_still(self) -> float:
        """The median over the largest E's environments of the task's zero controller (the quadruped
        standing still): the baseline the reports name (specialists: `specialist_line`)."""
        return stand_still_fitness(self.study.sim, max(self.study.envs), self.study.task)

    @property
    def specialist_line(self) -> float:
        """The zero controller's score in its worst environment of the largest E: a champion whose
        worst environment is below it does worse there than not moving at all does anywhere, so it
        is a specialist, and the zero controller itself never is one. Where the zero controller
        scores alike in every environment (the quadruped at E <= 2) it is `stand_still`."""
        return float(min(self.zero_controller.values()))

    @property
    def zero_controller(self) -> dict[str, float]:
        """The task's zero controller in each environment of the largest E, by environment name:
        what `stand_still` is the median of."""
        envs = max(self.study.envs)
        scores = zero_controller_fitness(self.study.sim, envs, self.study.task)
        return dict(zip(self.task.env_names[:envs], scores))

    @property
    def generations(self) -> dict[Variant, int]:
        """The generations each variant runs on the study's control-equivalent budget G (DC half)."""
        return {v: make_treatment(v.treatment, 1).generations(self.study.generations) for v in self.variants}

    @property
    def developmental(self) -> list[Variant]:
        """The variants whose treatment develops (DC, reverse DC), in report order."""
        return [v for v in self.variants if make_treatment(v.treatment, 1).developmental]

    @property
    def budget_share(self) -> float:
        """The study's budget per run (P x G) as a share of the paper preset's."""
        s, paper = self.study, presets.PRESETS["paper"]
        return s.population * s.generations / (paper.population * paper.generations)

    @property
    def colours(self) -> dict[Variant, str]:
        """Each variant's colour: its treatment's, shaded for the second and later variants of it."""
        colours: dict[Variant, str] = {}
        seen: dict[str, int] = {}
        for v in self.variants:
            k = seen[v.treatment] = seen.get(v.treatment, -1) + 1
            colours[v] = _shade(v.spec.colour, k)
        return colours


def _shade(colour: str, k: int) -> str:
    """The k-th shade of a colour: 0 is itself, then alternately darker and lighter."""
    if k == 0:
        return colour
    from matplotlib.colors import to_hex, to_rgb

    rgb = np.array(to_rgb(colour))
    step = 0.28 * ((k + 1) // 2)
    mixed = rgb * (1 - step) if k % 2 else rgb + (1 - rgb) * step
    return to_hex(tuple(np.clip(mixed, 0, 1)))


OTHER_TASK = "of another task"  # the state of a run in a study's place that another task's run holds


def _task_of(run_dir: Path) -> str | None:
    """The task a run directory's config.json names, if it can be read."""
    try:
        return runio.read_config(run_dir).treatment.task.name
    except Exception:  # unreadable or damaged: the run's own error says so
        return None


class NoFinishedRun(ValueError):
    """A study with no finished run to analyze (`collect(..., require_finished=True)`)."""

    def __init__(self, study_dir, states: dict[str, int]):
        self.study_dir, self.states = study_dir, states
        counted = ", ".join(f"{n} {k}" for k, n in states.items() if n)
        super().__init__(f"{study_dir}: no finished run to analyze ({counted})")


def collect(
    study_dir, seeds: int | None = None, on_problem: Callable[[str], None] | None = None, require_finished: bool = False
) -> Results:
    """Read a study: its definition, every finished run's champion and table, the run log.

    `seeds` = n reads seeds 0..n-1 only, so that a study cut part-way through a seed can be
    analysed at the seeds every cell holds; `Results.study` is then the study narrowed to them.
    `on_problem` is called with each run that could not be read (`Results.problems`), in order;
    `require_finished` raises NoFinishedRun for a study without a finished run (the command line's
    rule: a report of empty tables says nothing).
    """
    given = study_dir
    study_dir = Path(study_dir)
    s = model.load_study(study_dir)
    left_out: tuple = ()
    if seeds is not None:
        kept = tuple(x for x in s.seeds if x < seeds)
        if not kept:
            raise ValueError(f"{study_dir}: no seed below {seeds} (the study has seeds {list(s.seeds)})")
        left_out = tuple(x for x in s.seeds if x >= seeds)
        s = replace(s, seeds=kept)
    groups, states, problems = {}, {"finished": 0, "partial": 0, "new": 0}, []
    for v in s.variants():
        for e in s.envs:
            groups[(v, e)] = Group(v, e, s.treatment(v.treatment, e).env_names)
    for cell in s.cells():
        d = model.run_dir(study_dir, cell)
        try:
            status = model.run_status(s, study_dir, cell)
            if status.state == "finished":
                champion, table = runio.read_champion(d), runio.read_table(d)
                population = runio.read_population(d)
                developmental = s.treatment(cell.treatment, cell.envs).developmental
                lineage = drift.lineage_counts(runio.read_champions(d)) if developmental else None
        except RunDirError as exc:
            # one damaged run must not hide the others; the report names it (a run of another
            # task as such: it is no partial run of this study, and no rerun finishes it)
            key = OTHER_TASK if _task_of(d) not in (None, s.task) else "partial"
            states[key] = states.get(key, 0) + 1
            problems.append(str(exc))
            continue
        states[status.state] += 1
        if status.state != "finished":
            continue
        g = groups[(cell.variant, cell.envs)]
        g.seeds.append(cell.seed)
        g.champion_fitness.append(np.asarray(champion.env_fitness, float))
        g.champion_faulted.append(bool(np.any(champion.faults)))
        g.tables.append(table)
        g.distinct_genomes.append(evolution.distinct_genomes(population))
        if lineage is not None:
            g.lineages.append(lineage)
    results = Results(s, study_dir, groups, states, model.read_log(study_dir), problems, left_out)
    if on_problem is not None:
        for problem in problems:
            on_problem(problem)
    if require_finished and not states["finished"]:
        raise NoFinishedRun(given, states)
    return results
