"""checkpoint.npz and the state of a run it holds (`RunState`): everything after a completed
generation, from which the run goes on exactly as if it had never stopped."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..treatments import Treatment
from .config import method_names
from .errors import RunDirError
from .files import CHECKPOINT, npz_bytes, read_npz

CHECKPOINT_FORMAT = "devcomp-checkpoint-1"
TRAIT_PREFIX = "trait_"  # per-individual arrays a selection method or mutation operator carries

_CHECKPOINT_ARRAYS = (
    "format",
    "identity",
    "generation",
    "genomes",
    "fitness",
    "faults",
    "scores",
    "birth",
    "evaluations",
    "simulations",
    "rng_state",
    "table",
    "champions",
)


@dataclass(frozen=True, eq=False)
class RunState:
    """Everything after a completed generation: what the engine carries to the next and what a
    checkpoint holds. Replaced whole, never edited, so an interrupt between two statements
    cannot leave a half-updated run."""

    generation: int  # the last completed generation
    genomes: np.ndarray  # (P, S, inputs, outputs), in the order selection left them
    fitness: np.ndarray  # (P, n) per-simulation results
    faults: np.ndarray  # (P, n)
    scores: np.ndarray  # (P,)
    birth: np.ndarray  # (P,) generation each individual was born in
    evaluations: int
    simulations: int
    rng_state: Mapping[str, Any]  # the PCG64 bit generator's state
    table: np.ndarray  # (generation + 1,) rows of the per-generation table
    champions: np.ndarray  # (generation + 1, S, inputs, outputs): each generation's champion genome
    traits: dict[str, np.ndarray] = field(default_factory=dict)  # per individual, named by the methods


def checkpoint_bytes(identity: dict, state: RunState) -> bytes:
    s = state
    return npz_bytes(
        {
            "format": np.array(CHECKPOINT_FORMAT),
            "identity": np.array(json.dumps(identity, sort_keys=True)),
            "generation": np.int64(s.generation),
            "genomes": s.genomes,
            "fitness": s.fitness,
            "faults": s.faults,
            "scores": s.scores,
            "birth": s.birth,
            "evaluations": np.int64(s.evaluations),
            "simulations": np.int64(s.simulations),
            "rng_state": np.array(json.dumps(s.rng_state, sort_keys=True)),
            "table": s.table,
            "champions": s.champions,
            **{TRAIT_PREFIX + k: v for k, v in sorted(s.traits.items())},
        }
    )


def read_checkpoint(
    path: Path, identity: dict, treatment: Treatment, population: int, table_dtype: np.dtype, trait_names: Iterable[str]
) -> RunState:
    """The checkpoint's contents, after checking it belongs to the run of `identity` and is whole."""
    a = read_npz(path, _CHECKPOINT_ARRAYS)

    def bad(problem: str) -> RunDirError:
        return RunDirError(f"{path}: {problem}")

    if a["format"].shape != () or str(a["format"]) != CHECKPOINT_FORMAT:
        raise bad(f"not a {CHECKPOINT_FORMAT} file")
    try:
        theirs = json.loads(str(a["identity"]))
        rng_state = json.loads(str(a["rng_state"]))
    except json.JSONDecodeError as exc:
        raise bad(f"corrupt ({exc})") from None
    if theirs != identity:
        # the published methods are absent from an identity: name them in the message
        theirs_named = dict(zip(("selection", "mutation"), method_names(theirs)), **theirs)
        ours_named = dict(zip(("selection", "mutation"), method_names(identity)), **identity)
        keys = sorted(set(theirs_named) | set(ours_named), key=str)
        diff = "; ".join(
            f"{k}: {theirs_named.get(k)!r} in the checkpoint, {ours_named.get(k)!r} in this run"
            for k in keys
            if theirs_named.get(k) != ours_named.get(k)
        )
        raise bad(f"made by a different run ({diff})")

    t, p = treatment, population
    n = len(t.simulations)
    expected = {
        "genomes": ((p,) + t.genome_shape, "f8"),
        "fitness": ((p, n), "f8"),
        "faults": ((p, n), "?"),
        "scores": ((p,), "f8"),
        "birth": ((p,), "i8"),
    }
    for name, (shape, kind) in expected.items():
        if a[name].shape != shape or a[name].dtype != np.dtype(kind):
            raise bad(f"{name} has shape {a[name].shape} and dtype {a[name].dtype}, expected {shape} {np.dtype(kind)}")
    for name in trait_names:
        if TRAIT_PREFIX + name not in a:
            raise bad(f"no trait {name}, which this run's methods carry")
        if a[TRAIT_PREFIX + name].shape[:1] != (p,):
            raise bad(f"trait {name} has shape {a[TRAIT_PREFIX + name].shape}, expected one value per individual")
    generation = int(a["generation"])
    table = a["table"]
    if generation < 0 or table.dtype != table_dtype or table.shape != (generation + 1,):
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
    return RunState(
        generation=generation,
        genomes=a["genomes"],
        fitness=a["fitness"],
        faults=a["faults"],
        scores=a["scores"],
        birth=a["birth"],
        evaluations=int(a["evaluations"]),
        simulations=int(a["simulations"]),
        rng_state=rng_state,
        table=table,
        champions=a["champions"],
        traits={name: a[TRAIT_PREFIX + name] for name in trait_names},
    )


def read_population(run_dir) -> np.ndarray:
    """(P, S, inputs, outputs): the genomes of the last checkpointed generation (for a finished run, the last)."""
    return read_npz(Path(run_dir) / CHECKPOINT, ("genomes",))["genomes"]
