"""The study presets (devcomp.study.PRESETS): each is what its name promises, every name it uses is
registered, and the presets made to share runs have the same cells.

A preset's name is words joined by "-"; each word is a promise about its fields, checked here from
the word, so a new preset needs no new test unless it uses a new word (then say here what it means).
"""

import re

import pytest

import devcomp
from devcomp import selection, tasks, treatments
from devcomp.study import PRESETS, Study
from devcomp.study.presets import PROSE_SIM

PAPER_POPULATION, PAPER_GENERATIONS = 200, 1500  # the published P and G (shared/spec/evolution.md)


def scheduled(p):
    return [t for t in p.treatments if treatments.spec(t).sim.get("schedule")]


#: word of a preset's name -> what it promises about the preset's fields
PROMISES = {
    r"pop(\d+)": lambda p, n: p.population == int(n),
    r"g(\d+)": lambda p, n: p.generations == int(n),
    r"e(\d+)": lambda p, digits: p.envs == tuple(int(d) for d in digits),
    # the published population and budget (unless pop/g say otherwise); alone, its whole grid
    r"paper": lambda p, name: (
        (p.population, p.generations) == (PAPER_POPULATION, PAPER_GENERATIONS)
        and (name != "paper" or (set(p.treatments), p.envs) == (set(devcomp.TREATMENTS), (2, 3, 4)))
    ),
    r"repro|table": lambda p, _: set(p.treatments) == set(devcomp.TREATMENTS),  # the paper's four
    r"prose": lambda p, _: p.sim == PROSE_SIM,
    r"tiny": lambda p, _: p.population * p.generations <= 50 and p.seeds <= 3,
    r"base-mutation": lambda p, _: (
        any(treatments.spec(t).mutation == "base-only" for t in p.treatments) and "dc" in p.treatments
    ),
    r"schedules": lambda p, _: len(scheduled(p)) > 1 and {"dc", "control"} <= set(p.treatments),
    r"selection": lambda p, _: len(p.selections) > 1 and selection.DEFAULT in p.selections,
    # a task's name: the study is of that task (a preset without one is of the published quadruped)
    "|".join(map(re.escape, sorted(tasks.names(), key=len, reverse=True))): lambda p, name: (
        p.task == re.sub(r"-e\d+$", "", name)
    ),
}
#: words of several parts, matched whole
COMPOUND = "|".join(
    ["base-mutation", *(re.escape(n) for n in sorted(tasks.names(), key=len, reverse=True) if "-" in n)]
)


def promises(name):
    """(word, check, argument) for each word of `name`; a word with no promise fails."""
    words = re.findall(COMPOUND + r"|[^-]+", name)
    found = []
    for word in words:
        matches = [(pattern, check) for pattern, check in PROMISES.items() if re.fullmatch(pattern, word)]
        assert matches, f"preset {name!r}: test_presets.py does not know what {word!r} promises"
        ((pattern, check),) = matches
        groups = re.fullmatch(pattern, word).groups()
        found.append((word, check, groups[0] if groups else name))
    return found


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_a_preset_is_what_its_name_says(name):
    p = PRESETS[name]
    for word, check, argument in promises(name):
        assert check(p, argument), f"preset {name!r} is not what {word!r} says: {p}"
    # what no word says is the published one
    words = name.split("-")
    if "prose" not in words:
        assert p.sim == {}, name
    if not any(re.fullmatch(r"e\d+", w) for w in words) and name != "paper":
        assert p.envs == (2,), name
    if not any(n in name for n in tasks.names()):
        assert p.task == tasks.DEFAULT, name


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_a_preset_names_only_registered_plugins_and_makes_a_study(name):
    p = PRESETS[name]
    for t in p.treatments:
        treatments.spec(t)
    for s in p.selections:
        if s is not None:
            selection.get(s)
    assert p.description and p.seeds >= 1
    sim = devcomp.SimConfig(**p.sim)
    study = Study(
        p.treatments,
        p.envs,
        tuple(range(p.seeds)),
        p.population,
        p.generations,
        sim,
        selections=p.selections,
        task=p.task,
    )
    assert len(study.cells()) == len(p.treatments) * len(p.selections) * len(p.envs) * p.seeds


# presets made to adopt another's finished runs (study run --adopt-from): the same cells
ADOPTS = [("pop20-g120", "repro-e2"), ("pop20-g120", "selection-e2"), ("table-e2", "pop200-g150")]


@pytest.mark.parametrize("adopter, source", ADOPTS)
def test_a_preset_that_adopts_anothers_runs_shares_its_cells(adopter, source):
    a, b = PRESETS[adopter], PRESETS[source]
    assert (a.population, a.generations, a.sim, a.envs) == (b.population, b.generations, b.sim, b.envs)
    assert set(a.treatments) & set(b.treatments)
    assert {s or selection.DEFAULT for s in a.selections} & {s or selection.DEFAULT for s in b.selections}


def test_a_word_with_no_promise_is_a_failure_that_names_it():
    with pytest.raises(AssertionError, match="does not know what 'fancy' promises"):
        promises("pop20-g120-fancy")
