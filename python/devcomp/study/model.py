"""What a study is, and its files: a grid of variants x E x seeds with shared settings,
what each run is expected to cost, and where each run stands on disk.

One idea, a study described: what the runners, `study status` and the analysis all read, and
nothing that runs, waits or prints (that is `runners`, `status` and `cli`); the named studies are
`presets`. A *variant* is a treatment with a selection method and a mutation operator (None: the
treatment's own). Its runs live in `STUDY_DIR/runs/<variant>-E<E>-seed<seed>` (`runio.run_name`); `log.jsonl` holds one
line per attempt at a run (`read_log`, `append_log`).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from .. import evolution, mutation as mutation_mod, registry, runio, selection as selection_mod, tasks, treatments
from ..runio import RunDirError
from ..sim import SimConfig
from ..treatments import Treatment
from . import simcache

STUDY_FORMAT = "devcomp-study-1"
STUDY_FILE = "study.json"
RUNS = "runs"
LOG = "log.jsonl"
LOCK = ".lock"
REPORT = "report"


class Variant(NamedTuple):
    """A treatment with a selection method and a mutation operator; None means the treatment's own."""

    treatment: str
    selection: str | None = None
    mutation: str | None = None

    @classmethod
    def make(cls, treatment: str, selection: str | None = None, mutation: str | None = None) -> Variant:
        """Checked, with a method equal to the treatment's own written as None (so names stay short)."""
        return cls(treatment, *runio.variant_methods(treatment, selection, mutation))

    @property
    def spec(self) -> treatments.TreatmentSpec:
        return treatments.spec(self.treatment)

    @property
    def name(self) -> str:
        return runio.variant_name(*self)

    @property
    def label(self) -> str:
        extra = [x for x in (self.selection, self.mutation and f"{self.mutation} mutation") if x]
        return ", ".join([self.spec.label] + extra)

    @property
    def selection_name(self) -> str:
        return self.selection or self.spec.selection

    @property
    def mutation_name(self) -> str:
        return self.mutation or self.spec.mutation

    def sort_key(self):
        return (
            self.spec.order,
            self.treatment,
            selection_mod.names().index(self.selection_name),
            mutation_mod.names().index(self.mutation_name),
        )


class Cell(NamedTuple):
    treatment: str
    envs: int
    seed: int
    selection: str | None = None
    mutation: str | None = None

    @property
    def variant(self) -> Variant:
        return Variant(self.treatment, self.selection, self.mutation)

    @property
    def name(self) -> str:
        return runio.run_name(*self)


def _optional_names(values, what) -> tuple:
    values = tuple(values) if values else (None,)
    if len(set(values)) != len(values):
        raise ValueError(f"{what} repeat a value: {list(values)}")
    return values


