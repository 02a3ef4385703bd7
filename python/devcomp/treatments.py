"""Treatments: one registered object says everything about a treatment.

A genome is S sheets of weights, each of the task's controller shape (5x8 for the published
quadruped; devcomp.tasks). A treatment's *layout* says, for E
environments, the sheet names and the simulations one individual runs:
(base sheet, target sheet, environment, developmental). The individual's score
is the plain mean over all of them; the static (non-developmental) ones are the
fitness the paper reports. The registered `TreatmentSpec` adds how reports
show it (label, colour, order), whether it has heredity, and its default
selection method and mutation operator. Everything else is derived: the budget
rule (generations a control-equivalent budget buys) from the simulations per
environment, the expected share of simulations actually run from which sheets
each simulation reads.

    register(TreatmentSpec("mine", layout=my_layout, label="mine", colour="#2a9d8f"))

See docs/extending.md, docs/evolution.md and shared/spec/evolution.md sections 1-3.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field, replace
from functools import cache, cached_property
from typing import Any

import numpy as np

from . import mutation as mutation_mod, selection as selection_mod, tasks as tasks_mod
from .registry import Registry
from .sim import SimConfig
from .tasks import Task

#: numpy dtype of one row of a treatment's simulation table.
SIMULATION_DTYPE = np.dtype([("base", np.int64), ("target", np.int64), ("env", np.int64), ("developmental", np.bool_)])

#: layout(env_names) -> (sheet names, rows of (base, target, env, developmental[, timing sheet]))
Layout = Callable[[tuple[str, ...]], tuple[Sequence[str], Sequence[tuple]]]


@dataclass(frozen=True)
class TreatmentSpec:
    """What a treatment is. Register it once (`register`); every module reads it from there."""

    name: str
    layout: Layout
    label: str
    colour: str  # matplotlib colour of its curves, boxes and table rows
    order: int = 100  # reports list treatments by (order, name)
    heredity: bool = True  # False: each generation's children are fresh draws (random search)
    selection: str = "truncation"  # default selection method (devcomp.selection)
    mutation: str = "published"  # default mutation operator (devcomp.mutation)
    sim: dict[str, Any] = field(default_factory=dict)  # SimConfig fields it fixes (a schedule): Treatment.check_config
    description: str = ""

    @property
    def module(self) -> str:
        """Where it is defined: a study's workers import this module to know the treatment."""
        return self.layout.__module__


_REGISTRY = Registry("treatment", TreatmentSpec, defined_by=lambda s: s.layout, order=lambda s: (s.order, s.name))


def register(spec: TreatmentSpec) -> TreatmentSpec:
    """Add a treatment. The same name again is an error unless it is the same definition (its
    layout's module and qualified name: a module imported again). Its default selection method
    and mutation operator must be registered."""
    if isinstance(spec, TreatmentSpec):
        selection_mod.get(spec.selection)
        mutation_mod.get(spec.mutation)
    _REGISTRY.register(spec)
    _build.cache_clear()
    return spec


def unregister(name: str) -> None:
    """Remove a treatment (for tests that register a toy one)."""
    _REGISTRY.unregister(name)
    _build.cache_clear()


def names() -> tuple[str, ...]:
    """Registered treatment names in report order."""
    return _REGISTRY.names()


