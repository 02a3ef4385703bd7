"""What the test files share: a short simulator, the treatment x E matrix, tiny studies run once per
session, and helpers that compare directories byte for byte.

A test that asks for both `treatment` and `envs` runs over the whole matrix (16 cases); a test that
parametrizes either name itself overrides the fixture with its own values.
"""

from pathlib import Path

import pytest

import devcomp
from devcomp.study import Study, run_study

#: E, the number of environments a treatment is built for
ENVS = (1, 2, 3, 4)


@pytest.fixture(scope="session")
def short_sim() -> devcomp.SimConfig:
    """30-step simulations: every code path of a run at 3% of the published 1000 steps."""
    return devcomp.SimConfig(steps=30)


@pytest.fixture(params=devcomp.TREATMENTS)
def treatment(request) -> str:
    return request.param


@pytest.fixture(params=ENVS, ids=lambda e: f"E{e}")
def envs(request) -> int:
    return request.param


def _tree(root) -> dict[str, bytes]:
    """{relative path: bytes} of every file below root."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(Path(root).rglob("*")) if p.is_file()}


def _stamps(root) -> dict[str, int]:
    """{relative path: mtime in ns} of every file below root: a rewrite shows even with the same bytes."""
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in sorted(Path(root).rglob("*")) if p.is_file()}


@pytest.fixture(scope="session")
def tree():
    """tree(root): {relative path: bytes} of every file below root."""
    return _tree


@pytest.fixture(scope="session")
def stamps():
    """stamps(root): {relative path: modification time in ns} of every file below root."""
    return _stamps


def _tiny(treatments: tuple[str, ...]) -> Study:
    return Study(treatments, (2,), (0, 1, 2), population=4, generations=6, sim=devcomp.SimConfig(steps=20))


def _run(s: Study, out: Path) -> tuple[Study, Path]:
    summary = run_study(s, out, workers=2)
    assert not summary.failed and not summary.interrupted
    return s, out


@pytest.fixture(scope="session")
def tiny_grid() -> Study:
    """The tiny study, not run: dc and control at E = 2, seeds 0-2, P = 4, G = 6, 20-step simulations."""
    return _tiny(("dc", "control"))


@pytest.fixture(scope="session")
def tiny_study(tiny_grid, tmp_path_factory) -> tuple[Study, Path]:
    """(study, directory): the tiny study run once on the local pool. Shared by the session: copy the
    directory to change it."""
    return _run(tiny_grid, tmp_path_factory.mktemp("tiny-study"))


@pytest.fixture(scope="session")
def tiny_study_every_treatment(tmp_path_factory) -> tuple[Study, Path]:
    """(study, directory): the tiny study of the four published treatments, run once on the local pool.
    Shared by the session: copy the directory to change it (only `study analyze`'s default report/
    is written inside, by the test of that default)."""
    return _run(_tiny(("dc", "control", "random", "reverse-dc")), tmp_path_factory.mktemp("tiny-study-4"))
