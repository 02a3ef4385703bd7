"""Settings that cannot apply are refused when a run or study is made, a study resumes with what it
was started with and never shrinks silently, a refused command leaves no trace, and a hand-edited
config.json value is refused, not coerced (issue 24, rules 2, 5, 6 and 7; docs/failures.md)."""

import json
import shutil

import pytest

import devcomp
from devcomp import cluster, evolution, runio, study
from devcomp.cli import experiment, study as study_cli
from devcomp.study import Study, load_study, run_study

TINY = ["--population", "4", "--generations", "4", "--steps", "10", "--quiet"]
SIM = devcomp.SimConfig(steps=10)


def one_error_line(capsys, main, argv) -> str:
    """Run a command line in-process: it must exit 2 with one error line, no traceback."""
    try:
        code = main(argv)
    except SystemExit as exit_:
        code = exit_.code
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    return err.strip().splitlines()[-1]


@pytest.fixture
def in_process(monkeypatch):
    # study_cli.main installs SIGINT/SIGTERM handlers for its own process; not in pytest's
    monkeypatch.setattr(study_cli, "interrupt_on_signals", lambda: None)


# ---------------------------------------------------------------- rule 2: refused, never reinterpreted


@pytest.mark.parametrize(
    "flags,named",
    [
        (["--treatment", "dc", "--schedule", "timed"], "treatment dc has no timing sheet"),
        (["--treatment", "reverse-dc", "--schedule", "timed"], "treatment reverse-dc has no timing sheet"),
        (["--treatment", "dc-timed", "--schedule", "linear"], "dc-timed fixes SimConfig.schedule = 'timed'"),
        (["--treatment", "dc-step", "--schedule", "step", "--onset", "0.3"], "dc-step fixes SimConfig.onset = 0.5"),
        (["--treatment", "dc-step", "--schedule", "sigmoid"], "dc-step fixes SimConfig.schedule = 'step'"),
    ],
)
def test_experiment_refuses_a_schedule_its_treatment_cannot_run(tmp_path, capsys, flags, named):
    out = tmp_path / "run"
    assert named in one_error_line(capsys, experiment.main, [*flags, *TINY, "--out", str(out)])
    assert not out.exists()


def test_a_schedule_without_effect_is_allowed_and_the_api_checks_like_the_command(tmp_path):
    # control has no developing simulation: schedule studies use it as their baseline
    assert experiment.main(["--treatment", "control", "--schedule", "step", *TINY, "--out", str(tmp_path / "c")]) == 0
    with pytest.raises(ValueError, match="treatment dc has no timing sheet"):
        evolution.run("dc", 1, 0, 4, 4, config=devcomp.SimConfig(steps=10, schedule="timed"), out=tmp_path / "d")
    assert not (tmp_path / "d").exists()


def test_experiment_resume_refuses_a_schedule_flag_that_is_not_the_runs(tmp_path, capsys):
    out = tmp_path / "run"
    evolution.run("dc", 1, 0, 4, 8, config=SIM, out=out, stop_after=1)
    before = (out / runio.CONFIG).read_bytes()
    line = one_error_line(capsys, experiment.main, ["--resume", str(out), "--schedule", "step", "--quiet"])
    assert "argument --schedule: step contradicts the run being resumed (linear" in line
    assert (out / runio.CONFIG).read_bytes() == before


@pytest.mark.parametrize(
    "flags,named",
    [
        (["--treatments", "dc", "control", "--schedule", "timed"], "treatment dc has no timing sheet"),
        (["--treatments", "dc-timed", "control", "--schedule", "linear"], "dc-timed fixes SimConfig.schedule"),
        (["--treatments", "dc", "--slurm-cores", "4"], "--slurm-cores only apply with --slurm JOBS"),
        (["--treatments", "dc", "--dask", "tcp://127.0.0.1:1", "--workers", "2"], "--workers sets the processes"),
    ],
)
def test_study_run_refuses_flags_that_cannot_apply(tmp_path, capsys, in_process, flags, named):
    out = tmp_path / "s"
    argv = ["run", *flags, "--envs", "1", "--seeds", "1", *TINY, "--out", str(out)]
    assert named in one_error_line(capsys, study_cli.main, argv)
    assert not out.exists()


