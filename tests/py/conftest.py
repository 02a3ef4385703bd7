"""What the test files share: a short simulator, the matrix of registered built-ins (treatments x E,
selection methods, mutation operators), tiny runs and studies made once per session, and helpers that
compare directories byte for byte, and a tmpfs of a given size (the full-disk tests).

A test that asks for `treatment` runs over every built-in treatment the registry holds, one that asks
for both `treatment` and `envs` over treatments x E; `selection_method` and `mutation_operator` run over
the built-in selection methods and mutation operators. A test that parametrizes one of these names
itself overrides the fixture with its own values (the paper's four: `devcomp.TREATMENTS`).
"""

import subprocess
from pathlib import Path

import pytest

import devcomp
from devcomp import evolution, loggers, mutation, runio, selection, tasks, treatments
from devcomp.study import Study, run_study

#: E, the number of environments a treatment is built for
ENVS = (1, 2, 3, 4)
#: E of the runs of the matrix: one, two and the most environments
RUN_ENVS = (1, 2, 4)


def _built_in(names, home) -> tuple[str, ...]:
    # the registries as devcomp ships them: a test file's toy plug-ins are not part of the matrix
    return tuple(n for n in names() if home(n).startswith("devcomp."))


BUILT_IN_TREATMENTS = _built_in(treatments.names, lambda n: treatments.spec(n).module)
BUILT_IN_SELECTIONS = _built_in(selection.names, lambda n: type(selection.get(n)).__module__)
BUILT_IN_MUTATIONS = _built_in(mutation.names, lambda n: type(mutation.get(n)).__module__)
BUILT_IN_TASKS = _built_in(tasks.names, lambda n: type(tasks.get(n)).__module__)

#: A tiny run: every code path of evolution in a fraction of a second (budget 4: 2 generations for DC)
TINY_RUN = dict(seed=3, population=4, generations=4, config=devcomp.SimConfig(steps=10))


@pytest.fixture(scope="session")
def built_ins() -> dict[str, tuple[str, ...]]:
    """The built-in names of each registry: {"treatment": ..., "selection": ..., "mutation": ..., "task": ...}."""
    return {
        "treatment": BUILT_IN_TREATMENTS,
        "selection": BUILT_IN_SELECTIONS,
        "mutation": BUILT_IN_MUTATIONS,
        "task": BUILT_IN_TASKS,
    }


@pytest.fixture(scope="session")
def short_sim() -> devcomp.SimConfig:
    """30-step simulations: every code path of a run at 3% of the published 1000 steps."""
    return devcomp.SimConfig(steps=30)


@pytest.fixture(params=BUILT_IN_TREATMENTS)
def treatment(request) -> str:
    return request.param


@pytest.fixture(params=ENVS, ids=lambda e: f"E{e}")
def envs(request) -> int:
    return request.param


@pytest.fixture(params=BUILT_IN_SELECTIONS)
def selection_method(request) -> str:
    return request.param


@pytest.fixture(params=BUILT_IN_MUTATIONS)
def mutation_operator(request) -> str:
    return request.param


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """tiny_run(treatment, envs, selection=None, mutation=None, threads=1, resumed=False): the directory
    of a TINY_RUN, made once per session for each set of arguments; `resumed`: stopped after one
    generation, then resumed to the end. Shared: copy it to change it."""
    root = tmp_path_factory.mktemp("tiny-runs")
    made: dict[tuple, Path] = {}

    def run(treatment: str, envs: int, selection=None, mutation=None, threads: int = 1, resumed=False) -> Path:
        key = (treatment, envs, selection, mutation, threads, resumed)
        if key not in made:
            out = root / "-".join(str(k) for k in key)
            methods = dict(selection=selection, mutation=mutation, threads=threads)
            evolution.run(treatment, envs, out=out, stop_after=1 if resumed else None, **methods, **TINY_RUN)
            if resumed:
                evolution.resume(out, threads=threads)
            made[key] = out
        return made[key]

    return run


def _tree(root) -> dict[str, bytes]:
    """{relative path: bytes} of every file below root but the runs' provenance.json (when and where
    each attempt ran: two equal runs differ there; tests/py/test_provenance.py reads it) and a
    logger's tracking.json (the tracker's run id; tests/py/test_loggers.py reads it)."""
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(Path(root).rglob("*"))
        if p.is_file() and p.name not in (runio.PROVENANCE, loggers.TRACKING)
    }


def _stamps(root) -> dict[str, int]:
    """{relative path: mtime in ns} of every file below root: a rewrite shows even with the same bytes."""
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in sorted(Path(root).rglob("*")) if p.is_file()}


@pytest.fixture(scope="session")
def tree():
    """tree(root): {relative path: bytes} of every file below root but provenance.json."""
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


@pytest.fixture
def tmpfs(tmp_path):
    """mount(size) -> a fresh tmpfs of that size under tmp_path; skipped where mounting is not permitted."""
    mounted = []

    def mount(size):
        where = tmp_path / f"tmpfs-{len(mounted)}"
        where.mkdir()
        done = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(where)], capture_output=True, text=True
        )
        if done.returncode != 0:
            pytest.skip(f"mounting a tmpfs is not permitted here ({done.stderr.strip() or done.returncode})")
        mounted.append(where)
        return where

    yield mount
    for where in mounted:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)