def spec(name: str) -> TreatmentSpec:
    return _REGISTRY.get(name)


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Treatment:
    """One treatment at one number of environments E of one task.

    Made by `make_treatment`, which derives every field from the registered `TreatmentSpec` and
    checks the layout; the other properties (`uses`, `env_weights`, `generations`, ...) are
    derived from these fields.

    Parameters
    ----------
    name : str
        The registered treatment's name.
    envs : int
        E, the number of environments (the task's first E).
    sheet_names : tuple of str
        The genome's S sheets, by name (DC at E = 2: "W0", "W_front", "W_back").
    simulations : numpy.ndarray
        One row of `SIMULATION_DTYPE` per simulation of one individual: (base sheet, target
        sheet, environment, developmental).
    spec : TreatmentSpec
        The registered definition: label, colour, heredity, default methods, fixed simulator fields.
    timing_sheet : numpy.ndarray
        (n_simulations,) int64: the sheet of per-synapse onsets each simulation reads, -1 for none.
    task : Task
        The body whose simulations these are (the published quadruped unless given).
    """

    name: str
    envs: int
    sheet_names: tuple[str, ...]
    simulations: np.ndarray  # SIMULATION_DTYPE, one row per simulation of one individual
    spec: TreatmentSpec
    timing_sheet: np.ndarray  # (n_simulations,) the sheet of per-synapse onsets each reads, -1 none
    task: Task = tasks_mod.get(tasks_mod.DEFAULT)

    @property
    def heredity(self) -> bool:
        return self.spec.heredity

    @property
    def label(self) -> str:
        return self.spec.label

    @property
    def sheets(self) -> int:
        return len(self.sheet_names)

    @property
    def genome_shape(self) -> tuple:
        return (self.sheets,) + self.sheet_shape

    @property
    def sheet_shape(self) -> tuple[int, int]:
        """One sheet's shape: the task's controller, (inputs, outputs) at this E."""
        return self.task.shape(self.envs)

    def evaluate_batch(self, bases, targets, envs, config: SimConfig, threads=None, **extra):
        """The task's simulations at this E (devcomp.sim.evaluate_batch for the quadruped)."""
        return self.task.evaluate_batch(self.envs, bases, targets, envs, config, threads, extra.get("timings"))

    @property
    def developmental(self) -> bool:
        return bool(self.simulations["developmental"].any())

    @property
    def env_names(self) -> tuple[str, ...]:
        return self.task.env_names[: self.envs]

    @cached_property
    def static_simulation(self) -> np.ndarray:
        """(E,) index of the non-developmental simulation of each environment."""
        return self._per_env(False)

    @cached_property
    def developing_simulation(self) -> np.ndarray:
        """(E,) index of the developing simulation of each environment, -1 if none."""
        return self._per_env(True)

    def _per_env(self, developmental: bool) -> np.ndarray:
        index = np.full(self.envs, -1, dtype=np.int64)
        for j, sim in enumerate(self.simulations):
            if bool(sim["developmental"]) == developmental:
                index[sim["env"]] = j
        return _readonly(index)

    @cached_property
    def uses(self) -> np.ndarray:
        """(S, n_simulations) bool: does simulation j read sheet s? A mutation of s re-runs those."""
        uses = np.zeros((self.sheets, len(self.simulations)), dtype=bool)
        for j, sim in enumerate(self.simulations):
            uses[sim["base"], j] = uses[sim["target"], j] = True
            if self.timing_sheet[j] >= 0:
                uses[self.timing_sheet[j], j] = True
        return _readonly(uses)

    @property
    def timed(self) -> bool:
        return bool(np.any(self.timing_sheet >= 0))

    def configure(self, config: SimConfig) -> SimConfig:
        """The run's simulator: `config` with the fields this treatment fixes (its schedule). It
        refuses nothing, so that every run already made loads as it ran; `check_config` is the check."""
        fixed = self.spec.sim
        return SimConfig(**{**config.to_dict(), **fixed}) if fixed else config

    def check_config(self, config: SimConfig, named: Collection[str] = ()) -> None:
        """Refuse a simulator this treatment cannot run as asked, when a run or study is made (never
        when one is read): a schedule field it fixes asked with another value, or a schedule that
        reads what it does not have (`timed` reads an onset sheet, which only a treatment with
        timing sheets has). A field counts as asked when it is not the default, or is in `named`
        (the fields a command line gave: `--schedule linear` to dc-timed is refused too). A
        schedule merely without effect is allowed: control has no developing simulation."""
        self.task.check_config(config, named)
        if self.spec.sim:
            own, default = SimConfig(**self.spec.sim), SimConfig()
            for name in self.spec.sim:
                given = getattr(config, name)
                if (name in named or given != getattr(default, name)) and given != getattr(own, name):
                    raise ValueError(
                        f"treatment {self.name} fixes SimConfig.{name} = {getattr(own, name)!r}, got {given!r}; "
                        "leave it out, or choose a treatment that takes it"
                    )
        runs = self.configure(config)
        lacking = self.simulations["developmental"] & (self.timing_sheet < 0)
        if runs.schedule == "timed" and lacking.any():
            timed = [n for n in names() if spec(n).sim.get("schedule") == "timed"]
            raise ValueError(
                f"treatment {self.name} has no timing sheet, so schedule 'timed' (per-synapse onsets "
                "read from one) cannot apply to it" + (f"; {', '.join(timed)} evolves its onsets" if timed else "")
            )

    def onsets(self, genomes: np.ndarray, individual, simulation) -> np.ndarray:
        """(n, inputs, outputs) per-synapse onsets in [0, 1] of genomes[individual] in simulation(s) `simulation`:
        an onset gene g in [-1, 1] (initialised and mutated like a weight) is the onset (g + 1) / 2."""
        return (genomes[individual, self.timing_sheet[simulation]] + 1.0) / 2.0

    def evaluate_arguments(self, genome: np.ndarray, j: int, config: SimConfig) -> dict:
        """What `devcomp.evaluate` takes to re-run simulation j of `genome` exactly as the run did."""
        sim = self.simulations[j]
        developing = bool(sim["developmental"])
        args = {
            "base": genome[sim["base"]],
            "target": genome[sim["target"]],
            "env": int(sim["env"]),
            "config": config if developing else static_config(config),
        }
        if developing and self.timing_sheet[j] >= 0:
            args["timing"] = self.onsets(genome[None], 0, j)
        return args

    @cached_property
    def env_weights(self) -> np.ndarray:
        """(n_simulations, E): averaging matrix from per-simulation fitness to per-environment score."""
        w = np.zeros((len(self.simulations), self.envs))
        w[np.arange(len(self.simulations)), self.simulations["env"]] = 1.0
        return _readonly(w / w.sum(axis=0))

    def generations(self, budget: int) -> int:
        """Generations that spend the control-equivalent budget of `budget` generations.

        Control runs E simulations per individual, DC and reverse DC 2E: a treatment
        with k simulations per environment gets budget // k generations (rounded
        down) for the same number of nominal simulations.
        """
        return budget // (len(self.simulations) // self.envs)

    def expected_share(self, sheet_probabilities: np.ndarray) -> float:
        """Share of nominal simulations a run simulates after generation 0 (before clones), when a
        child's one mutation lands on sheet s with the given probability: without heredity all."""
        if not self.heredity:
            return 1.0
        reads = self.uses.sum(axis=1) / len(self.simulations)
        return float(np.dot(sheet_probabilities, reads))

    def compression(self, genome: np.ndarray):
        """Mean Euclidean distance between the two ends of each developing simulation.

        DC: between W0 and each We; reverse DC: between each Be and T. NaN without development.
        A float for one genome (S, inputs, outputs); an array for a stack of them (..., S, inputs, outputs).
        Every weight counts, also one whose input is always 0 in an environment (a MuJoCo task's idle
        direction cue, docs/tasks.md), as every weight of the quadruped does.
        """
        developing = self.simulations[self.simulations["developmental"]]
        genome = np.asarray(genome)
        if len(developing) == 0:
            value = np.full(genome.shape[:-3], np.nan)
        else:
            diff = genome[..., developing["base"], :, :] - genome[..., developing["target"], :, :]
            value = np.mean(np.sqrt(np.sum(diff * diff, axis=(-2, -1))), axis=-1)
        return float(value) if value.ndim == 0 else value