@dataclass(frozen=True)
class Study:
    """A grid of treatments (x selections x mutations) x E x seeds with shared settings."""

    treatments: tuple
    envs: tuple
    seeds: tuple
    population: int
    generations: int  # control-equivalent budget
    sim: SimConfig = SimConfig()
    reuse: bool = True
    selections: tuple = (None,)  # None: each treatment's own
    mutations: tuple = (None,)
    checkpoint_every: int | None = None  # what its runs checkpoint at; None: the default, 10
    task: str = tasks.DEFAULT  # the body its runs evolve for (devcomp.tasks)

    def __post_init__(self):
        object.__setattr__(self, "selections", _optional_names(self.selections, "selections"))
        object.__setattr__(self, "mutations", _optional_names(self.mutations, "mutations"))
        if not (self.treatments and self.envs and self.seeds):
            raise ValueError("a study needs at least one treatment, one E and one seed")
        for what in ("treatments", "envs", "seeds"):
            values = getattr(self, what)
            if len(set(values)) != len(values):
                raise ValueError(f"{what} repeat a value: {list(values)}")
        tasks.get(self.task)  # names the registered tasks
        for e in self.envs:
            treatments.check_envs(e, self.task)
        if any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in self.seeds):
            raise ValueError(f"seeds must be non-negative integers, got {list(self.seeds)}")
        if not isinstance(self.reuse, bool):
            raise ValueError(f"reuse must be true or false, got {self.reuse!r}")
        for what in ("population", "generations"):
            evolution.positive_integer(what, getattr(self, what))
        if self.checkpoint_every is not None:
            evolution.positive_integer("checkpoint_every", self.checkpoint_every)
        variants = self.variants()  # checks every name
        if len(set(variants)) != len(variants):
            raise ValueError(
                "two combinations of the grid are the same variant (a method named that is the "
                "treatment's own); name each once"
            )
        for v in variants:
            evolution.target_generations(self.treatment(v.treatment, 1), self.generations)
            evolution.check_population(self.population, selection_mod.get(v.selection_name))

    def treatment(self, name: str, envs: int) -> Treatment:
        """The treatment `name` at E = `envs` on the study's task."""
        return treatments.make_treatment(name, envs, self.task)

    def variants(self) -> list[Variant]:
        """Every combination, in report order."""
        found = {Variant.make(t, s, m) for t in self.treatments for s in self.selections for m in self.mutations}
        return sorted(found, key=Variant.sort_key)

    def cells(self) -> list[Cell]:
        """Every run, in grid order (variant, E, seed)."""
        return [
            Cell(v.treatment, e, s, v.selection, v.mutation)
            for v in self.variants()
            for e in self.envs
            for s in self.seeds
        ]

    def settings(self) -> dict:
        """What every run shares; runs made with other settings do not belong to this study."""
        return {
            # the quadruped is the default, written as absence: study.json of a quadruped study is fixed
            **({} if self.task == tasks.DEFAULT else {"task": self.task}),
            "population": self.population,
            "generations": self.generations,
            "sim": self.sim.to_dict(),
            "reuse": self.reuse,
        }

    def to_dict(self) -> dict:
        d = {
            "format": STUDY_FORMAT,
            "treatments": list(self.treatments),
            "envs": list(self.envs),
            "seeds": list(self.seeds),
            **self.settings(),
        }
        # only when used, so that studies of the paper's four keep their study.json
        if self.selections != (None,):
            d["selections"] = list(self.selections)
        if self.mutations != (None,):
            d["mutations"] = list(self.mutations)
        if self.checkpoint_every is not None:  # a study resumes with the interval it started with
            d["checkpoint_every"] = self.checkpoint_every
        plugins = registry.plugin_modules(
            treatment=self.treatments,
            selection=[s for s in self.selections if s],
            mutation=[m for m in self.mutations if m],
            task=[self.task],
        )
        if plugins:
            d["plugins"] = plugins
        return d

    @classmethod
    def from_dict(cls, d: dict) -> Study:
        registry.import_modules(
            d.get("plugins", []),
            "this study",
            treatment=d.get("treatments", []),
            selection=[s for s in d.get("selections", []) if s],
            mutation=[m for m in d.get("mutations", []) if m],
            task=[d.get("task", tasks.DEFAULT)],
        )
        return cls(
            treatments=tuple(d["treatments"]),
            envs=tuple(d["envs"]),
            seeds=tuple(d["seeds"]),
            population=d["population"],
            generations=d["generations"],
            sim=SimConfig(**d["sim"]),
            reuse=d["reuse"],
            selections=tuple(d.get("selections", [None])),
            mutations=tuple(d.get("mutations", [None])),
            checkpoint_every=d.get("checkpoint_every"),
            task=d.get("task", tasks.DEFAULT),
        )

    def describe(self) -> str:
        """One line: P, G and the simulator settings (what tells two studies apart)."""
        sim = (
            "published robot"
            if self.sim == SimConfig()
            else ", ".join(
                f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                for k, v in self.sim.to_dict().items()
                if SimConfig().to_dict().get(k) != v
            )
        )
        on = "" if self.task == tasks.DEFAULT else f"task {self.task}, "
        if self.task != tasks.DEFAULT and self.sim == SimConfig():
            sim = "default settings"
        return f"{on}P={self.population}, G={self.generations}, {sim}"


def check_growth(old: Study, new: Study) -> None:
    """A study continued with `new` instead of its own `old`: the same shared settings (a larger
    budget G extends its runs), the same checkpoint_every unless `old` recorded none, and every
    run of `old` kept (more seeds, treatments, methods, E or generations are how studies grow).
    A ValueError saying what differs; the cells that are new are then checked by `check_cells`."""
    if old.task != new.task:
        raise ValueError(f"the study was made for task {old.task!r}, not {new.task!r} (another task is another study)")
    differ = unextendable(old.settings(), new.settings())
    if differ:
        raise ValueError(
            "the study was made with other settings ("
            + "; ".join(f"{k} {old.settings()[k]!r} there, {new.settings()[k]!r} here" for k in differ)
            + ")"
        )
    if None not in (old.checkpoint_every, new.checkpoint_every) and old.checkpoint_every != new.checkpoint_every:
        raise ValueError(
            f"the study checkpoints every {old.checkpoint_every} generations, not {new.checkpoint_every} "
            f"(leave --checkpoint-every out, or give {old.checkpoint_every})"
        )
    kept = set(new.cells())
    dropped = [c.name for c in old.cells() if c not in kept]
    if dropped:
        shown = ", ".join(dropped[:6]) + (f" and {len(dropped) - 6} more" if len(dropped) > 6 else "")
        raise ValueError(
            f"this grid would leave out {len(dropped)} of the study's runs ({shown}); give a grid that "
            "holds the study's own (without --preset and grid flags a rerun reads it from study.json), "
            "or another --out"
        )


