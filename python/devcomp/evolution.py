"""The paper's genetic algorithm over the four treatments, reproducible and resumable.

(mu + lambda) truncation with mu = lambda = P; each child is a copy of a
uniformly chosen parent with exactly one weight mutated, w <- clip(N(w, |w|), -1, 1).
Each generation sends every simulation that must run to the evaluator in one
call; a child reuses its parent's results for every simulation its mutation
cannot have changed. One seed determines the whole run (`make_rng`).

    result = devcomp.evolution.run(treatment="dc", envs=2, seed=1, population=20, generations=40)
    result.table["fitness_min"], result.champion.genome

See docs/evolution.md for the design and the interpretation choices.
"""
from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, NamedTuple, Optional

import numpy as np

from . import runio
from .runio import RunDirError
from .sim import WEIGHT_SHAPE, SimConfig, evaluate_batch
from .treatments import SIMULATION_DTYPE, TREATMENTS, Treatment, make_treatment

__all__ = ["TREATMENTS", "PRESETS", "Champion", "Evolution", "RunDirError", "RunResult",
           "initial_genomes", "load_champion", "load_champion_genomes", "load_table", "make_rng", "mutate", "resume",
           "run", "select", "table_dtype"]

CHECKPOINT_FORMAT = "devcomp-checkpoint-1"
RUN_FORMAT = "devcomp-run-1"
#: Checkpoint every this many generations unless told otherwise. config.json records
#: `checkpoint_every` only when a run uses another value, so default runs keep their bytes.
CHECKPOINT_EVERY = 10


class Preset(NamedTuple):
    population: int
    generations: int  # control-equivalent budget


#: `paper` is the published budget; `quick` is sized for about two minutes of DC at E = 3 on 2 cores.
PRESETS = {"quick": Preset(population=30, generations=130), "paper": Preset(population=200, generations=1500)}

Evaluator = Callable[..., tuple]


# ---------------------------------------------------------------- randomness

def make_rng(seed: int) -> np.random.Generator:
    """The seed contract: one generator, PCG64 over SeedSequence(seed), for the whole run.

    It draws, in this order: the initial population (`initial_genomes`); then per
    generation either the mutations of `mutate` (parents, sheets, rows, columns,
    normals) or, for random search, a fresh population. Nothing else draws.
    """
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed))))


def initial_genomes(rng: np.random.Generator, count: int, sheets: int) -> np.ndarray:
    """(count, sheets, 5, 8) weights, each clip(N(0, 1), -1, 1)."""
    return np.clip(rng.standard_normal((count, sheets) + WEIGHT_SHAPE), -1.0, 1.0)


# ---------------------------------------------------------------- variation and selection

class Mutation(NamedTuple):
    children: np.ndarray  # (n, S, 5, 8)
    parent: np.ndarray    # (n,) index of each child's parent
    sheet: np.ndarray     # (n,) where the one mutation landed
    row: np.ndarray
    col: np.ndarray
    changed: np.ndarray   # (n,) bool: False means the child is a clone of its parent


def mutate(parents: np.ndarray, rng: np.random.Generator, count: Optional[int] = None) -> Mutation:
    """`count` children (default: as many as parents), each one mutation away from its parent.

    A weight at 0 has sigma 0 and a sample clipped back to +/-1 leaves the weight
    as it was: such children are clones and `changed` says so.
    """
    n_parents, sheets = parents.shape[:2]
    count = n_parents if count is None else count
    parent = rng.integers(n_parents, size=count)
    sheet = rng.integers(sheets, size=count)
    row = rng.integers(WEIGHT_SHAPE[0], size=count)
    col = rng.integers(WEIGHT_SHAPE[1], size=count)
    children = parents[parent]
    child = np.arange(count)
    old = children[child, sheet, row, col]
    new = np.clip(rng.normal(old, np.abs(old)), -1.0, 1.0)
    children[child, sheet, row, col] = new
    return Mutation(children, parent, sheet, row, col, new != old)


