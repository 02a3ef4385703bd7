"""The paper's genetic algorithm, one generation at a time (`Evolution.step`), and the rules a
run's sizes must obey.

(mu + lambda) truncation with mu = lambda = P; each child is a copy of a
uniformly chosen parent with exactly one weight mutated, w <- clip(N(w, |w|), -1, 1).
Each generation sends every simulation that must run to the evaluator in one
call; a child reuses its parent's results for every simulation its mutation
cannot have changed. One seed determines the whole run (`make_rng`). Selection
and mutation are the run's plug-ins (devcomp.selection, devcomp.mutation); the
state after each generation is a `runio.RunState`, what a checkpoint holds.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import mutation as mutation_mod, runio, selection as selection_mod
from ..runio import Champion, RunState
from ..sim import WEIGHT_SHAPE, SimConfig
from ..treatments import Treatment, static_config
from .contract import (
    call_plugin,
    checked_batch,
    checked_champion,
    checked_mutation,
    checked_shape,
    checked_survivors,
    checked_traits,
    plugin_raised,
    readonly,
)

Evaluator = Callable[..., tuple]
Threads = int | Callable[[], int] | None  # a count, every core, or asked before each batch


# ---------------------------------------------------------------- randomness


def make_rng(seed: int) -> np.random.Generator:
    """The seed contract: one generator, PCG64 over SeedSequence(seed), for the whole run.

    It draws, in this order: the initial population (`initial_genomes`); then per
    generation what the mutation operator draws for the children (the published one:
    parents, sheets, rows, columns, normals) and the selection method's own draws, or,
    for random search, a fresh population. Nothing else draws.
    """
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed))))


def initial_genomes(
    rng: np.random.Generator, count: int, sheets: int, shape: tuple[int, int] = WEIGHT_SHAPE
) -> np.ndarray:
    """(count, sheets, *shape) weights, each clip(N(0, 1), -1, 1); shape is the task's sheet (5 x 8)."""
    return np.clip(rng.standard_normal((count, sheets) + tuple(shape)), -1.0, 1.0)


def distinct_genomes(population: np.ndarray) -> int:
    """How many different genomes a population (P, S, inputs, outputs) holds: 1 when it has collapsed to copies."""
    return len(np.unique(population.reshape(len(population), -1), axis=0))


# ---------------------------------------------------------------- the rules a run's sizes obey


