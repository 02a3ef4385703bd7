"""Selection methods and mutation operators that break the engine's contract, one way each, for
tests/py/test_plugin_checks.py (in process, and by `--plugin misbehaving_plugins` on the command
lines). Each is the published method with one thing wrong; importing this module registers them all
(`unregister_all` takes them out again).

`SELECTIONS` and `MUTATIONS` give, for each name, what the engine's one-line error must say.
"""

from dataclasses import dataclass

import numpy as np

from devcomp import mutation, selection


@dataclass(frozen=True)
class Wrong(selection.Selection):
    """Truncation, its survivors then spoilt by `spoil` (the pool's size and the right answer)."""

    def spoil(self, pool_size: int, right: np.ndarray):
        return right

    def select(self, pool, mu, rng):
        return self.spoil(len(pool.scores), super().select(pool, mu, rng))


@dataclass(frozen=True)
class TooFew(Wrong):
    def spoil(self, pool_size, right):
        return right[:-1]


@dataclass(frozen=True)
class Clones(Wrong):
    def spoil(self, pool_size, right):
        return np.full_like(right, right[0])


@dataclass(frozen=True)
class Negative(Wrong):
    def spoil(self, pool_size, right):
        return np.concatenate([right[:-1], [-1]])


@dataclass(frozen=True)
class PastThePool(Wrong):
    def spoil(self, pool_size, right):
        return np.concatenate([right[:-1], [pool_size]])


@dataclass(frozen=True)
class Floats(Wrong):
    def spoil(self, pool_size, right):
        return right.astype(np.float64)


@dataclass(frozen=True)
class NotANumber(Wrong):
    def spoil(self, pool_size, right):
        return np.concatenate([right[:-1], [np.nan]])


@dataclass(frozen=True)
class Mask(Wrong):
    """A boolean mask of the survivors instead of their indices."""

    def spoil(self, pool_size, right):
        mask = np.zeros(pool_size, dtype=bool)
        mask[right] = True
        return mask