def select(parent_scores: np.ndarray, child_scores: np.ndarray, mu: int) -> np.ndarray:
    """Indices into (parents then children) of the `mu` new parents, best first.

    A stable sort on descending score puts an old parent before any child of equal
    score, so on a tie the parent stays. NaN scores sort last.
    """
    scores = np.concatenate([parent_scores, child_scores])
    return np.argsort(-scores, kind="stable")[:mu]


# ---------------------------------------------------------------- the per-generation table

def table_dtype(treatment: Treatment) -> np.dtype:
    """One row per generation, about the generational champion (the best of the population).

    evaluations: nominal simulations so far (the paper's budget); simulations: those
    actually run so far; fitness_*: the champion's non-developmental fitness;
    dev_fitness_*: its developing simulations (NaN without development);
    faults: faulted simulations among this generation's evaluations.
    """
    envs = treatment.env_names
    fields = [("generation", "i8"), ("evaluations", "i8"), ("simulations", "i8"), ("score", "f8")]
    fields += [(f"fitness_{e}", "f8") for e in envs] + [("fitness_min", "f8"), ("fitness_max", "f8")]
    fields += [(f"dev_fitness_{e}", "f8") for e in envs]
    fields += [("compression", "f8"), ("median_score", "f8"), ("faults", "i8")]
    return np.dtype(fields)


@dataclass(frozen=True, eq=False)
class Champion:
    """One individual with all its simulation results."""

    treatment: str
    envs: int
    sheet_names: tuple
    genome: np.ndarray        # (S, 5, 8)
    simulations: np.ndarray   # SIMULATION_DTYPE: what fitness[j] is
    fitness: np.ndarray       # (n,) per simulation
    faults: np.ndarray        # (n,) bool
    score: float              # mean of fitness
    env_fitness: np.ndarray   # (E,) non-developmental fitness per environment
    dev_fitness: np.ndarray   # (E,) developing simulation per environment, NaN without development
    compression: float
    generation: int           # the generation it was born in

    @property
    def min_fitness(self) -> float:
        """Worst-environment non-developmental fitness: the paper's table statistic."""
        return float(self.env_fitness.min())


def _champion(treatment: Treatment, genome, fitness, faults, birth) -> Champion:
    dev = treatment.developing_simulation
    return Champion(
        treatment=treatment.name, envs=treatment.envs, sheet_names=treatment.sheet_names,
        genome=genome, simulations=treatment.simulations, fitness=fitness, faults=faults,
        score=float(fitness.mean()), env_fitness=fitness[treatment.static_simulation],
        dev_fitness=np.where(dev >= 0, fitness[dev], np.nan),
        compression=treatment.compression(genome), generation=int(birth))


# ---------------------------------------------------------------- the algorithm

@dataclass(frozen=True, eq=False)
class State:
    """Everything after a completed generation. Replaced whole, never edited, so an
    interrupt between two statements cannot leave a half-updated run."""

    generation: int           # the last completed generation
    genomes: np.ndarray       # (P, S, 5, 8), best first
    fitness: np.ndarray       # (P, n) per-simulation results
    faults: np.ndarray        # (P, n)
    scores: np.ndarray        # (P,)
    birth: np.ndarray         # (P,) generation each individual was born in
    evaluations: int
    simulations: int
    rng_state: dict
    rows: tuple
    champions: tuple          # each generation's champion genome, (S, 5, 8)