def test_study_compare_refuses_a_study_given_twice(tiny_study, tmp_path, capsys):
    _, reference = tiny_study
    argv = ["compare", str(reference), str(reference / "runs" / ".."), "--out", str(tmp_path / "c")]
    assert "is given twice" in one_error_line(capsys, study_cli.main, argv)
    assert not (tmp_path / "c").exists()


def test_a_study_made_before_the_checks_still_loads_and_resumes(tmp_path):
    """A dc study with schedule 'timed' (what `study run --schedule timed` made before): its cells
    are checked when it is made or grown, never when it is read, so it still loads and resumes."""
    old = Study(("dc", "control"), (1,), (0,), population=4, generations=4, sim=SIM)
    old = Study(**{**old.__dict__, "sim": devcomp.SimConfig(steps=10, schedule="timed")})
    (tmp_path / "runs").mkdir()
    (tmp_path / "study.json").write_bytes(runio.json_bytes(old.to_dict()))
    assert load_study(tmp_path) == old
    assert study.read_progress(tmp_path).statuses  # study status reads it
    with pytest.raises(ValueError, match="no timing sheet"):  # but a grown grid's new cells are checked
        run_study(Study(**{**old.__dict__, "envs": (1, 2)}), tmp_path)
    assert load_study(tmp_path) == old


# ---------------------------------------------------------------- rule 5: resumed as started, never shrunk


def test_a_study_keeps_its_checkpoint_every(tmp_path, tree):
    small = Study(("control",), (1,), (0,), population=4, generations=4, sim=SIM)
    run_study(small, tmp_path / "s", workers=1, checkpoint_every=3)
    assert json.loads((tmp_path / "s" / "study.json").read_text())["checkpoint_every"] == 3
    # continued with the command it prints (no --checkpoint-every): the new runs checkpoint as it started
    grown = Study(**{**small.__dict__, "seeds": (0, 1)})
    assert not run_study(grown, tmp_path / "s", workers=1).failed
    alone = tmp_path / "alone"
    evolution.run("control", 1, 1, 4, 4, config=SIM, out=alone, checkpoint_every=3)
    assert tree(alone) == tree(tmp_path / "s" / "runs" / "control-E1-seed1")
    with pytest.raises(runio.RunDirError, match="checkpoints every 3 generations, not 5"):
        run_study(grown, tmp_path / "s", checkpoint_every=5)


def test_a_study_json_without_checkpoint_every_accepts_one(tiny_study, tmp_path):
    """population.sh passes --checkpoint-every 2 to studies made before study.json recorded it."""
    tiny, reference = tiny_study
    work = tmp_path / "s"
    shutil.copytree(reference, work)
    assert "checkpoint_every" not in json.loads((work / "study.json").read_text())
    summary = run_study(tiny, work, checkpoint_every=2)
    assert not summary.failed and {r["action"] for r in summary.done} == {"skipped"}
    assert load_study(work).checkpoint_every == 2


def test_paper_table_grids_grow_and_a_shrink_is_refused_naming_the_cells(tmp_path, capsys, in_process):
    """docs/results/studies/paper-table.sh's phases, at a tiny size: 3 treatments x 5 seeds, then
    the preset's 4 treatments (reverse DC added) at the same seeds, then its whole grid of 10 seeds;
    the first phase again would drop cells."""
    out = tmp_path / "table"
    base = ["run", "--out", str(out), "--checkpoint-every", "2", "--preset", "table-e34", "--envs", "1"]
    base += ["--population", "4", "--generations", "2", "--steps", "10", "--workers", "1", "--quiet"]
    three = ["--treatments", "dc", "control", "random"]
    phases = [three + ["--seeds", "2"], ["--seeds", "2"], ["--seeds", "3"]]
    for phase, cells in zip(phases, (3 * 2, 4 * 2, 4 * 3)):
        assert study_cli.main(base + phase) == 0
        assert len(load_study(out).cells()) == cells
    assert len(load_study(out).cells()) == 4 * 3
    before = (out / "study.json").read_bytes()
    line = one_error_line(capsys, study_cli.main, base + phases[0])
    assert "would leave out 6 of the study's runs" in line
    for name in ("reverse-dc-E1-seed0", "dc-E1-seed2", "control-E1-seed2"):
        assert name in line
    assert (out / "study.json").read_bytes() == before
    # a smaller budget would drop generations: refused too; a larger one grows the runs
    grid = load_study(out)
    study.model.check_growth(grid, Study(**{**grid.__dict__, "generations": 8}))
    with pytest.raises(ValueError, match="generations 2 there, 1 here"):
        study.model.check_growth(grid, Study(**{**grid.__dict__, "treatments": ("control",), "generations": 1}))


