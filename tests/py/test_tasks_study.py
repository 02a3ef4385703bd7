"""A MuJoCo task's runs are pure functions of their settings, as the quadruped's: a study of
cheetah-dir gives byte-identical run directories on the local pool, on Dask and in one process,
for any thread count and across a resume (issue 22)."""

import shutil

import pytest

from devcomp import SimConfig, evolution
from devcomp.study import Study, run_dir, run_study

pytest.importorskip("gymnasium", reason="the MuJoCo tasks need the tasks extra: pip install 'devcomp[tasks]'")

TASK = "cheetah-dir"
STUDY = Study(("dc", "control"), (2,), (0, 1), population=4, generations=4, sim=SimConfig(steps=30), task=TASK)


@pytest.fixture(scope="module")
def pooled(tmp_path_factory):
    out = tmp_path_factory.mktemp("cheetah-study")
    summary = run_study(STUDY, out, workers=2)
    assert not summary.failed and len(summary.done) == 4
    return out


def test_a_task_study_on_the_pool_equals_runs_in_one_process_at_any_thread_count(pooled, tmp_path, tree):
    for threads, cell in zip((1, 2, 1, 2), STUDY.cells()):
        here = tmp_path / cell.name
        evolution.run(cell.treatment, 2, cell.seed, 4, 4, config=STUDY.sim, threads=threads, out=here, task=TASK)
        assert tree(here) == tree(run_dir(pooled, cell)), cell.name


def test_a_task_study_resumed_and_one_on_dask_are_byte_identical(pooled, tmp_path, tree):
    work = tmp_path / "resumed"
    shutil.copytree(pooled, work)
    cell = STUDY.cells()[0]
    shutil.rmtree(run_dir(work, cell))
    evolution.run(
        cell.treatment, 2, cell.seed, 4, 4, config=STUDY.sim, out=run_dir(work, cell), stop_after=1, task=TASK
    )
    summary = run_study(STUDY, work, workers=1)
    assert not summary.failed
    assert tree(work / "runs") == tree(pooled / "runs")
    summary = run_study(STUDY, tmp_path / "dask", workers=2, dask="local")
    assert not summary.failed and len(summary.done) == 4
    assert tree(tmp_path / "dask" / "runs") == tree(pooled / "runs")