class Evolution:
    """One run's algorithm: `step()` completes one generation."""

    def __init__(self, treatment: Treatment, population: int, seed: int,
                 config: Optional[SimConfig] = None, evaluator: Optional[Evaluator] = None,
                 threads: Optional[int] = None, reuse: bool = True, state: Optional[State] = None):
        self.treatment = treatment
        self.population = positive_integer("population", population)
        self.seed = seed
        self.config = SimConfig() if config is None else config
        if not isinstance(self.config, SimConfig):
            raise ValueError(f"config must be a devcomp.SimConfig, got {type(self.config).__name__}")
        self.evaluator = evaluate_batch if evaluator is None else evaluator
        self.threads = threads
        self.reuse = bool(reuse)
        self.rng = make_rng(seed)
        self.state = state
        if state is not None:
            self.rng.bit_generator.state = state.rng_state
        self.dtype = table_dtype(treatment)

    @property
    def completed(self) -> int:
        return 0 if self.state is None else self.state.generation + 1

    def step(self) -> None:
        t, p = self.treatment, self.population
        n = len(t.simulations)
        previous = self.state
        if previous is not None and t.heredity:
            m = mutate(previous.genomes, self.rng, p)
            genomes = m.children
            fitness, faults = previous.fitness[m.parent], previous.faults[m.parent]
            # a simulation depends only on the sheets it reads: re-run those of the mutated sheet
            rerun = m.changed[:, None] & t.uses[m.sheet] if self.reuse else np.ones((p, n), dtype=bool)
        else:
            # generation 0, and every generation of random search: fresh draws
            genomes = initial_genomes(self.rng, p, t.sheets)
            fitness, faults = np.empty((p, n)), np.empty((p, n), dtype=bool)
            rerun = np.ones((p, n), dtype=bool)
        ran = self._simulate(genomes, rerun, fitness, faults)
        generation_faults = int(faults.sum())
        scores = fitness.mean(axis=1)
        generation = 0 if previous is None else previous.generation + 1
        birth = np.full(p, generation, dtype=np.int64)

        if previous is None:
            keep = select(scores[:0], scores, p)
        else:
            # old parents first, so that on a tie the parent stays
            keep = select(previous.scores, scores, p)
            genomes, fitness, faults, scores, birth = (
                np.concatenate([old, new]) for old, new in
                ((previous.genomes, genomes), (previous.fitness, fitness), (previous.faults, faults),
                 (previous.scores, scores), (previous.birth, birth)))
        genomes, fitness, faults, scores, birth = genomes[keep], fitness[keep], faults[keep], scores[keep], birth[keep]

        evaluations = (0 if previous is None else previous.evaluations) + p * n
        simulations = (0 if previous is None else previous.simulations) + ran
        champion = _champion(t, genomes[0], fitness[0], faults[0], birth[0])
        row = (generation, evaluations, simulations, champion.score,
               *champion.env_fitness.tolist(), champion.min_fitness, float(champion.env_fitness.max()),
               *champion.dev_fitness.tolist(), champion.compression, float(np.median(scores)),
               generation_faults)
        rows = () if previous is None else previous.rows
        champions = () if previous is None else previous.champions
        self.state = State(generation, genomes, fitness, faults, scores, birth, evaluations,
                           simulations, self.rng.bit_generator.state, rows + (row,),
                           champions + (genomes[0],))

    def _simulate(self, genomes, rerun, fitness, faults) -> int:
        """Run the marked simulations in one evaluator call; write results in place."""
        individual, sim = np.nonzero(rerun)
        if len(individual) == 0:
            return 0
        spec = self.treatment.simulations
        bases = genomes[individual, spec["base"][sim]]
        targets = genomes[individual, spec["target"][sim]]
        result = self.evaluator(bases, targets, spec["env"][sim].astype(np.int32),
                                config=self.config, threads=self.threads)
        got_fitness, got_faults = (np.asarray(a) for a in result)
        if got_fitness.shape != individual.shape or got_faults.shape != individual.shape:
            raise ValueError(f"evaluator returned shapes {got_fitness.shape} and {got_faults.shape}, "
                             f"expected ({len(individual)},)")
        fitness[individual, sim] = got_fitness
        faults[individual, sim] = got_faults
        return len(individual)

    # what a run directory needs

    def table(self) -> np.ndarray:
        return np.array(list(self.state.rows) if self.state else [], dtype=self.dtype)

    def champion_genomes(self) -> np.ndarray:
        """(generations, S, 5, 8): the champion genome of every completed generation."""
        return np.array(self.state.champions).reshape((-1,) + self.treatment.genome_shape)

    def champion(self) -> Champion:
        s = self.state
        return _champion(self.treatment, s.genomes[0], s.fitness[0], s.faults[0], s.birth[0])

    def identity(self) -> dict:
        """What determines the run's trajectory; a checkpoint must match it exactly."""
        return {"format": RUN_FORMAT, "treatment": self.treatment.name, "envs": self.treatment.envs,
                "seed": int(self.seed), "population": self.population, "reuse": self.reuse,
                "sim": self.config.to_dict()}


# ---------------------------------------------------------------- run directory contents