def static_config(config: SimConfig) -> SimConfig:
    """The simulator of a treatment's static simulations: the published linear schedule (a*w + b*w),
    so the fitness every treatment reports is computed the same way whatever its developing ones use."""
    return (
        config
        if config.schedule == "linear"
        else replace(config, schedule="linear", onset=None, steepness=None, exponent=None)
    )


def check_envs(envs, task: str = tasks_mod.DEFAULT) -> int:
    most = tasks_mod.get(task).max_envs
    if isinstance(envs, (bool, np.bool_)) or not isinstance(envs, (int, np.integer)) or not 1 <= envs <= most:
        on = "" if task == tasks_mod.DEFAULT else f" on task {task}"
        raise ValueError(f"envs must be an integer from 1 to {most}{on}, got {envs!r}")
    return int(envs)


def make_treatment(name: str, envs: int, task: str = tasks_mod.DEFAULT) -> Treatment:
    """The registered treatment `name` over environments 0..envs-1 of `task`.

    Parameters
    ----------
    name : str
        A registered treatment (`names()`).
    envs : int
        E, from 1 to the task's number of environments.
    task : str
        A registered task (devcomp.tasks): the quadruped unless given.

    Returns
    -------
    Treatment
        The treatment, made once per (name, envs, task) and shared.

    Raises
    ------
    ValueError
        If `name` or `task` is not registered, `envs` is out of range, or the treatment's layout
        is malformed at this E; the message names the value and what is allowed.
    """
    return _build(spec(name).name, check_envs(envs, task), tasks_mod.get(task).name)


