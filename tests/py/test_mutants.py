"""bench/mutants.py's list stays in step with the code it mutates (the mutation run itself is not
part of the suite: docs/testing.md)."""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def load():
    spec = importlib.util.spec_from_file_location("bench_mutants", ROOT / "bench" / "mutants.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up there
    spec.loader.exec_module(module)
    return module


def test_every_mutant_names_a_line_that_occurs_once_and_tests_that_exist():
    mutants = load()
    names = [m.name for m in mutants.MUTANTS]
    assert len(set(names)) == len(names)
    for m in mutants.MUTANTS:
        text = (ROOT / m.path).read_text()
        assert text.count(m.old) == 1, (
            f"bench/mutants.py, {m.name!r}: its line occurs {text.count(m.old)} times in {m.path}"
        )
        assert m.old != m.new
        files = [t.split("::")[0] for t in m.tests if t.startswith("tests/")]
        assert files and all((ROOT / f).exists() for f in files), m.name
    covered = {m.path for m in mutants.MUTANTS}
    for module in (
        mutants.STATS_PY,
        mutants.CHECKPOINT_PY,
        mutants.DRIVER_PY,
        mutants.CONTRACT_PY,
        mutants.SIMCACHE_PY,
        mutants.MUTATION_PY,
        mutants.SELECTION_PY,
        mutants.DEVELOPMENT,
        mutants.SIMULATE,
    ):
        assert module in covered