def _run_config(evo: Evolution, budget: int, checkpoint_every: int = CHECKPOINT_EVERY) -> dict:
    from . import __version__
    t = evo.treatment
    identity = evo.identity()
    return {
        "format": identity["format"],
        "devcomp_version": __version__,
        "numpy_version": np.__version__,
        "treatment": t.name,
        "envs": t.envs,
        "environments": list(t.env_names),
        "seed": identity["seed"],
        "population": evo.population,
        "budget_generations": budget,
        "generations": t.generations(budget),
        "evaluations_per_generation": evo.population * len(t.simulations),
        "reuse": evo.reuse,
        "sheets": list(t.sheet_names),
        "simulations": [{"base": t.sheet_names[s["base"]], "target": t.sheet_names[s["target"]],
                         "env": t.env_names[s["env"]], "developmental": bool(s["developmental"])}
                        for s in t.simulations],
        "sim": identity["sim"],
        # how the run is driven, not what it computes: kept across resumes, never part of its identity
        **({} if checkpoint_every == CHECKPOINT_EVERY else {"checkpoint_every": checkpoint_every}),
    }


def _checkpoint_arrays(evo: Evolution) -> dict:
    s = evo.state
    return {
        "format": np.array(CHECKPOINT_FORMAT),
        "identity": np.array(json.dumps(evo.identity(), sort_keys=True)),
        "generation": np.int64(s.generation),
        "genomes": s.genomes, "fitness": s.fitness, "faults": s.faults, "scores": s.scores,
        "birth": s.birth,
        "evaluations": np.int64(s.evaluations), "simulations": np.int64(s.simulations),
        "rng_state": np.array(json.dumps(s.rng_state, sort_keys=True)),
        "table": evo.table(),
        "champions": evo.champion_genomes(),
    }


def _load_state(path: Path, evo: Evolution) -> State:
    """The checkpoint's state, after checking it belongs to `evo`'s run and is whole."""
    a = runio.read_npz(path, ["format", "identity", "generation", "genomes", "fitness", "faults",
                              "scores", "birth", "evaluations", "simulations", "rng_state", "table",
                              "champions"])

    def bad(problem: str) -> RunDirError:
        return RunDirError(f"{path}: {problem}")

    if a["format"].shape != () or str(a["format"]) != CHECKPOINT_FORMAT:
        raise bad(f"not a {CHECKPOINT_FORMAT} file")
    try:
        theirs = json.loads(str(a["identity"]))
        rng_state = json.loads(str(a["rng_state"]))
    except json.JSONDecodeError as exc:
        raise bad(f"corrupt ({exc})") from None
    ours = evo.identity()
    if theirs != ours:
        keys = sorted(set(theirs) | set(ours), key=str)
        diff = "; ".join(f"{k}: {theirs.get(k)!r} in the checkpoint, {ours.get(k)!r} in this run"
                         for k in keys if theirs.get(k) != ours.get(k))
        raise bad(f"made by a different run ({diff})")

    t, p = evo.treatment, evo.population
    n = len(t.simulations)
    expected = {"genomes": ((p,) + t.genome_shape, "f8"), "fitness": ((p, n), "f8"),
                "faults": ((p, n), "?"), "scores": ((p,), "f8"), "birth": ((p,), "i8")}
    for name, (shape, kind) in expected.items():
        if a[name].shape != shape or a[name].dtype != np.dtype(kind):
            raise bad(f"{name} has shape {a[name].shape} and dtype {a[name].dtype}, "
                      f"expected {shape} {np.dtype(kind)}")
    generation = int(a["generation"])
    table = a["table"]
    if generation < 0 or table.dtype != evo.dtype or table.shape != (generation + 1,):
        raise bad(f"table does not match generation {generation}")
    if a["champions"].shape != (generation + 1,) + t.genome_shape or a["champions"].dtype != np.float64:
        raise bad(f"champions has shape {a['champions'].shape}, expected one genome per generation")
    if int(a["evaluations"]) != (generation + 1) * p * n:
        raise bad(f"evaluations {int(a['evaluations'])} do not match generation {generation}")
    if not (np.all(np.abs(a["genomes"]) <= 1.0) and np.array_equal(a["scores"], a["fitness"].mean(axis=1))):
        raise bad("genomes or scores are inconsistent")
    try:
        np.random.PCG64().state = rng_state
    except (TypeError, ValueError, KeyError) as exc:
        raise bad(f"bad random generator state ({exc})") from None
    return State(generation, a["genomes"], a["fitness"], a["faults"], a["scores"], a["birth"],
                 int(a["evaluations"]), int(a["simulations"]), rng_state,
                 tuple(table.tolist()), tuple(a["champions"]))