def check_cells(study: Study, cells, named=()) -> None:
    """Can each of these cells run as the study asks? (`Treatment.check_config`: a schedule its
    treatment cannot apply; `named`: the fields a command line gave.) For the cells a study is
    made or grown with, never those it has, so that every study made so far still resumes."""
    for treatment, envs in sorted({(c.treatment, c.envs) for c in cells}):
        study.treatment(treatment, envs).check_config(study.sim, named)


def cell_cost(study: Study, cell: Cell) -> float:
    """Expected simulations of one run: what the ETA and the run order go by.

    Generation 0 simulates everything; later ones what a mutation can have changed, from which
    sheets each simulation reads and where the mutation operator lands (clones make it less)."""
    t = study.treatment(cell.treatment, cell.envs)
    generations = t.generations(study.generations)
    per_generation = study.population * len(t.simulations)
    share = expected_share(cell.variant, cell.envs, study.task)
    nominal = per_generation * (1 + (generations - 1) * share)
    # a run the simulation cache answers simulates only the hits it checks
    return nominal / simcache.VERIFY_EVERY if covered(study, cell) else nominal


def keeps_cache(study: Study, cell: Cell) -> bool:
    """Whether a run keeps a simulation cache (`devcomp.study.simcache`): random search (no
    heredity) in a study of several E, whose runs of one seed draw the same genomes at every E.
    (A treatment with heredity shares only its generation 0: too little to record every
    simulation for.)"""
    return not study.treatment(cell.treatment, cell.envs).heredity and len(study.envs) > 1


def covered(study: Study, cell: Cell) -> bool:
    """Whether every simulation of a run is one that another run of the study simulates: a run
    that keeps a cache, below the study's largest E, on a task whose world is the same at both
    (the run of its seed at the largest E draws the same genomes and sees its environments)."""
    if not keeps_cache(study, cell):
        return False
    top, task = max(study.envs), tasks.get(study.task)
    return cell.envs < top and task.world_key(cell.envs) == task.world_key(top)


def covering(study: Study, cell: Cell) -> Cell | None:
    """The run whose simulations answer a covered run's (`covered`): its seed's at the largest E.
    A covered run starts only once that one has finished (`run_study`); started beside it, it would
    run ahead of it and simulate nearly everything again."""
    return cell._replace(envs=max(study.envs)) if covered(study, cell) else None


def run_order(study: Study, statuses: dict[Cell, RunStatus]) -> list[Cell]:
    """The unfinished runs in the order to start them.

    Runs already under way first (their work is sunk), then seed by seed, longest first
    within a seed: a study stopped part-way holds the same seeds of every treatment, so
    its comparisons stay balanced, at the price of a slightly longer tail at the end."""
    todo = [c for c in study.cells() if statuses[c].state != "finished"]
    return sorted(todo, key=lambda c: (statuses[c].state != "partial", c.seed, -cell_cost(study, c)))


def expected_share(variant: Variant, envs: int, task: str) -> float:
    """Share of the nominal simulations a run of `variant` at E = `envs` on `task` (its study's)
    simulates after generation 0, for planning."""
    t = treatments.make_treatment(variant.treatment, envs, task)
    return t.expected_share(mutation_mod.get(variant.mutation_name).sheet_probabilities(t.sheets))


def load_study(study_dir) -> Study:
    path = Path(study_dir) / STUDY_FILE
    d = runio.read_json(path)
    if d.get("format") != STUDY_FORMAT:
        raise RunDirError(f"{path}: format {d.get('format')!r}, expected {STUDY_FORMAT!r}")
    try:
        return Study.from_dict(d)
    except (KeyError, TypeError, ValueError) as exc:
        raise RunDirError(f"{path}: not a usable study definition ({exc!r})") from None