@cache
def _build(name: str, envs: int, task_name: str) -> Treatment:
    s = spec(name)
    task = tasks_mod.get(task_name)
    env_names = task.env_names[:envs]
    sheet_names, rows = s.layout(env_names)
    sheet_names = tuple(sheet_names)
    rows = [tuple(r) for r in rows]
    simulations = np.array([r[:4] for r in rows], dtype=SIMULATION_DTYPE)
    timing = np.array([r[4] if len(r) > 4 else -1 for r in rows], dtype=np.int64)
    _check_layout(name, envs, sheet_names, simulations)
    timed = SimConfig(**s.sim).schedule == "timed" if s.sim else False
    developing = simulations["developmental"]
    has_timing = timing[developing] >= 0
    if (
        timed != bool(has_timing.any())
        or not (has_timing.all() or not has_timing.any())
        or np.any(timing[~developing] >= 0)
        or np.any(timing >= len(sheet_names))
    ):
        raise ValueError(
            f"treatment {name!r} at E={envs}: a treatment with schedule 'timed' gives every "
            "developing simulation a timing sheet, and only then"
        )
    return Treatment(
        name=name,
        envs=envs,
        sheet_names=sheet_names,
        simulations=_readonly(simulations),
        spec=s,
        timing_sheet=_readonly(timing),
        task=task,
    )


def _check_layout(name: str, envs: int, sheet_names: tuple, simulations: np.ndarray) -> None:
    """A layout must give every environment one static simulation and the same number of simulations."""

    def bad(problem: str):
        return ValueError(f"treatment {name!r} at E={envs}: {problem}")

    if not sheet_names or len(set(sheet_names)) != len(sheet_names):
        raise bad(f"sheet names must be distinct and non-empty, got {sheet_names}")
    if len(simulations) == 0:
        raise bad("no simulations")
    for column in ("base", "target"):
        if simulations[column].min() < 0 or simulations[column].max() >= len(sheet_names):
            raise bad(f"a simulation's {column} is not one of its {len(sheet_names)} sheets")
    per_env = np.bincount(simulations["env"], minlength=envs) if simulations["env"].min() >= 0 else None
    if per_env is None or len(per_env) != envs or len(set(per_env.tolist())) != 1:
        raise bad("every environment 0..E-1 needs the same number of simulations")
    static = simulations[~simulations["developmental"]]
    if sorted(static["env"].tolist()) != list(range(envs)) or np.any(static["base"] != static["target"]):
        raise bad("every environment needs exactly one static simulation (base == target)")
    if np.any(simulations["developmental"] & (simulations["base"] == simulations["target"])):
        raise bad("a developing simulation must read two different sheets")