def _save(run_dir: Path, evo: Evolution) -> None:
    # the checkpoint first: it is the truth the other files are derived from
    runio.atomic_write(run_dir / runio.CHECKPOINT, runio.npz_bytes(_checkpoint_arrays(evo)))
    runio.atomic_write(run_dir / runio.TABLE, runio.csv_bytes(evo.table()))
    runio.atomic_write(run_dir / runio.CHAMPIONS, runio.npz_bytes({"genomes": evo.champion_genomes()}))
    # the run champion last: a champion.npz that matches the table's last row marks a finished save
    runio.atomic_write(run_dir / runio.CHAMPION, runio.npz_bytes(_champion_arrays(evo.champion())))


def _champion_arrays(c: Champion) -> dict:
    return {"treatment": np.array(c.treatment), "envs": np.int64(c.envs),
            "sheet_names": np.array(c.sheet_names), "genome": c.genome, "simulations": c.simulations,
            "fitness": c.fitness, "faults": c.faults, "score": np.float64(c.score),
            "env_fitness": c.env_fitness, "dev_fitness": c.dev_fitness,
            "compression": np.float64(c.compression), "generation": np.int64(c.generation)}


def load_champion(run_dir) -> Champion:
    """The run champion saved in `run_dir` (its champion.npz)."""
    path = Path(run_dir) / runio.CHAMPION
    a = runio.read_npz(path, ["treatment", "envs", "sheet_names", "genome", "simulations", "fitness",
                              "faults", "score", "env_fitness", "dev_fitness", "compression",
                              "generation"])
    if a["simulations"].dtype != SIMULATION_DTYPE:
        raise RunDirError(f"{path}: simulations have dtype {a['simulations'].dtype}")
    return Champion(treatment=str(a["treatment"]), envs=int(a["envs"]),
                    sheet_names=tuple(str(s) for s in a["sheet_names"]), genome=a["genome"],
                    simulations=a["simulations"], fitness=a["fitness"], faults=a["faults"],
                    score=float(a["score"]), env_fitness=a["env_fitness"], dev_fitness=a["dev_fitness"],
                    compression=float(a["compression"]), generation=int(a["generation"]))


def load_champion_genomes(run_dir) -> np.ndarray:
    """(generations, S, 5, 8): every generation's champion genome (champions.npz)."""
    return runio.read_npz(Path(run_dir) / runio.CHAMPIONS, ["genomes"])["genomes"]


def load_table(run_dir) -> np.ndarray:
    """The run's generations.csv as a numpy structured array."""
    return runio.read_csv(Path(run_dir) / runio.TABLE)


# ---------------------------------------------------------------- driving a run

@dataclass(frozen=True, eq=False)
class RunResult:
    treatment: Treatment
    table: np.ndarray         # table_dtype(treatment), one row per completed generation
    champion: Champion        # the run champion
    genomes: np.ndarray       # the final population, best first
    scores: np.ndarray
    config: dict              # what config.json holds
    run_dir: Optional[Path]
    complete: bool            # False when stopped early by stop_after