# ---------------------------------------------------------------- rule 6: a refused command leaves no trace


def test_a_refused_adopt_from_leaves_no_trace(tiny_study, tmp_path):
    tiny, reference = tiny_study
    other = Study(**{**tiny.__dict__, "population": 5})
    fresh = tmp_path / "fresh"
    with pytest.raises(runio.RunDirError, match="none can be adopted"):
        run_study(other, fresh, adopt_from=(reference,))
    assert not fresh.exists()
    # a directory made beforehand (population.sh's mkdir and study.log) is left as it was
    made = tmp_path / "made"
    made.mkdir()
    (made / "study.log").write_text("earlier\n")
    with pytest.raises(runio.RunDirError, match="none can be adopted"):
        run_study(other, made, adopt_from=(reference,))
    assert sorted(p.name for p in made.iterdir()) == ["study.log"]


def test_a_failed_cluster_connection_takes_back_adopted_runs_and_study_json(tiny_study, tmp_path):
    tiny, reference = tiny_study
    work = tmp_path / "s"
    grown = Study(**{**tiny.__dict__, "seeds": (0, 1, 2, 3)})  # 6 runs to adopt, 2 to run on the cluster
    with pytest.raises(cluster.ClusterError, match="missing-scheduler"):
        run_study(grown, work, adopt_from=(reference,), dask=str(tmp_path / "missing-scheduler.json"))
    assert not work.exists()
    # an existing study keeps its study.json, log and runs exactly
    shutil.copytree(reference, work)
    before = {p.relative_to(work): p.read_bytes() for p in work.rglob("*") if p.is_file()}
    with pytest.raises(cluster.ClusterError, match="missing-scheduler"):
        run_study(grown, work, dask=str(tmp_path / "missing-scheduler.json"))
    assert {p.relative_to(work): p.read_bytes() for p in work.rglob("*") if p.is_file()} == before


# ---------------------------------------------------------------- rule 7: hand-edited, refused


@pytest.mark.parametrize("edited", [0, True, 2.7, "3"])
def test_a_hand_edited_checkpoint_every_is_refused_not_coerced(tmp_path, capsys, edited):
    out = tmp_path / "run"
    evolution.run("control", 1, 0, 4, 8, config=SIM, out=out, stop_after=1, checkpoint_every=3)
    config = json.loads((out / runio.CONFIG).read_text())
    (out / runio.CONFIG).write_text(json.dumps({**config, "checkpoint_every": edited}))
    before = (out / runio.CONFIG).read_bytes()
    refused = f"checkpoint_every must be a positive integer, got {json.dumps(edited)}"
    with pytest.raises(runio.RunDirError, match=refused):
        evolution.resume(out)
    line = one_error_line(capsys, experiment.main, ["--resume", str(out), "--quiet"])
    assert "checkpoint_every must be a positive integer" in line
    assert (out / runio.CONFIG).read_bytes() == before


@pytest.mark.parametrize(
    "edit,named",
    [
        ({"checkpoint_every": True}, "checkpoint_every must be a positive integer, got True"),
        ({"checkpoint_every": 2.7}, "checkpoint_every must be a positive integer, got 2.7"),
        ({"seeds": [0, 1.5]}, "seeds must be non-negative integers, got [0, 1.5]"),
        ({"reuse": "yes"}, "reuse must be true or false, got 'yes'"),
    ],
)
def test_a_hand_edited_study_json_is_refused_not_coerced(tiny_study, tmp_path, edit, named):
    _, reference = tiny_study
    (tmp_path / "study.json").write_text(json.dumps({**json.loads((reference / "study.json").read_text()), **edit}))
    with pytest.raises(runio.RunDirError, match="not a usable study definition") as refused:
        load_study(tmp_path)
    assert named in str(refused.value)
