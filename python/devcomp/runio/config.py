"""config.json: what a run is (its identity, which a checkpoint must match) and how it was started.

`run_identity` is what determines a run's trajectory (`run_name` names its directory from it);
`config_bytes` writes it with the budget, the versions and the plug-ins the run needs;
`read_config` parses and checks it once for everyone who reads a run (resume, replay, study)
as a `RunConfig`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import mutation as mutation_mod, registry, selection as selection_mod, tasks, treatments
from .._version import __version__
from ..sim import SimConfig
from ..treatments import Treatment
from .errors import RunDirError
from .files import CONFIG, json_bytes, read_json

RUN_FORMAT = "devcomp-run-1"
#: A run checkpoints every this many generations unless told otherwise (config.json writes it as absence).
DEFAULT_CHECKPOINT_EVERY = 10


def run_identity(
    treatment: str,
    envs: int,
    seed: int,
    population: int,
    reuse: bool,
    sim: SimConfig,
    selection: str,
    mutation: str,
    task: str = tasks.DEFAULT,
) -> dict:
    """What determines a run's trajectory; a checkpoint must match it exactly. Format
    devcomp-run-1 is frozen: the published selection and mutation and the quadruped task are
    defaults, written as absence."""
    identity = {
        "format": RUN_FORMAT,
        **({} if task == tasks.DEFAULT else {"task": task}),
        "treatment": treatment,
        "envs": int(envs),
        "seed": int(seed),
        "population": int(population),
        "reuse": bool(reuse),
        "sim": sim.to_dict(),
    }
    if selection != selection_mod.DEFAULT:
        identity["selection"] = selection
    if mutation != mutation_mod.DEFAULT:
        identity["mutation"] = mutation
    return identity


def method_names(d: dict) -> tuple[str, str]:
    """(selection, mutation) of an identity or config dict: absent means the published ones."""
    return d.get("selection", selection_mod.DEFAULT), d.get("mutation", mutation_mod.DEFAULT)


def variant_methods(treatment: str, selection: str | None = None, mutation: str | None = None) -> tuple:
    """(selection, mutation) as a run's name writes them: each checked, and None where it is the
    treatment's own, so that naming the treatment's own method names the same run."""
    spec = treatments.spec(treatment)
    if selection is not None:
        selection = selection_mod.get(selection).name
    if mutation is not None:
        mutation = mutation_mod.get(mutation).name
    return (None if selection == spec.selection else selection, None if mutation == spec.mutation else mutation)


def variant_name(treatment: str, selection: str | None = None, mutation: str | None = None) -> str:
    """`dc`, `dc+lexicase`, `dc+mut-base`: a treatment and the methods `variant_methods` keeps."""
    return treatment + (f"+{selection}" if selection else "") + (f"+mut-{mutation}" if mutation else "")


def run_name(treatment: str, envs: int, seed: int, selection: str | None = None, mutation: str | None = None) -> str:
    """A run's directory name, `dc+lexicase-E2-seed0`: what `experiment` calls a run by default and
    a study each of its runs (STUDY_DIR/runs/NAME). `selection`, `mutation`: as `variant_methods` keeps them."""
    return f"{variant_name(treatment, selection, mutation)}-E{envs}-seed{seed}"


@dataclass(frozen=True)
class RunConfig:
    """config.json, parsed and checked once for everyone who reads a run (resume, replay, study)."""

    treatment: Treatment
    seed: int
    population: int
    budget: int  # control-equivalent generations
    reuse: bool
    sim: SimConfig
    selection: str
    mutation: str
    checkpoint_every: int | None
    raw: dict

    @property
    def generations(self) -> int:
        return self.treatment.generations(self.budget)

    def identity(self) -> dict:
        return run_identity(
            self.treatment.name,
            self.treatment.envs,
            self.seed,
            self.population,
            self.reuse,
            self.sim,
            self.selection,
            self.mutation,
            self.treatment.task.name,
        )


def config_bytes(identity: dict, treatment: Treatment, budget: int, checkpoint_every: int) -> bytes:
    t = treatment
    d = {
        "format": RUN_FORMAT,
        "devcomp_version": __version__,
        "numpy_version": np.__version__,
        **({} if t.task.name == tasks.DEFAULT else {"task": t.task.name}),
        "treatment": t.name,
        "envs": t.envs,
        "environments": list(t.env_names),
        "seed": identity["seed"],
        "population": identity["population"],
        "budget_generations": budget,
        "generations": t.generations(budget),
        "evaluations_per_generation": identity["population"] * len(t.simulations),
        "reuse": identity["reuse"],
        "sheets": list(t.sheet_names),
        "simulations": [
            {
                "base": t.sheet_names[s["base"]],
                "target": t.sheet_names[s["target"]],
                "env": t.env_names[s["env"]],
                "developmental": bool(s["developmental"]),
            }
            for s in t.simulations
        ],
        "sim": identity["sim"],
    }
    # written only when they are not the defaults, so a default run's files stay as they always were
    for key in ("selection", "mutation"):
        if key in identity:
            d[key] = identity[key]
    chosen_selection, chosen_mutation = method_names(identity)
    plugins = registry.plugin_modules(
        treatment=[t.name], selection=[chosen_selection], mutation=[chosen_mutation], task=[t.task.name]
    )
    if plugins:
        d["plugins"] = plugins
    if checkpoint_every != DEFAULT_CHECKPOINT_EVERY:
        d["checkpoint_every"] = checkpoint_every
    return json_bytes(d)


def read_config(run_dir: Path) -> RunConfig:
    path = Path(run_dir) / CONFIG
    d = read_json(path)
    if d.get("format") != RUN_FORMAT:
        raise RunDirError(f"{path}: format {d.get('format')!r}, expected {RUN_FORMAT!r}")
    try:
        selection, mutation = method_names(d)
        task = d.get("task", tasks.DEFAULT)
        registry.import_modules(
            d.get("plugins", []), treatment=[d["treatment"]], selection=[selection], mutation=[mutation], task=[task]
        )
        selection_mod.get(selection)
        mutation_mod.get(mutation)
        every = d.get("checkpoint_every")
        # as written, or refused: a hand-edited 0, true or 2.7 is not read as 10, 1 or 2
        if every is not None and (isinstance(every, bool) or not isinstance(every, int) or every < 1):
            raise RunDirError(
                f"{path}: checkpoint_every must be a positive integer, got {json.dumps(every)}; "
                f"correct it, or delete it for the default ({DEFAULT_CHECKPOINT_EVERY})"
            )
        return RunConfig(
            treatment=treatments.make_treatment(d["treatment"], d["envs"], task),
            seed=d["seed"],
            population=d["population"],
            budget=d["budget_generations"],
            reuse=d["reuse"],
            sim=SimConfig(**d["sim"]),
            selection=selection,
            mutation=mutation,
            checkpoint_every=every,
            raw=d,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise RunDirError(f"{path}: not a usable devcomp run configuration ({exc!r})") from None
