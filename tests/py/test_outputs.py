"""Every command's output is whole or absent (issue 36, rule 5).

A file a command writes reaches its name whole (the run files' atomic rule, runio.atomic_write), and
what a failed or refused command made is taken back: replay's pictures on a full disk, a report
that fails half-way, and the jobs' log directory of a --slurm study that Slurm refuses.
"""

import os
import time

import pytest

import devcomp
from devcomp import evolution
from devcomp.cli import replay as replay_cli, study as study_cli
from devcomp.report import write as report_write


def files_below(root):
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_a_replay_onto_a_full_disk_leaves_no_truncated_picture(tmpfs, tmp_path, capsys, tree):
    run = tmp_path / "run"
    evolution.run("dc", 2, 0, 4, 4, config=devcomp.SimConfig(steps=60), out=run)
    before = tree(run)
    disk = tmpfs("160k")  # trajectories.png (about 70 kB) fits, the next picture (about 150 kB) does not
    (disk / "kept").write_bytes(b"k" * 4096)  # the user's own file beside it stays
    out = disk / "pictures"
    assert replay_cli.main([str(run), "--out", str(out), "--no-animation"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "No space left on device" in err, err
    assert files_below(disk) == ["kept"]  # no picture cut short, no temporary, no empty directory
    assert tree(run) == before
    # into a directory of the user's: what was there stays, nothing of the failed replay is added
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert replay_cli.main([str(run), "--out", str(out), "--no-animation"]) == 2
    assert files_below(out) == ["notes.txt"]


def test_a_report_that_fails_half_way_is_taken_back(tiny_study, tmp_path, capsys, monkeypatch):
    _, study_dir = tiny_study

    def fails(self):
        raise ValueError("the figure could not be drawn")

    monkeypatch.setattr(report_write.Figures, "compression", fails)
    out = tmp_path / "deep" / "report"
    assert study_cli.main(["analyze", str(study_dir), "--resamples", "100", "--out", str(out)]) == 2
    assert "the figure could not be drawn" in capsys.readouterr().err
    assert not (tmp_path / "deep").exists()  # neither the report nor the directory above it
    out.mkdir(parents=True)
    (out / "notes.txt").write_text("mine")
    assert study_cli.main(["analyze", str(study_dir), "--resamples", "100", "--out", str(out)]) == 2
    assert files_below(out) == ["notes.txt"]


@pytest.mark.parametrize("logs", [None, "elsewhere/logs"], ids=["jobs", "slurm-log-directory"])
def test_a_slurm_study_that_slurm_refuses_leaves_no_job_directory(tmp_path, capsys, monkeypatch, logs):
    pytest.importorskip("dask_jobqueue", reason="dask-jobqueue is the cluster extra")
    fake = tmp_path / "bin" / "sbatch"
    fake.parent.mkdir()
    fake.write_text("#!/bin/sh\necho 'sbatch: error: invalid partition specified: nowhere' >&2; exit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
    argv = ["run", "--preset", "tiny", "--steps", "20", "--quiet", "--out", str(tmp_path / "s"), "--slurm", "1"]
    if logs is not None:
        argv += ["--slurm-log-directory", str(tmp_path / logs)]
    started = time.monotonic()
    assert study_cli.main([*argv, "--connect-timeout", "1"]) == 2
    assert time.monotonic() - started < 10
    assert "--slurm: Slurm would not take the job" in capsys.readouterr().err
    assert files_below(tmp_path) == ["bin", "bin/sbatch"]  # no study directory, no jobs/, no logs