# ---------------------------------------------------------------- the paper's four


def _single(env_names):
    return ("W",), [(0, 0, e, False) for e in range(len(env_names))]


def _dc(env_names):
    # sheet 0 = base W0, sheet 1+e = target We
    return (
        ("W0",) + tuple(f"W_{n}" for n in env_names),
        [row for e in range(len(env_names)) for row in ((0, 1 + e, e, True), (0, 0, e, False))],
    )


def _reverse_dc(env_names):
    # sheets 0..E-1 = bases Be, sheet E = the shared target T (the final network)
    E = len(env_names)
    return (
        tuple(f"B_{n}" for n in env_names) + ("T",),
        [row for e in range(E) for row in ((e, E, e, True), (E, E, e, False))],
    )


register(
    TreatmentSpec(
        "dc",
        _dc,
        "DC",
        "#1b6ac9",
        order=10,
        description="developmental compression: base W0 develops toward a target We per environment",
    )
)
register(
    TreatmentSpec(
        "reverse-dc",
        _reverse_dc,
        "reverse DC",
        "#8a3ab9",
        order=20,
        description="one base per environment develops toward one shared target T",
    )
)
register(
    TreatmentSpec(
        "control",
        _single,
        "control",
        "#d9541e",
        order=30,
        description="one weight matrix, one static simulation per environment",
    )
)
register(
    TreatmentSpec(
        "random",
        _single,
        "random",
        "#6f6f6f",
        order=40,
        heredity=False,
        description="control without heredity: every generation's children are fresh draws",
    )
)
register(
    TreatmentSpec(
        "dc-base-mutation",
        _dc,
        "DC, base-only mutation",
        "#4fa3e0",
        order=15,
        mutation="base-only",
        description="DC as the published code at its last commit ran it: mutation changes "
        "only W0, the targets keep their random initial values",
    )
)


def _dc_timed(env_names):
    # sheets: W0, a target We and an onset sheet O_e per environment (docs/evolution.md)
    E = len(env_names)
    sheets = ("W0",) + tuple(f"W_{n}" for n in env_names) + tuple(f"O_{n}" for n in env_names)
    return sheets, [row for e in range(E) for row in ((0, 1 + e, e, True, 1 + E + e), (0, 0, e, False))]


# Developmental programs beyond the straight line (the paper's Discussion; docs/results/schedules.md)
register(
    TreatmentSpec(
        "dc-step",
        _dc,
        "DC, step at 1/2",
        "#0b3d91",
        order=11,
        sim={"schedule": "step", "onset": 0.5},
        description="DC whose weights switch from W0 to We halfway through",
    )
)
register(
    TreatmentSpec(
        "dc-sigmoid",
        _dc,
        "DC, sigmoid",
        "#2f8fd8",
        order=12,
        sim={"schedule": "sigmoid", "onset": 0.5, "steepness": 10.0},
        description="DC along a logistic ramp centred halfway, steepness 10",
    )
)
register(
    TreatmentSpec(
        "dc-power",
        _dc,
        "DC, late (power 2)",
        "#5b5bd6",
        order=13,
        sim={"schedule": "power", "exponent": 2.0},
        description="DC along w0 + (we - w0) (t / (T-1))^2: late development",
    )
)
register(
    TreatmentSpec(
        "dc-timed",
        _dc_timed,
        "DC, evolved per-synapse timing",
        "#00a6a6",
        order=14,
        sim={"schedule": "timed"},
        description="DC where each synapse steps from W0 to We at its own evolved onset",
    )
)

#: The paper's four treatments (every registered one: `names()`).
TREATMENTS = ("control", "dc", "random", "reverse-dc")