def positive_integer(name: str, value) -> int:
    """`value` as an int, or a ValueError naming `name` (bools are not integers here)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def target_generations(treatment: Treatment, budget) -> int:
    """The generations `treatment` runs for a control-equivalent budget of `budget` generations;
    a ValueError naming the budget and the least one allowed when that is not one generation."""
    budget = positive_integer("generations", budget)
    target = treatment.generations(budget)
    if target < 1:
        per = len(treatment.simulations) // treatment.envs
        raise ValueError(
            f"generations must be at least {per} for {treatment.name} (each of its generations "
            f"spends {per} of the control-equivalent budget), got {budget}"
        )
    return target


def check_population(population, selection: selection_mod.Selection) -> int:
    """`population` as an int, or a ValueError naming it and the least one `selection` allows
    (it must leave room for the newcomers the method adds to each generation's children)."""
    population = positive_integer("population", population)
    fresh = selection.newcomers
    if isinstance(fresh, (bool, np.bool_)) or not isinstance(fresh, (int, np.integer)) or fresh < 0:
        raise ValueError(f"selection {selection.name!r} has newcomers = {fresh!r}; it must be a non-negative integer")
    if selection.newcomers >= population:
        raise ValueError(
            f"population must be at least {selection.newcomers + 1} for {selection.name} (it adds "
            f"{selection.newcomers} newcomer(s) to each generation's children), got {population}"
        )
    return population


# ---------------------------------------------------------------- the per-generation table


def ranked_last(values: np.ndarray, faulted: np.ndarray) -> np.ndarray:
    """`values` ((P,) or (P, E)) as selection sees them under SimConfig(faults="rank-last"): those of
    a faulted genome moved below every genome's (by the column's range and 1), so that a genome with
    a faulted simulation ranks below every genome without one, in every column, and keeps its order
    among the faulted. Unchanged when no genome, or every genome, faulted."""
    if not faulted.any() or faulted.all():
        return values
    span = values.max(axis=0) - values.min(axis=0) + 1.0
    shift = np.where(faulted.reshape((-1,) + (1,) * (values.ndim - 1)), span, 0.0)
    return values - shift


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


def _champion(treatment: Treatment, genome, fitness, faults, birth) -> Champion:
    dev = treatment.developing_simulation
    return Champion(
        treatment=treatment.name,
        envs=treatment.envs,
        sheet_names=treatment.sheet_names,
        genome=genome,
        simulations=treatment.simulations,
        fitness=fitness,
        faults=faults,
        score=float(fitness.mean()),
        env_fitness=fitness[treatment.static_simulation],
        dev_fitness=np.where(dev >= 0, fitness[dev], np.nan),
        compression=treatment.compression(genome),
        generation=int(birth),
    )


# ---------------------------------------------------------------- the algorithm


class Evolution:
    """One run's algorithm: `step()` completes one generation."""

    def __init__(
        self,
        treatment: Treatment,
        population: int,
        seed: int,
        config: SimConfig | None = None,
        evaluator: Evaluator | None = None,
        threads: Threads = None,
        reuse: bool = True,
        state: RunState | None = None,
        selection: str | None = None,
        mutation: str | None = None,
    ):
        self.treatment = treatment
        checked_shape(treatment.task, treatment.envs)
        self.population = positive_integer("population", population)
        self.seed = seed
        config = SimConfig() if config is None else config
        if not isinstance(config, SimConfig):
            raise ValueError(f"config must be a devcomp.SimConfig, got {type(config).__name__}")
        self.config = treatment.configure(config)
        if not isinstance(reuse, (bool, np.bool_)):
            raise ValueError(f"reuse must be True or False, got {reuse!r}")
        self.selection = selection_mod.get(treatment.spec.selection if selection is None else selection)
        self.mutation = mutation_mod.get(treatment.spec.mutation if mutation is None else mutation)
        check_population(self.population, self.selection)
        self.evaluator = treatment.evaluate_batch if evaluator is None else evaluator
        self._task_evaluates = evaluator is None  # its exceptions are then the task's, named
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

    @property
    def current(self) -> RunState:
        """The state after the last completed generation; a RuntimeError before the first."""
        if self.state is None:
            raise RuntimeError(f"{self.treatment.name}: no generation completed yet (call step() first)")
        return self.state

    @property
    def trait_names(self) -> tuple:
        """Per-individual arrays this run carries: the lineage origin for a method that uses age,
        the mutation operator's own (none for the published methods, whose files stay as they were)."""
        own = ("origin",) if self.selection.newcomers else ()
        return own + tuple(self._initial_traits(0))

    def _fresh_traits(self, count: int, generation: int) -> dict[str, np.ndarray]:
        traits = self._initial_traits(count)
        if "origin" in self.trait_names:
            traits["origin"] = np.full(count, generation, dtype=np.int64)
        return traits

    def step(self) -> None:
        t, p = self.treatment, self.population
        n = len(t.simulations)
        previous = self.state
        generation = 0 if previous is None else previous.generation + 1
        if previous is not None and t.heredity:
            fresh = self.selection.newcomers
            m = self._mutate(previous, p - fresh)
            genomes = m.children
            fitness, faults = previous.fitness[m.parent], previous.faults[m.parent]
            # a simulation depends only on the sheets it reads: re-run those of the changed sheets
            rerun = (m.changed.astype(np.int64) @ t.uses > 0) if self.reuse else np.ones((p - fresh, n), dtype=bool)
            traits = {k: v[m.parent] for k, v in previous.traits.items()}
            traits.update(m.traits)
            if fresh:
                genomes = np.concatenate([genomes, initial_genomes(self.rng, fresh, t.sheets, t.sheet_shape)])
                fitness = np.concatenate([fitness, np.empty((fresh, n))])
                faults = np.concatenate([faults, np.empty((fresh, n), dtype=bool)])
                rerun = np.concatenate([rerun, np.ones((fresh, n), dtype=bool)])
                new = self._fresh_traits(fresh, generation)
                traits = {k: np.concatenate([v, new[k]]) for k, v in traits.items()}
        else:
            # generation 0, and every generation of random search: fresh draws
            genomes = initial_genomes(self.rng, p, t.sheets, t.sheet_shape)
            fitness, faults = np.empty((p, n)), np.empty((p, n), dtype=bool)
            rerun = np.ones((p, n), dtype=bool)
            traits = self._fresh_traits(p, generation)
        ran = self._simulate(genomes, rerun, fitness, faults)
        generation_faults = int(faults.sum())
        scores = fitness.mean(axis=1)
        birth = np.full(p, generation, dtype=np.int64)

        if previous is not None:
            # old parents first, so that on a tie the parent stays
            genomes, fitness, faults, scores, birth = (
                np.concatenate([old, new])
                for old, new in (
                    (previous.genomes, genomes),
                    (previous.fitness, fitness),
                    (previous.faults, faults),
                    (previous.scores, scores),
                    (previous.birth, birth),
                )
            )
            traits = {k: np.concatenate([previous.traits[k], v]) for k, v in traits.items()}
        keep = self._select(self._pool(fitness, faults, scores, traits, generation))
        genomes, fitness, faults, scores, birth = genomes[keep], fitness[keep], faults[keep], scores[keep], birth[keep]
        traits = {k: v[keep] for k, v in traits.items()}
        best = self._champion(self._pool(fitness, faults, scores, traits, generation))

        evaluations = (0 if previous is None else previous.evaluations) + p * n
        simulations = (0 if previous is None else previous.simulations) + ran
        champion = _champion(t, genomes[best], fitness[best], faults[best], birth[best])
        row = (
            generation,
            evaluations,
            simulations,
            champion.score,
            *champion.env_fitness.tolist(),
            champion.min_fitness,
            float(champion.env_fitness.max()),
            *champion.dev_fitness.tolist(),
            champion.compression,
            float(np.median(scores)),
            generation_faults,
        )
        table = np.array([row], dtype=self.dtype)
        champions = genomes[[best]]
        if previous is not None:
            table = np.concatenate([previous.table, table])
            champions = np.concatenate([previous.champions, champions])
        self.state = RunState(
            generation=generation,
            genomes=genomes,
            fitness=fitness,
            faults=faults,
            scores=scores,
            birth=birth,
            evaluations=evaluations,
            simulations=simulations,
            rng_state=self.rng.bit_generator.state,
            table=table,
            champions=champions,
            traits=traits,
        )

    def _pool(self, fitness, faults, scores, traits, generation) -> selection_mod.Pool:
        origin = traits.get("origin", np.zeros(len(scores), dtype=np.int64))
        env_scores = fitness @ self.treatment.env_weights
        if self.config.faults == "rank-last":
            faulted = faults.any(axis=1)
            scores, env_scores = ranked_last(scores, faulted), ranked_last(env_scores, faulted)
        return selection_mod.Pool(readonly(scores), readonly(env_scores), readonly(origin), generation)

    # the plug-ins, called and their answers checked (above)

    def _mutate(self, previous: RunState, count: int) -> mutation_mod.Mutation:
        parents = previous.genomes
        traits = {k: readonly(v) for k, v in previous.traits.items()}
        m = call_plugin(self.mutation, "mutation", "mutate", readonly(parents), traits, self.rng, count)
        own = {k: v for k, v in previous.traits.items() if k != "origin"}  # the lineage origin is the engine's
        return checked_mutation(self.mutation, m, parents, own, count, self.treatment.sheet_names)

    def _initial_traits(self, count: int) -> dict[str, np.ndarray]:
        traits = call_plugin(self.mutation, "mutation", "initial_traits", count)
        return checked_traits(self.mutation, traits, count)

    def _select(self, pool: selection_mod.Pool) -> np.ndarray:
        keep = call_plugin(self.selection, "selection", "select", pool, self.population, self.rng)
        return checked_survivors(self.selection, keep, self.population, len(pool.scores))

    def _champion(self, pool: selection_mod.Pool) -> int:
        best = call_plugin(self.selection, "selection", "champion", pool)
        return checked_champion(self.selection, best, len(pool.scores))

    def _simulate(self, genomes, rerun, fitness, faults) -> int:
        """Run the marked simulations, one evaluator call per simulator configuration (one for the
        published schedule); write results in place."""
        individual, sim = np.nonzero(rerun)
        if len(individual) == 0:
            return 0
        t = self.treatment
        spec = t.simulations
        if self.config.schedule == "linear":
            groups = [(np.ones(len(sim), dtype=bool), self.config)]
        else:  # static simulations keep the published schedule (treatments.static_config)
            developing = spec["developmental"][sim]
            groups = [(~developing, static_config(self.config)), (developing, self.config)]
        for chosen, config in groups:
            if not chosen.any():
                continue
            k, j = individual[chosen], sim[chosen]
            extra = {"timings": t.onsets(genomes, k, j)} if config.schedule == "timed" else {}
            try:
                result = self.evaluator(
                    genomes[k, spec["base"][j]],
                    genomes[k, spec["target"][j]],
                    spec["env"][j].astype(np.int32),
                    config=config,
                    threads=self.threads() if callable(self.threads) else self.threads,
                    **extra,
                )
            except (ValueError, MemoryError):  # a refusal in one line already
                raise
            except Exception as exc:  # a plug-in task's own failure, named; a caller's evaluator's is its own
                if not self._task_evaluates:
                    raise
                raise plugin_raised("task", repr(t.task.name), "evaluate_batch", exc) from exc
            got_fitness, got_faults = checked_batch(t.task, result, len(k))
            fitness[k, j] = got_fitness
            faults[k, j] = got_faults
        return len(individual)

    # what a run directory needs

    def table(self) -> np.ndarray:
        return np.zeros(0, dtype=self.dtype) if self.state is None else self.state.table

    def champion_genomes(self) -> np.ndarray:
        """(generations, S, inputs, outputs): the champion genome of every completed generation."""
        return self.current.champions

    def champion(self) -> Champion:
        """The generational champion of the last completed generation, by the run's selection."""
        s = self.current
        k = self._champion(self._pool(s.fitness, s.faults, s.scores, s.traits, s.generation))
        return _champion(self.treatment, s.genomes[k], s.fitness[k], s.faults[k], s.birth[k])

    def identity(self) -> dict:
        """What determines the run's trajectory; a checkpoint must match it exactly."""
        return runio.run_identity(
            self.treatment.name,
            self.treatment.envs,
            self.seed,
            self.population,
            self.reuse,
            self.config,
            self.selection.name,
            self.mutation.name,
            self.treatment.task.name,
        )

    def checkpoint_bytes(self) -> bytes:
        return runio.checkpoint_bytes(self.identity(), self.current)

    def restore(self, path: Path) -> None:
        """Continue from the checkpoint at `path` (checked to be this run's)."""
        state = runio.read_checkpoint(
            path, self.identity(), self.treatment, self.population, self.dtype, self.trait_names
        )
        self.rng.bit_generator.state = state.rng_state
        self.state = state