def run_dir(study_dir, cell: Cell) -> Path:
    return Path(study_dir) / RUNS / cell.name


class RunStatus(NamedTuple):
    state: str  # "new", "partial" or "finished"
    completed: int  # generations in its generations.csv
    target: int  # generations the study asks of it
    latest: tuple | None = None  # (worst, best) static fitness of the latest generation's champion


def unextendable(theirs: dict, ours: dict) -> list[str]:
    """The settings in which `theirs` (a run's or a study's) differs from `ours`, except a smaller
    budget G: such a run is one this study extends, and the engine's extension is byte-identical
    to having run the longer budget from the start."""
    return [k for k in ours if theirs[k] != ours[k] and not (k == "generations" and theirs[k] < ours[k])]


def run_status(study: Study, study_dir, cell: Cell) -> RunStatus:
    """Where a run stands, from its files; a run of other settings is a RunDirError.

    Finished means: the table and champions.npz hold every generation and
    champion.npz is the champion of the table's last row. (The engine writes
    checkpoint, table, champions, champion in that order, so a run killed
    between two of them has stale files, which its resume rewrites.)
    """
    d = run_dir(study_dir, cell)
    target = study.treatment(cell.treatment, cell.envs).generations(study.generations)
    if not (d / runio.CONFIG).exists():
        return RunStatus("new", 0, target)
    config = runio.read_config(d)
    theirs = {
        "task": config.treatment.task.name,
        "treatment": config.treatment.name,
        "envs": config.treatment.envs,
        "seed": config.seed,
        "selection": config.selection,
        "mutation": config.mutation,
        "population": config.population,
        "generations": config.budget,
        "sim": config.sim.to_dict(),
        "reuse": config.reuse,
    }
    ours = {
        "task": study.task,
        "treatment": cell.treatment,
        "envs": cell.envs,
        "seed": cell.seed,
        "selection": cell.variant.selection_name,
        "mutation": cell.variant.mutation_name,
        **study.settings(),
    }
    ours["sim"] = study.treatment(cell.treatment, cell.envs).configure(study.sim).to_dict()
    differ = unextendable(theirs, ours)
    if differ:
        diff = "; ".join(f"{k} {theirs[k]!r}, the study's {ours[k]!r}" for k in differ)
        raise RunDirError(f"{d}: a run of other settings ({diff})")
    if not (d / runio.TABLE).exists():
        return RunStatus("partial", 0, target)
    try:
        table = runio.read_table(d)
        if (
            len(table) == target
            and (d / runio.CHAMPION).exists()
            and (d / runio.CHAMPIONS).exists()
            and len(runio.read_champions(d)) == target
        ):
            champion = runio.read_champion(d)
            if champion.score == table["score"][-1] and champion.min_fitness == table["fitness_min"][-1]:
                return RunStatus("finished", target, target)
    except RunDirError as exc:
        # written from the checkpoint, so resuming rebuilds them (run_one does)
        raise runio.DamagedFileError(str(exc)) from None
    latest = (table["fitness_min"][-1], table["fitness_max"][-1]) if len(table) else None
    return RunStatus("partial", len(table), target, latest)


def read_log(study_dir) -> list[dict]:
    """log.jsonl: one record per run attempt (how long it took, on how many threads)."""
    path = Path(study_dir) / LOG
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            pass  # a line cut by a crash; the run itself is in its directory
    return records


def checkpoint_history(records: list[dict], run: str) -> list[tuple[int, int]]:
    """(generation, distinct genomes in the population) at each checkpoint the log's attempts of
    `run` wrote, by generation (a generation saved twice, by an interrupted attempt and its
    resume, is the same population: listed once). Empty when no attempt's record holds
    checkpoints."""
    seen = {int(g): int(n) for r in records if r.get("run") == run for g, n in r.get("checkpoints", ())}
    return sorted(seen.items())


def append_log(study_dir, record: dict) -> None:
    """Add one attempt's record to log.jsonl, on disk before this returns (the study process may die next)."""
    with open(Path(study_dir) / LOG, "a") as f:
        f.write(json.dumps(record, sort_keys=True) + "\n")
        f.flush()
        os.fsync(f.fileno())


def ms_per_simulation(core_seconds: float, simulations: int) -> float:
    """Core milliseconds per simulation run (NaN when none ran): the study status and the cost table."""
    return 1000 * core_seconds / simulations if simulations else math.nan