def positive_integer(name: str, value) -> int:
    """`value` as an int, or a ValueError naming `name` (bools are not integers here)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _check_driving(checkpoint_every, progress, stop_after) -> None:
    """Checked before anything is written, so a bad argument leaves no trace."""
    positive_integer("checkpoint_every", checkpoint_every)
    if stop_after is not None:
        positive_integer("stop_after", stop_after)
    if progress not in (None, "bar", "log"):
        raise ValueError(f"progress must be None, 'bar' or 'log', got {progress!r}")


def _target(treatment: Treatment, budget) -> int:
    budget = positive_integer("generations", budget)
    target = treatment.generations(budget)
    if target < 1:
        raise ValueError(f"generations must be at least 2 for {treatment.name} (it runs half the "
                         f"control-equivalent budget), got {budget}")
    return target


def run(treatment: str = "dc", envs: int = 2, seed: int = 0, population: Optional[int] = None,
        generations: Optional[int] = None, *, config: Optional[SimConfig] = None,
        threads: Optional[int] = None, evaluator: Optional[Evaluator] = None, reuse: bool = True,
        out=None, checkpoint_every: Optional[int] = CHECKPOINT_EVERY, progress: Optional[str] = None,
        stop_after: Optional[int] = None) -> RunResult:
    """Run one experiment from generation 0.

    `generations` is the control-equivalent budget: DC and reverse DC run half as
    many generations, so every treatment gets generations * population * envs
    nominal simulations. Defaults: the `quick` preset. Files are written only when
    `out` (a run directory) is given. `progress`: None, "bar" (tqdm) or "log".
    `stop_after`: stop once that many generations are complete (resume later).
    While it writes `out`, the run holds `out`/.lock: a second writer is refused.
    """
    checkpoint_every = CHECKPOINT_EVERY if checkpoint_every is None else checkpoint_every
    _check_driving(checkpoint_every, progress, stop_after)
    t = make_treatment(treatment, envs)
    population = PRESETS["quick"].population if population is None else population
    budget = PRESETS["quick"].generations if generations is None else generations
    target = _target(t, budget)
    evo = Evolution(t, population, seed, config, evaluator, threads, reuse)
    runio.check_memory(evo.population, t.sheets, len(t.simulations), target)
    run_config = _run_config(evo, budget, checkpoint_every)
    if out is None:
        return _drive(evo, target, run_config, None, checkpoint_every, progress, stop_after)
    run_dir = Path(out)
    if run_dir.exists() and not run_dir.is_dir():
        raise RunDirError(f"{run_dir}: exists and is not a directory")
    with runio.RunLock(run_dir):
        existing = runio.existing_results(run_dir)
        if existing:
            raise RunDirError(f"{run_dir} already holds a run ({', '.join(existing)}): resume it "
                              f"(--resume {runio.quote(run_dir)}) or choose another output directory")
        runio.atomic_write(run_dir / runio.CONFIG, runio.json_bytes(run_config))
        return _drive(evo, target, run_config, run_dir, checkpoint_every, progress, stop_after)


def resume(run_dir, *, generations: Optional[int] = None, threads: Optional[int] = None,
           evaluator: Optional[Evaluator] = None, checkpoint_every: Optional[int] = None,
           progress: Optional[str] = None, stop_after: Optional[int] = None) -> RunResult:
    """Continue the run in `run_dir` from its checkpoint; the result equals an uninterrupted run.

    `generations` (control-equivalent) may extend the run; default: its config.json.
    `checkpoint_every`: default, what the run was started with. Everything is
    checked, under the run's lock, before any file is touched.
    """
    _check_driving(CHECKPOINT_EVERY if checkpoint_every is None else checkpoint_every, progress, stop_after)
    run_dir = Path(run_dir)
    config_path = run_dir / runio.CONFIG
    if not run_dir.is_dir():
        raise RunDirError(f"{config_path}: no such file")
    with runio.RunLock(run_dir):
        saved = runio.read_json(config_path)
        try:
            t = make_treatment(saved["treatment"], saved["envs"])
            evo = Evolution(t, saved["population"], saved["seed"], SimConfig(**saved["sim"]),
                            evaluator, threads, saved["reuse"])
            budget = saved["budget_generations"] if generations is None else generations
            if checkpoint_every is None:
                checkpoint_every = positive_integer("checkpoint_every",
                                                    saved.get("checkpoint_every", CHECKPOINT_EVERY))
        except (KeyError, TypeError, ValueError) as exc:
            raise RunDirError(f"{config_path}: not a usable devcomp run configuration ({exc!r})") from None
        if saved.get("format") != RUN_FORMAT:
            raise RunDirError(f"{config_path}: format {saved.get('format')!r}, expected {RUN_FORMAT!r}")
        target = _target(t, budget)
        runio.check_memory(evo.population, t.sheets, len(t.simulations), target)
        checkpoint = run_dir / runio.CHECKPOINT
        if checkpoint.exists():
            evo = Evolution(t, evo.population, evo.seed, evo.config, evaluator, threads, evo.reuse,
                            state=_load_state(checkpoint, evo))
            if evo.completed > target:
                raise RunDirError(f"{checkpoint}: {_past_budget(t, evo.completed, budget)}")
        # else: stopped before its first checkpoint; the run is deterministic, so start again
        run_config = _run_config(evo, budget, checkpoint_every)
        runio.atomic_write(config_path, runio.json_bytes(run_config))
        return _drive(evo, target, run_config, run_dir, checkpoint_every, progress, stop_after)


def _past_budget(t: Treatment, completed: int, budget: int) -> str:
    """Why a budget is too small for a run, in control-equivalent generations as the user gives them."""
    per = len(t.simulations) // t.envs  # simulations per environment: 2 for dc and reverse-dc
    if per == 1:
        return (f"already at {completed} generations, past --generations {budget}; give at least "
                f"{completed}, or leave --generations out")
    return (f"already at {completed} of its generations ({completed * per} control-equivalent), past "
            f"--generations {budget} ({t.generations(budget)} {t.name} generations); give at least "
            f"{completed * per}, or leave --generations out")


def _drive(evo: Evolution, target: int, run_config: dict, run_dir: Optional[Path],
           checkpoint_every: int, progress: Optional[str], stop_after: Optional[int]) -> RunResult:
    stop = target if stop_after is None else min(target, stop_after)
    report = _Progress(progress, evo, target)
    saved = None  # the generation last written to run_dir in this call
    try:
        while evo.completed < stop:
            evo.step()
            report.update(evo)
            if run_dir is not None and evo.state.generation % checkpoint_every == 0:
                _save(run_dir, evo)
                saved = evo.completed
    except KeyboardInterrupt:
        # keep the last completed generation, so --resume loses nothing
        if run_dir is not None and evo.state is not None and saved != evo.completed:
            _save(run_dir, evo)
        raise
    finally:
        report.close()
    if run_dir is not None and saved != evo.completed:
        _save(run_dir, evo)
    s = evo.state
    return RunResult(treatment=evo.treatment, table=evo.table(), champion=evo.champion(),
                     genomes=s.genomes, scores=s.scores, config=run_config, run_dir=run_dir,
                     complete=evo.completed >= target)


class _Progress:
    """A tqdm bar ("bar") or a few plain log lines ("log"), or nothing (None)."""

    def __init__(self, mode: Optional[str], evo: Evolution, target: int):
        self.mode, self.target = mode, target
        self.start_time, self.start_evaluations = time.monotonic(), evo.state.evaluations if evo.state else 0
        self.start_completed = evo.completed
        self.every = max(1, target // 20)
        self.bar = None
        if mode == "bar":
            from tqdm import tqdm
            self.bar = tqdm(total=target, initial=evo.completed, unit="gen", file=sys.stderr,
                            desc=f"{evo.treatment.name} E={evo.treatment.envs}", dynamic_ncols=True)

    def update(self, evo: Evolution) -> None:
        if self.mode is None:
            return
        s = evo.state
        elapsed = max(time.monotonic() - self.start_time, 1e-9)
        rate = (s.evaluations - self.start_evaluations) / elapsed
        worst = s.rows[-1][evo.dtype.names.index("fitness_min")]
        if self.bar is not None:
            self.bar.set_postfix_str(f"evals/s {rate:,.0f}, worst env {worst:.4f}", refresh=False)
            self.bar.update(1)
        elif evo.completed % self.every == 0 or evo.completed in (1, self.target):
            left = (self.target - evo.completed) * elapsed / (evo.completed - self.start_completed)
            print(f"generation {s.generation + 1}/{self.target}  evaluations {s.evaluations}"
                  f" (simulated {s.simulations})  score {s.rows[-1][3]:.4f}  worst env {worst:.4f}"
                  f"  {rate:,.0f} evals/s  eta {left:.0f} s", flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
