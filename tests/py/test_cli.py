"""devcomp.cli, the command lines: the console command `devcomp` is each `python -m` command, a flag
several commands take is declared once, and a task of more environments than the quadruped's four
(tests/py/toy_six.py) goes through `experiment`, `study run`, `study status`, the cost table and
`replay`."""

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import toy_six
from devcomp import analysis, cli, runio
from devcomp.analysis import cost
from devcomp.cli import arguments, experiment, replay, study

SIX = toy_six.SIX.name


def run(*argv, cwd=None):
    return subprocess.run([sys.executable, *argv], cwd=cwd, capture_output=True, text=True, timeout=600)


def test_devcomp_study_status_is_python_m_devcomp_study_status(tiny_study, monkeypatch, capsys):
    _, study_dir = tiny_study
    # a command run as a process takes SIGINT and SIGTERM as Ctrl-C: here, not in pytest's process
    installed = []
    monkeypatch.setattr(experiment, "interrupt_on_signals", lambda: installed.append("experiment"))
    assert cli.main(["study", "status", str(study_dir)]) == 0
    console = capsys.readouterr()
    module = run("-m", "devcomp.study", "status", str(study_dir))
    assert module.returncode == 0, module.stderr
    assert console.out == module.stdout and "finished" in console.out
    # a subcommand's own errors and exit codes are the command's, word for word
    with pytest.raises(SystemExit) as exit_:
        cli.main(["experiment", "--treatment", "dc", "--envs", "5"])
    assert exit_.value.code == 2 and installed == ["experiment"]
    err = capsys.readouterr().err.strip().splitlines()[-1]
    module = run("-m", "devcomp.experiment", "--treatment", "dc", "--envs", "5")
    assert module.returncode == 2 and module.stderr.strip().splitlines()[-1] == err
    assert err == "python -m devcomp.experiment: error: argument --envs: must be an integer from 1 to 4, got 5"


def test_devcomp_names_its_commands_and_refuses_others(monkeypatch, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert all(f"{name}:" in text for name in ("experiment", "study", "replay"))
    for argv in ([], ["nope"], ["--treatment", "dc"]):
        with pytest.raises(SystemExit) as exit_:
            cli.main(argv)
        assert exit_.value.code == 2, argv
        assert capsys.readouterr().err.startswith("usage: devcomp")
    # everything after the command is the command's, --help too
    monkeypatch.setattr(replay, "interrupt_on_signals", lambda: None)
    with pytest.raises(SystemExit):
        cli.main(["replay", "--help"])
    assert capsys.readouterr().out.startswith("usage: python -m devcomp.replay")


def test_pyproject_installs_the_console_command():
    pyproject = Path(cli.__file__).parents[3] / "pyproject.toml"
    scripts = pyproject.read_text().split("[project.scripts]\n", 1)[1].split("\n[", 1)[0]
    assert re.findall(r"^(\S+) = \"(.*)\"$", scripts, re.M) == [("devcomp", "devcomp.cli:main")]


def parsers() -> dict[str, argparse.ArgumentParser]:
    """Every command's parser, by name (study's subcommands each their own)."""
    found = {"experiment": experiment.build_parser(), "replay": replay.build_parser()}
    sub = next(a for a in study.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    found |= {f"study {name}": p for name, p in sub.choices.items()}
    return found


def test_a_flag_several_commands_take_is_declared_once_with_one_help_text():
    taking: dict[str, list[tuple[str, str]]] = {}
    for command, parser in parsers().items():
        for action in parser._actions:
            for flag in action.option_strings:
                if flag.startswith("--") and flag != "--help":
                    taking.setdefault(flag, []).append((command, action.help or ""))
    shared = {flag: helps for flag, helps in taking.items() if len({c.split()[0] for c, _ in helps}) > 1}
    # experiment and study run share these; the rest are one command's (or analyze and compare's)
    assert set(arguments.HELP) <= set(shared), set(arguments.HELP) - set(shared)
    for flag, helps in shared.items():
        # a different thing on each command: a run's, a study's or a report's directory; a run's seed or
        # the bootstrap's; an evolution preset or a study's
        if flag in ("--out", "--seed", "--preset"):
            continue
        assert flag in arguments.HELP, f"{flag} is taken by {[c for c, _ in helps]}: declare it in cli/arguments.py"
        for command, text in helps:
            assert text.startswith(arguments.HELP[flag]), (flag, command, text)


def test_a_task_of_six_environments_runs_through_every_command_line(tmp_path, capsys):
    plugin = ["--plugin", "toy_six", "--task", SIX]
    # experiment: --envs is bounded by the task, not by the quadruped's four
    out = tmp_path / "run"
    small = ["--population", "4", "--generations", "4", "--steps", "10", "--quiet"]
    assert experiment.main([*plugin, "--treatment", "dc", "--envs", "6", *small, "--out", str(out)]) == 0
    assert json.loads((out / runio.CONFIG).read_text())["envs"] == 6
    with pytest.raises(SystemExit):
        experiment.main([*plugin, "--treatment", "dc", "--envs", "7", "--out", str(tmp_path / "seven")])
    assert "argument --envs: must be an integer from 1 to 6 on task toy-six, got 7" in capsys.readouterr().err
    # and a resume of it reads the bound from the run's own task
    assert experiment.main(["--plugin", "toy_six", "--resume", str(out), "--envs", "6", "--quiet"]) == 0
    # replay: --env bounded by the run
    assert replay.main([str(out), "--env", "5", "--no-animation", "--out", str(tmp_path / "pictures")]) == 0
    assert json.loads((tmp_path / "pictures" / replay.SUMMARY).read_text())["simulations"][0]["env"] == "left-3"
    capsys.readouterr()

    # study run, study status and the cost table: the cost model asks the study's task
    work = tmp_path / "study"
    grid = ["--treatments", "dc", "control", "--envs", "5", "6", "--seeds", "1"]
    assert study.main(["run", *plugin, *grid, *small, "--workers", "1", "--out", str(work)]) == 0
    assert "runs: 4 started" in capsys.readouterr().out  # 2 treatments x 2 E
    assert study.main(["status", str(work)]) == 0
    status = capsys.readouterr().out
    assert f"task {SIX}" in status and status.count("2 runs: 2 finished") == 2, status
    assert "left: nothing" in status
    table, summary = cost.cost_table(analysis.collect(work))
    measured = {(r[1], r[2]): r for r in table.rows if r[0] == "this study"}
    assert sorted(measured) == [(5, "control"), (5, "dc"), (6, "control"), (6, "dc")]
    assert all(0 < r[4] <= 1 and r[6] > 0 for r in measured.values())
    # the paper preset's estimate at the paper's E on this task, scaled from the share measured at E = 5, 6
    estimate = {(r[1], r[2]) for r in table.rows if r[0] == "paper preset (estimate)"}
    assert {e for e, _ in estimate} == {2, 3, 4} and summary["paper_core_hours"] > 0
    # a run not yet made: status counts the simulations left by the cost model
    unfinished = tmp_path / "unfinished"
    shutil.copytree(work, unfinished)
    shutil.rmtree(unfinished / "runs" / "dc-E6-seed0")
    assert study.main(["status", str(unfinished)]) == 0
    status = capsys.readouterr().out
    assert "1 not started" in status and re.search(r"left: about [\d,]+ simulations", status), status
