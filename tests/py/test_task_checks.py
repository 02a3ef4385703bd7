"""A task's output is checked where it enters the engine, as a selection's and a mutation's are
(issue 36, rule 2).

The misbehaving tasks of tests/py/misbehaving_tasks.py (one way each: NaN, inf, complex or text
fitness, None, an exception, a bad controller shape, a check_available that raises) are each one
line naming the task and what it returned, exit 2 on the command line, and a run never holds a
fitness its own checkpoint check would refuse. A mutation operator whose `_step` returns complex
numbers or text is refused before they are written into the genome.
"""

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import devcomp
import misbehaving_tasks as bad
from devcomp import evolution, mutation
from devcomp.mutation import StepError

HERE = Path(__file__).parent

bad.unregister_all()  # registered only while this file's tests run


@pytest.fixture(autouse=True)
def misbehaving():
    bad.register_all()
    yield
    bad.unregister_all()


def evolve(task: str, generations: int = 2, **extra):
    t = devcomp.make_treatment("control", 2, task)
    evo = evolution.Evolution(t, 4, 0, devcomp.SimConfig(steps=20), **extra)
    for _ in range(generations):
        evo.step()
    return evo


@pytest.mark.parametrize("name", sorted(set(bad.TASKS) - {"bad-task-unavailable"}))
def test_a_task_that_breaks_the_contract_is_one_line_naming_it_and_what_it_returned(name):
    with pytest.raises(ValueError, match=bad.TASKS[name][1]) as error:
        evolve(name)
    assert "\n" not in str(error.value)


def test_a_task_whose_check_available_raises_is_named(tmp_path):
    with pytest.raises(ValueError, match=bad.TASKS["bad-task-unavailable"][1]):
        evolution.run("control", 2, task="bad-task-unavailable", population=4, generations=2, out=tmp_path / "r")
    assert not (tmp_path / "r").exists()


def test_the_run_keeps_the_generations_before_a_bad_batch(tmp_path):
    """NaN in generation 1: generation 0 stays saved and readable, nothing damaged is written."""

    class LateNaN(bad.Spoilt):
        name = "bad-task-late-nan"
        calls = 0

        def spoil(self, fitness):
            type(self).calls += 1
            if type(self).calls > 1:
                fitness[0] = np.nan
            return fitness

    devcomp.tasks.register(LateNaN())
    try:
        with pytest.raises(ValueError, match="task 'bad-task-late-nan' returned fitness nan"):
            evolution.run(
                "control",
                2,
                task="bad-task-late-nan",
                population=4,
                generations=4,
                out=tmp_path / "r",
                config=devcomp.SimConfig(steps=20),
                checkpoint_every=1,
            )
        table = devcomp.runio.read_table(tmp_path / "r")
        assert list(table["generation"]) == [0] and np.isfinite(table["score"]).all()
    finally:
        devcomp.tasks.unregister("bad-task-late-nan")


@pytest.mark.parametrize("name", ["bad-task-nan", "bad-task-unavailable"])
def test_the_command_line_answers_a_bad_task_in_one_line_exit_2(tmp_path, name):
    argv = ["--plugin", "misbehaving_tasks", "--task", name, "--treatment", "control", "--population", "4"]
    argv += ["--generations", "2", "--steps", "20", "--quiet", "--out", str(tmp_path / "r")]
    done = subprocess.run(
        [sys.executable, "-m", "devcomp.experiment", *argv], cwd=HERE, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert "task '" + name + "'" in lines[0]


@dataclass(frozen=True)
class ComplexStep(mutation.Operator):
    def _step(self, old, traits, parent, rng, weights):
        return old + 0.5j, {}


@dataclass(frozen=True)
class TextStep(mutation.Operator):
    def _step(self, old, traits, parent, rng, weights):
        return np.clip(old * 0.5, -1, 1).astype(str), {}


@pytest.mark.parametrize(
    ("kind", "what"), [(ComplexStep, "dtype complex128"), (TextStep, r"dtype <U\d+")], ids=["complex", "text"]
)
def test_a_mutation_step_of_complex_or_text_is_refused_before_it_is_written(kind, what):
    name = f"bad-step-{kind.__name__.lower()}"
    mutation.register(kind(name))
    try:
        with pytest.raises(
            StepError,
            match=rf"mutation '{name}' stepped its weights to an array of {what} and shape "
            r"\(4,\); _step must return 4 real numbers",
        ) as error:
            t = devcomp.make_treatment("dc", 2)
            evo = evolution.Evolution(t, 4, 0, evaluator=_fake, mutation=name)
            evo.step()
            evo.step()
        assert "\n" not in str(error.value)
    finally:
        mutation.unregister(name)


def _fake(base, target, env, config=None, threads=None, **extra):
    fitness = np.tanh(base.reshape(len(base), -1).sum(axis=1) + 0.5 * target.reshape(len(target), -1).sum(axis=1))
    return fitness, np.zeros(len(base), dtype=bool)


def test_a_study_of_a_task_whose_check_available_raises_is_one_line(tmp_path, capsys):
    from devcomp.cli import study as study_cli

    argv = ["run", "--task", "bad-task-unavailable", "--preset", "tiny", "--steps", "20", "--quiet"]
    assert study_cli.main([*argv, "--out", str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert "task 'bad-task-unavailable' raised ImportError in check_available()" in err
    assert not (tmp_path / "s").exists()
