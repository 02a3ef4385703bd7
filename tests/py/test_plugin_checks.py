"""A plug-in is checked where it enters (issue 24, rule 4).

A `--plugin` module that fails to import, or a "plugins" field edited by hand into config.json or
study.json, is a one-line error and exit 2 on every command. A selection method's and a mutation
operator's answers are checked by the engine every generation (the misbehaving plug-ins of
tests/py/misbehaving_plugins.py, one way each): the error is one line naming the plug-in and what it
returned, and the run keeps the state it had before that generation.
"""

import json
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import devcomp
import misbehaving_plugins as bad
from devcomp import evolution, mutation, registry, runio
from devcomp.cli import experiment, replay as replay_cli, study as study_cli
from devcomp.study import Study

MODULES = {"plug_raises": 'raise RuntimeError("boom")\n', "plug_syntax": "def f(:\n"}
SAID = {
    "plug_raises": "it raised RuntimeError: boom",
    "plug_syntax": r"it raised SyntaxError: invalid syntax \(plug_syntax.py, line 1\)",
}


# registered only while this file's tests run: other files see the registries as devcomp ships them
bad.unregister_all()


@pytest.fixture(autouse=True)
def misbehaving():
    bad.register_all()
    yield
    bad.unregister_all()


@pytest.fixture
def broken_modules(tmp_path, monkeypatch):
    """A directory on sys.path holding a module that raises at import and one with a syntax error."""
    for name, text in MODULES.items():
        (tmp_path / f"{name}.py").write_text(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def fake_evaluator(base, target, env, config=None, threads=None, **extra):
    """No simulator: a fitness that depends on every weight of both sheets, so stale reuse would show."""
    fitness = np.tanh(base.reshape(len(base), -1).sum(axis=1) + 0.5 * target.reshape(len(target), -1).sum(axis=1))
    return fitness + 0.01 * env, np.zeros(len(base), dtype=bool)


def evolve(generations: int, **methods) -> evolution.Evolution:
    evo = evolution.Evolution(devcomp.make_treatment("dc", 2), 4, 0, evaluator=fake_evaluator, **methods)
    for _ in range(generations):
        evo.step()
    return evo


# ---------------------------------------------------------------- the engine's checks


@pytest.mark.parametrize("name", sorted(bad.SELECTIONS))
def test_a_selection_that_breaks_the_contract_is_one_line_naming_it_and_what_it_returned(name):
    with pytest.raises(ValueError, match=bad.SELECTIONS[name][1]) as error:
        evolve(3, selection=name)
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("name", sorted(bad.MUTATIONS))
def test_a_mutation_that_breaks_the_contract_is_one_line_naming_it_and_what_it_returned(name):
    if name == "bad-initial-traits":  # fresh individuals' traits: checked at generation 0
        with pytest.raises(ValueError, match=bad.MUTATIONS[name][1]):
            evolve(1, mutation=name)
        return
    evo = evolve(1, mutation=name)
    before = evo.current
    genomes = before.genomes.copy()
    with pytest.raises(ValueError, match=bad.MUTATIONS[name][1]) as error:
        evo.step()
    assert "\n" not in str(error.value)
    # the generation was refused whole: the run keeps the state it had, the parents untouched
    assert evo.current is before and np.array_equal(before.genomes, genomes)


def test_an_under_reported_change_would_have_left_stale_fitness(monkeypatch):
    """What the check prevents: with it bypassed, the engine re-runs nothing for the children, and
    the population then holds fitness its genomes do not have."""
    monkeypatch.setattr(evolution.engine, "checked_mutation", lambda op, m, *args: m._replace(parent=m.parent))
    evo = evolve(1, mutation="bad-under-report")
    before = evo.current
    evo.step()
    s, spec = evo.current, evo.treatment.simulations
    assert s.simulations == before.simulations  # not one simulation of the generation's children ran
    sims = zip(spec["base"], spec["target"], spec["env"])
    fresh = np.stack([fake_evaluator(s.genomes[:, b], s.genomes[:, t], e)[0] for b, t, e in sims], axis=1)
    stale = (fresh != s.fitness).any(axis=1)
    assert stale.any() and (s.birth[stale] == 1).all()  # children of generation 1, kept with their parents' fitness


def test_a_report_of_more_sheets_than_changed_only_costs_simulations():
    published = evolution.run("dc", 2, 0, 4, 12, evaluator=fake_evaluator)
    over = evolution.run("dc", 2, 0, 4, 12, evaluator=fake_evaluator, mutation="over-report")
    assert np.array_equal(over.genomes, published.genomes) and np.array_equal(over.scores, published.scores)
    columns = [c for c in published.table.dtype.names if c != "simulations"]
    assert all(np.array_equal(over.table[c], published.table[c], equal_nan=True) for c in columns)
    assert (over.table["simulations"] > published.table["simulations"])[1:].all()


def test_the_checks_accept_every_built_in_answer(selection_method, mutation_operator):
    evo = evolve(4, selection=selection_method, mutation=mutation_operator)
    assert evo.completed == 4 and evolution.distinct_genomes(evo.current.genomes) >= 1


# ---------------------------------------------------------------- on the command line


def test_a_run_whose_selection_breaks_the_contract_fails_in_one_line_and_keeps_its_directory(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["--plugin", "misbehaving_plugins", "--treatment", "dc", "--population", "4", "--generations", "4"]
    argv += ["--steps", "10", "--quiet", "--out", str(out)]
    assert experiment.main([*argv, "--selection", "bad-few"]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("python -m devcomp.experiment: error: selection 'bad-few' returned 3 indices")
    assert "\n" not in error
    assert json.loads((out / runio.CONFIG).read_text())["plugins"] == ["misbehaving_plugins"]


def test_a_run_whose_mutation_under_reports_keeps_its_checkpoint_and_resumes_once_fixed(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["--plugin", "misbehaving_plugins", "--treatment", "dc", "--population", "4", "--generations", "6"]
    argv += ["--steps", "10", "--quiet", "--out", str(out), "--mutation", "bad-under-report"]
    assert experiment.main(argv) == 2
    error = capsys.readouterr().err.strip()
    assert "mutation 'bad-under-report' returned child" in error and "\n" not in error
    assert len(runio.read_csv(out / runio.TABLE)) == 1  # generation 0, checkpointed
    # the operator fixed (here: one that reports every sheet), the run goes on from its checkpoint
    mutation.unregister("bad-under-report")
    mutation.register(bad.OverReports("bad-under-report"))
    try:
        assert experiment.main(["--resume", str(out), "--quiet"]) == 0
    finally:
        mutation.unregister("bad-under-report")
        mutation.register(bad.UnderReports("bad-under-report"))
    assert len(runio.read_csv(out / runio.TABLE)) == 3


COMMANDS = {
    "experiment": (experiment.main, ["--treatment", "dc"], "python -m devcomp.experiment"),
    "study run": (study_cli.main, ["run", "--out", "S"], "python -m devcomp.study"),
    "study status": (study_cli.main, ["status", "S"], "python -m devcomp.study"),
    "study analyze": (study_cli.main, ["analyze", "S"], "python -m devcomp.study"),
}


@pytest.mark.parametrize("module", sorted(MODULES))
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_a_plugin_module_that_fails_to_import_is_one_line_and_exit_2(broken_modules, capsys, command, module):
    main, argv, prog = COMMANDS[command]
    with pytest.raises(SystemExit) as stop:
        main([argv[0], "--plugin", module, *argv[1:]])
    assert stop.value.code == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1
    pattern = rf"{prog}: error: argument --plugin: cannot import '{module}', which defines plug-ins of this command: "
    assert re.fullmatch(pattern + SAID[module] + "\n", error)


def test_the_commands_exit_2_on_a_broken_plugin_module(broken_modules):
    """The real `python -m` entry point, once: the status and the one line."""
    done = subprocess.run(
        [sys.executable, "-m", "devcomp.study", "status", "--plugin", "plug_syntax", "S"],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(broken_modules), "PATH": ""},
        timeout=120,
    )
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "SyntaxError" in done.stderr, done.stderr


# ---------------------------------------------------------------- "plugins" in files edited by hand

RECORDED = {
    '["plug_raises"]': SAID["plug_raises"],
    '["plug_syntax"]': SAID["plug_syntax"],
    "[1]": r"plugins: 1 is not a module name \(a dotted Python name\)",
    '"p_ok"': r"plugins must be a list of module names, got 'p_ok'",
    "null": r"plugins must be a list of module names, got None",
    '["p_ok", ""]': r"plugins: '' is not a module name",
}


@pytest.mark.parametrize("plugins", sorted(RECORDED))
def test_a_run_recording_unusable_plugins_is_refused_naming_the_field(broken_modules, tiny_run, capsys, plugins):
    run = shutil.copytree(tiny_run("control", 1), broken_modules / "run")
    config = json.loads((run / runio.CONFIG).read_text())
    (run / runio.CONFIG).write_text(json.dumps({**config, "plugins": json.loads(plugins)}))
    (broken_modules / "p_ok.py").write_text("")
    with pytest.raises(runio.RunDirError, match=RECORDED[plugins]):
        runio.read_config(run)
    assert replay_cli.main([str(run)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("python -m devcomp.replay: error: ") and error.count("\n") == 1
    assert not (run / "replay").exists()


@pytest.mark.parametrize("plugins", ['["plug_raises"]', '"p_ok"', "[1]"])
def test_a_study_recording_unusable_plugins_is_refused_naming_the_field(broken_modules, capsys, plugins):
    study = broken_modules / "study"
    study.mkdir()
    d = Study(("dc",), (2,), (0,), population=4, generations=4).to_dict()
    (study / "study.json").write_text(json.dumps({**d, "plugins": json.loads(plugins)}))
    for command in (["status", str(study)], ["analyze", str(study)], ["run", "--out", str(study), "--quiet"]):
        assert study_cli.main(command) == 2
        error = capsys.readouterr().err
        assert error.count("\n") == 1 and re.search(RECORDED[plugins], error), error


def test_a_module_is_imported_whole_or_named_with_its_error(broken_modules):
    with pytest.raises(ValueError, match=SAID["plug_raises"]):
        registry.import_modules(["plug_raises"], "this study", treatment=["mine"])
    assert "plug_raises" not in sys.modules
    for value in ("p_ok", None, {"p_ok": 1}, [1], [""], ["a..b"], ["p-ok"]):
        with pytest.raises(ValueError, match="^plugins"):
            registry.import_modules(value)
