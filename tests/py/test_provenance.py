"""provenance.json (devcomp.runio.provenance): every attempt at a run records what code on what machine
made it; the study log records the same; `study status` warns when a study's runs were made by
simulation code that differs; and a run without the file loads, resumes and analyses as before."""

import json
import shutil
import subprocess

import numpy as np
import scipy

import devcomp
from devcomp import evolution, runio
from devcomp.runio import provenance
from devcomp.study import read_log
from devcomp.study.status import read_progress
from test_runio import fake_evaluator


def fast(**kwargs):
    return evolution.run(evaluator=fake_evaluator, **kwargs)


def test_a_run_records_its_attempt_and_a_resume_appends_one(tmp_path):
    out = tmp_path / "run"
    fast(treatment="dc", envs=2, seed=1, population=4, generations=8, out=out, stop_after=2)
    (first,) = runio.read_provenance(out)
    assert first["action"] == "started" and first["devcomp_version"] == devcomp.__version__
    assert first["versions"]["numpy"] == np.__version__ and first["versions"]["scipy"] == scipy.__version__
    assert first["versions"]["python"] and first["versions"]["ode"]
    assert first["machine"]["cores"] >= 1 and first["machine"]["cpu"] and first["machine"]["platform"]
    assert first["started_at"].endswith("Z") and len(first["simulation_sources"]["sha256"]) == 64
    # the tests run from a checkout (an editable install): its commit is recorded
    root = provenance.source_root()
    assert (
        root is not None
        and first["source"]["commit"]
        == subprocess.check_output(["git", "-C", str(root), "rev-parse", "HEAD"], text=True).strip()
    )
    config = (out / runio.CONFIG).read_bytes()
    evolution.resume(out, evaluator=fake_evaluator)
    attempts = runio.read_provenance(out)
    assert [a["action"] for a in attempts] == ["started", "resumed"] and attempts[0] == first
    # config.json holds none of it: its bytes are the run's identity
    assert (out / runio.CONFIG).read_bytes() == config and "provenance" not in json.loads(config)
    assert runio.PROVENANCE not in runio.RESULT_FILES


def test_a_run_without_the_file_loads_resumes_and_gets_one(tmp_path, tree):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    fast(treatment="control", envs=2, seed=0, population=4, generations=6, out=whole)
    fast(treatment="control", envs=2, seed=0, population=4, generations=6, out=cut, stop_after=3)
    (cut / runio.PROVENANCE).unlink()  # a run made before provenance was recorded
    assert runio.read_provenance(cut) == [] and runio.read_champion(cut) is not None
    evolution.resume(cut, evaluator=fake_evaluator)
    assert tree(cut) == tree(whole)  # the results, to the byte
    assert [a["action"] for a in runio.read_provenance(cut)] == ["resumed"]
    # an unreadable file is replaced, never a reason to stop
    (cut / runio.PROVENANCE).write_text("{not json")
    assert runio.read_provenance(cut) == []
    evolution.resume(cut, generations=8, evaluator=fake_evaluator)
    assert [a["action"] for a in runio.read_provenance(cut)] == ["resumed"]


def _git(repo, *args):
    subprocess.run(
        ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t", *args], check=True, capture_output=True
    )


def _checkout(tmp_path):
    repo = tmp_path / "src"
    (repo / "cpp").mkdir(parents=True)
    (repo / "cpp" / "robot.cpp").write_text("int step() { return 1; }\n")
    (repo / "docs").mkdir()
    (repo / "docs" / "page.md").write_text("a page\n")
    _git(repo, "init", "-q")
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "one")
    return repo


def test_a_dirty_source_tree_says_so_and_the_simulation_hash_follows_the_simulation_code(tmp_path, monkeypatch):
    repo = _checkout(tmp_path)
    clean = provenance.source_revision(repo)
    assert clean["dirty"] is False and len(clean["commit"]) == 40
    code = provenance.simulation_sources(repo)
    # a results page is not source: still clean, the same simulation code
    (repo / "docs" / "page.md").write_text("edited\n")
    assert provenance.source_revision(repo)["dirty"] is False
    assert provenance.simulation_sources(repo) == code
    (repo / "cpp" / "robot.cpp").write_text("int step() { return 2; }\n")
    assert provenance.source_revision(repo) == {"commit": clean["commit"], "dirty": True}
    assert provenance.simulation_sources(repo)["sha256"] != code["sha256"]
    # a run made from that tree records it dirty
    monkeypatch.setattr(provenance, "source_root", lambda: repo)
    out = tmp_path / "run"
    fast(treatment="random", envs=2, seed=0, population=4, generations=2, out=out)
    (attempt,) = runio.read_provenance(out)
    assert attempt["source"] == {"commit": clean["commit"], "dirty": True}
    assert attempt["simulation_sources"] == provenance.simulation_sources(repo)
    # not from a checkout: no revision, and the installed modules and core are hashed
    assert provenance.source_revision(None) is None
    assert provenance.simulation_sources(None)["basis"] == "installed"


def test_the_study_log_records_each_attempts_provenance(tiny_study):
    study, reference = tiny_study
    log = read_log(reference)
    assert log and all(r["action"] == "started" for r in log)
    for r in log:
        (attempt,) = runio.read_provenance(reference / "runs" / r["run"])
        assert r["provenance"] == attempt


def test_study_status_warns_when_the_runs_simulation_code_differs(tiny_study, tmp_path):
    study, reference = tiny_study
    work = tmp_path / "study"
    shutil.copytree(reference, work)
    assert read_progress(work).warnings == ()
    # one run made by other simulation code (its recorded hash changed), one by an unknown code
    path = work / "runs" / "dc-E2-seed1" / runio.PROVENANCE
    record = json.loads(path.read_text())
    record["attempts"][0]["simulation_sources"]["sha256"] = "f" * 64
    path.write_text(json.dumps(record))
    (work / "runs" / "control-E2-seed0" / runio.PROVENANCE).unlink()
    (warning,) = read_progress(work).warnings
    assert "2 versions of the simulation code" in warning and "ffffffffffff" in warning
    assert "in 1 run: dc-E2-seed1" in warning and "in 4 runs:" in warning
    assert "1 more runs have no provenance.json" in warning
    assert "devcomp.replay RUN_DIR" in warning  # how to check whether they simulate alike
    # another commit with the same simulation code is no warning
    record["attempts"][0]["simulation_sources"] = json.loads(
        (work / "runs" / "dc-E2-seed0" / runio.PROVENANCE).read_text()
    )["attempts"][0]["simulation_sources"]
    record["attempts"][0]["source"] = {"commit": "0" * 40, "dirty": False}
    path.write_text(json.dumps(record))
    assert read_progress(work).warnings == ()