@dataclass(frozen=True)
class Raises(Wrong):
    def spoil(self, pool_size, right):
        return right[: pool_size // (len(right) - len(right))]


@dataclass(frozen=True)
class SortsInPlace(Wrong):
    """Sorts the pool's scores where they lie: the engine's own state."""

    def select(self, pool, mu, rng):
        pool.scores.sort()
        return super().select(pool, mu, rng)


@dataclass(frozen=True)
class ChampionPastThePool(selection.Selection):
    def champion(self, pool):
        return len(pool.scores)


@dataclass(frozen=True)
class ChampionFloat(selection.Selection):
    def champion(self, pool):
        return float(super().champion(pool))


@dataclass(frozen=True)
class NegativeNewcomers(selection.Selection):
    newcomers: int = -1


#: name: what the error says (a regular expression), P = 4
SELECTIONS = {
    "bad-few": (
        TooFew,
        r"selection 'bad-few' returned 3 indices for a population of 4; "
        r"it must return 4 distinct integer indices of the pool \(0-3\)$",
    ),
    "bad-clones": (Clones, r"selection 'bad-clones' returned index \d more than once; it must return 4 distinct"),
    "bad-negative": (Negative, r"selection 'bad-negative' returned index -1, outside the pool; it must return"),
    "bad-past-pool": (PastThePool, r"selection 'bad-past-pool' returned index 4, outside the pool; .*\(0-3\)$"),
    "bad-floats": (Floats, r"selection 'bad-floats' returned \[.*\] \(float64\), not integer indices; it must"),
    "bad-nan": (NotANumber, r"selection 'bad-nan' returned \[.*nan\] \(float64\), not integer indices"),
    "bad-mask": (Mask, r"selection 'bad-mask' returned \[.*\] \(bool\), not integer indices"),
    "bad-raises": (Raises, r"selection 'bad-raises' raised ZeroDivisionError in select\(\): "),
    "bad-sorts-in-place": (
        SortsInPlace,
        r"selection 'bad-sorts-in-place' raised ValueError in select\(\): .*read-only",
    ),
    "bad-champion": (
        ChampionPastThePool,
        r"selection 'bad-champion' named 4 as the champion; it must name one integer index of the population "
        r"\(0-3\)$",
    ),
    "bad-champion-float": (ChampionFloat, r"selection 'bad-champion-float' named \d\.0 as the champion"),
    "bad-newcomers": (NegativeNewcomers, r"selection 'bad-newcomers' has newcomers = -1; it must be a non-neg"),
}


@dataclass(frozen=True)
class Spoilt(mutation.Operator):
    """The published operator, its answer then spoilt by `spoil`."""

    def spoil(self, m: mutation.Mutation, parents):
        return m

    def mutate(self, parents, traits, rng, count, parent=None):
        return self.spoil(super().mutate(parents, traits, rng, count, parent), parents)


@dataclass(frozen=True)
class Complex(Spoilt):
    def spoil(self, m, parents):
        return m._replace(children=m.children + 0j)


@dataclass(frozen=True)
class Text(Spoilt):
    def spoil(self, m, parents):
        return m._replace(children=m.children.astype(str))


@dataclass(frozen=True)
class OneChildShort(Spoilt):
    def spoil(self, m, parents):
        return m._replace(children=m.children[:-1])


@dataclass(frozen=True)
class PastOne(Spoilt):
    def spoil(self, m, parents):
        m.children[0, 0, 0, 0] = 1.5
        return m


@dataclass(frozen=True)
class BelowMinusOne(Spoilt):
    def spoil(self, m, parents):
        m.children[1, 2, 0, 0] = -1.5
        return m


@dataclass(frozen=True)
class MinusInfinity(Spoilt):
    def spoil(self, m, parents):
        m.children[2, 1, 3, 5] = -np.inf
        return m


@dataclass(frozen=True)
class NotANumberWeight(Spoilt):
    def spoil(self, m, parents):
        m.children[-1, -1, -1, -1] = np.nan
        return m


@dataclass(frozen=True)
class UnderReports(Spoilt):
    """Says no sheet changed: the children would keep their parents' fitness."""

    def spoil(self, m, parents):
        return m._replace(changed=np.zeros_like(m.changed))


@dataclass(frozen=True)
class OverReports(Spoilt):
    """Says every sheet changed: allowed, it only re-runs simulations whose results are known."""

    def spoil(self, m, parents):
        return m._replace(changed=np.ones_like(m.changed))


@dataclass(frozen=True)
class ParentPastTheParents(Spoilt):
    def spoil(self, m, parents):
        return m._replace(parent=np.full_like(m.parent, len(parents)))


@dataclass(frozen=True)
class NotAMutation(Spoilt):
    def spoil(self, m, parents):
        return tuple(m)


@dataclass(frozen=True)
class WritesIntoParents(mutation.Operator):
    """Mutates the parents where they lie instead of copies: the engine's own state."""

    def mutate(self, parents, traits, rng, count, parent=None):
        parents[0, 0, 0, 0] = 0.0
        return super().mutate(parents, traits, rng, count, parent)


@dataclass(frozen=True)
class RaisesInStep(mutation.Operator):
    def _step(self, old, traits, parent, rng, weights):
        return traits["sigma"], {}


@dataclass(frozen=True)
class ShortTraits(mutation.SelfAdaptive):
    def mutate(self, parents, traits, rng, count, parent=None):
        m = super().mutate(parents, traits, rng, count, parent)
        return m._replace(traits={"sigma": m.traits["sigma"][:-1]})


@dataclass(frozen=True)
class TraitOfAnotherDtype(mutation.SelfAdaptive):
    def mutate(self, parents, traits, rng, count, parent=None):
        m = super().mutate(parents, traits, rng, count, parent)
        return m._replace(traits={"sigma": m.traits["sigma"].astype(np.float32)})


@dataclass(frozen=True)
class UnknownTrait(mutation.SelfAdaptive):
    def mutate(self, parents, traits, rng, count, parent=None):
        m = super().mutate(parents, traits, rng, count, parent)
        return m._replace(traits={**m.traits, "tau": m.traits["sigma"]})


@dataclass(frozen=True)
class ShortInitialTraits(mutation.SelfAdaptive):
    def initial_traits(self, count):
        return {"sigma": np.full(max(count - 1, 0), self.initial_sigma)}


#: name: what the error says (a regular expression), P = 4, DC (S = 3)
MUTATIONS = {
    "bad-complex": (Complex, r"mutation 'bad-complex' returned children of dtype complex128; they must be float64"),
    "bad-text": (Text, r"mutation 'bad-text' returned children of dtype <U\d+; they must be float64"),
    "bad-short": (
        OneChildShort,
        r"mutation 'bad-short' returned children of shape \(3, 3, 5, 8\); it must return 4 of shape \(3, 5, 8\)$",
    ),
    "bad-range": (
        PastOne,
        r"mutation 'bad-range' returned a weight of 1.5 \(child 0, sheet 0\); every weight must be finite and "
        r"within \[-1, 1\]$",
    ),
    "bad-below": (
        BelowMinusOne,
        r"mutation 'bad-below' returned a weight of -1.5 \(child 1, sheet 2\); every weight must be finite and "
        r"within \[-1, 1\]$",
    ),
    "bad-minus-inf": (
        MinusInfinity,
        r"mutation 'bad-minus-inf' returned a weight of -inf \(child 2, sheet 1\); every weight must be finite "
        r"and within \[-1, 1\]$",
    ),
    "bad-nan-weight": (NotANumberWeight, r"mutation 'bad-nan-weight' returned a weight of nan \(child 3, sheet 2\)"),
    "bad-under-report": (
        UnderReports,
        r"mutation 'bad-under-report' returned child \d with sheet \d \((W0|W_front|W_back)\) changed from its "
        r"parent's but not reported in `changed` \(\d such sheets\)",
    ),
    "bad-parent": (
        ParentPastTheParents,
        r"mutation 'bad-parent' returned parent index 4; it must return 4 integer indices of the parents \(0-3\)$",
    ),
    "bad-not-mutation": (
        NotAMutation,
        r"mutation 'bad-not-mutation' returned a tuple; it must return a devcomp.mutation.Mutation$",
    ),
    "bad-writes-parents": (
        WritesIntoParents,
        r"mutation 'bad-writes-parents' raised ValueError in mutate\(\): .*read-only",
    ),
    "bad-raises-mut": (RaisesInStep, r"mutation 'bad-raises-mut' raised KeyError in mutate\(\): 'sigma'$"),
    "bad-short-traits": (
        ShortTraits,
        r"mutation 'bad-short-traits' returned trait 'sigma' as \[.*\] \(float64\); it must hold one float64 per "
        r"child \(4\)$",
    ),
    "bad-trait-dtype": (
        TraitOfAnotherDtype,
        r"mutation 'bad-trait-dtype' returned trait 'sigma' as \[.*\] \(float32\); it must hold one float64 per "
        r"child \(4\)$",
    ),
    "bad-unknown-trait": (
        UnknownTrait,
        r"mutation 'bad-unknown-trait' returned a trait 'tau' the run does not carry \(it carries 'sigma'\)",
    ),
    "bad-initial-traits": (
        ShortInitialTraits,
        r"mutation 'bad-initial-traits' returned initial trait 'sigma' as \[.*\] \(float64\); it must hold one "
        r"value for each of 4$",
    ),
}

#: accepted: an operator that reports more than changed
GOOD = {"over-report": OverReports}


def register_all() -> None:
    for name, (kind, _) in SELECTIONS.items():
        selection.register(kind(name))
    for name, (kind, _) in MUTATIONS.items():
        mutation.register(kind(name))
    for name, kind in GOOD.items():
        mutation.register(kind(name))


def unregister_all() -> None:
    """For the tests in process: other test files see the registries as devcomp ships them."""
    for name in SELECTIONS:
        selection.unregister(name)
    for name in [*MUTATIONS, *GOOD]:
        mutation.unregister(name)


register_all()
