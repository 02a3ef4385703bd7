"""Mutation operators: how a child differs from its parent.

Every operator makes `count` children, each a copy of a uniformly chosen parent
with its changes, and says which sheets of each child changed (the engine
re-runs only the simulations that read them, so it refuses a change left
unreported). An operator may carry per-individual *traits* that children
inherit (the adaptive operator's step size).

- `published`: one weight, a sheet uniformly among S, `w <- clip(N(w, |w|), -1, 1)`. A weight at
  exactly 0 has sigma 0 and can never move again.
- `base-only`: the same on sheet 0 only (W0 for DC): what the paper's code at its last commit did.
- `adaptive`: one weight, `w <- clip(w + sigma' N(0, 1), -1, 1)`, where each individual carries a
  step size sigma, self-adapted as in evolution strategies (Schwefel 1981; Beyer and Schwefel 2002):
  `sigma' = sigma * exp(tau N(0, 1))`, tau = 1 / sqrt(weights in the genome), kept within
  [0.01, 1], starting at 0.5. Its step does not scale with |w|, so a weight at 0 moves like any other.

See docs/extending.md for how to add one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .registry import Registry


class Mutation(NamedTuple):
    """What `mutate` returns. The engine checks it every generation (evolution.contract.checked_mutation):
    children of the parents' dtype and shape, each weight finite and in [-1, 1], parent indices of the
    parents, every sheet that differs from the parent's reported in `changed`, and traits the run
    carries, one per child."""

    children: np.ndarray  # (n, S, inputs, outputs): 5 x 8 for the quadruped
    parent: np.ndarray  # (n,) index of each child's parent
    sheet: np.ndarray  # (n,) where the one mutation landed (for one-weight operators)
    row: np.ndarray
    col: np.ndarray
    changed: np.ndarray  # (n, S) bool: which sheets differ from the parent's (none: a clone)
    traits: dict[str, np.ndarray]  # the operator's per-individual traits of the children


class StepError(ValueError):
    """An operator's `_step` returned values a genome cannot hold (a one-line message naming it)."""


@dataclass(frozen=True)
class Operator:
    """Base: the published operator, on the sheets `sheet_probabilities` allows."""

    name: str
    description: str = ""

    def initial_traits(self, count: int) -> dict[str, np.ndarray]:
        """Traits of `count` fresh individuals (drawn from the initial distribution)."""
        return {}

    def sheet_probabilities(self, sheets: int) -> np.ndarray:
        """Chance that a child's mutation lands on each sheet (for the cost model)."""
        return np.full(sheets, 1.0 / sheets)

    def _sheets(self, rng: np.random.Generator, sheets: int, count: int) -> np.ndarray:
        return rng.integers(sheets, size=count)

    def _checked_step(self, new, count: int) -> np.ndarray:
        """`_step`'s new weights, checked before they are written into the genome: `count` real
        numbers (writing would cast complex values and parse strings). Their range is checked
        with the children (devcomp.evolution.contract)."""
        kind = new.dtype.kind if isinstance(new, np.ndarray) else None
        if kind not in ("f", "i", "u") or new.shape != (count,):
            what = f"an array of dtype {new.dtype} and shape {new.shape}" if kind else f"a {type(new).__name__}"
            raise StepError(
                f"mutation {self.name!r} stepped its weights to {what}; _step must return {count} "
                f"real numbers (float64), one per child"
            )
        return new

    def _step(self, old: np.ndarray, traits, parent, rng, weights: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """New values of the chosen weights and the children's traits (`weights`: genome size)."""
        return np.clip(rng.normal(old, np.abs(old)), -1.0, 1.0), {}

    def mutate(
        self,
        parents: np.ndarray,
        traits: dict[str, np.ndarray],
        rng: np.random.Generator,
        count: int,
        parent: np.ndarray | None = None,
    ) -> Mutation:
        """`parent`, if given, says whose child each is (a neutral lineage: devcomp.analysis);
        otherwise each child's parent is drawn uniformly."""
        n_parents, sheets = parents.shape[:2]
        # the draws, in this order, are part of the seed contract (docs/evolution.md)
        parent = rng.integers(n_parents, size=count) if parent is None else np.asarray(parent)
        sheet = self._sheets(rng, sheets, count)
        rows, cols = parents.shape[-2:]  # the task's controller shape (5 x 8 for the quadruped)
        row = rng.integers(rows, size=count)
        col = rng.integers(cols, size=count)
        children = parents[parent]
        child = np.arange(count)
        old = children[child, sheet, row, col]
        new, child_traits = self._step(old, traits, parent, rng, parents[0].size)
        children[child, sheet, row, col] = self._checked_step(new, count)
        changed = np.zeros((count, sheets), dtype=bool)
        changed[child, sheet] = new != old
        return Mutation(children, parent, sheet, row, col, changed, child_traits)


@dataclass(frozen=True)
class BaseOnly(Operator):
    def sheet_probabilities(self, sheets: int) -> np.ndarray:
        p = np.zeros(sheets)
        p[0] = 1.0
        return p

    def _sheets(self, rng, sheets, count):
        return np.zeros(count, dtype=np.int64)


@dataclass(frozen=True)
class SelfAdaptive(Operator):
    initial_sigma: float = 0.5
    sigma_bounds: tuple[float, float] = (0.01, 1.0)

    def initial_traits(self, count: int) -> dict[str, np.ndarray]:
        return {"sigma": np.full(count, self.initial_sigma)}

    def _step(self, old, traits, parent, rng, weights):
        tau = 1.0 / np.sqrt(weights)
        sigma = np.clip(traits["sigma"][parent] * np.exp(tau * rng.standard_normal(len(old))), *self.sigma_bounds)
        return np.clip(old + sigma * rng.standard_normal(len(old)), -1.0, 1.0), {"sigma": sigma}


_REGISTRY = Registry("mutation", Operator, noun="mutation operator")
register, unregister, get, names = _REGISTRY.register, _REGISTRY.unregister, _REGISTRY.get, _REGISTRY.names

DEFAULT = "published"
register(Operator("published", "one weight, clip(N(w, |w|), -1, 1), on a uniformly chosen sheet"))
register(BaseOnly("base-only", "the published step on sheet 0 only (the paper's code at its last commit)"))
register(SelfAdaptive("adaptive", "one weight, a self-adaptive step size carried in the genome"))
