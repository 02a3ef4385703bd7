"""A plain `pip install .` of a clean checkout, in a fresh venv, gives every command (no extras).

Slow (it builds the C++ core from nothing: 71 s here, 54 of them the install), so marked `slow`;
still part of the suite. It tests the committed tree (a `git clone` of this checkout), as CI sees it.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def run(*args, cwd=None, timeout=600, check=True):
    done = subprocess.run(
        [str(a) for a in args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
        env={k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")},
    )
    if check:
        assert done.returncode == 0, f"{args}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(python of a fresh venv where `pip install .` of a clone of this repository ran, the work dir)."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed (apt-get install git)")
    if subprocess.run(["git", "-C", str(REPO), "rev-parse", "--git-dir"], capture_output=True).returncode != 0:
        pytest.skip(f"{REPO} is not a git checkout, so there is no clean tree to clone")
    root = tmp_path_factory.mktemp("install")
    run("git", "clone", "--quiet", REPO, root / "src")
    # the base interpreter, not this venv's (a venv made from a venv would see its packages)
    base = getattr(sys, "_base_executable", sys.executable)
    run(base, "-m", "venv", root / "venv")
    python = root / "venv" / "bin" / "python"
    run(python, "-m", "pip", "install", "--quiet", root / "src", timeout=1200)
    return python, root


@pytest.mark.slow
def test_every_command_works_after_a_plain_install(installed):
    python, root = installed
    # what was installed is the package alone: none of the extras
    listed = run(python, "-m", "pip", "list", "--format=freeze").stdout.lower()
    for extra in ("dask==", "distributed==", "pytest==", "nbclient=="):
        assert extra not in listed, f"{extra} came with a plain install"
    for module in ("devcomp.replay", "devcomp.study", "devcomp.experiment"):
        assert "usage:" in run(python, "-m", module, "--help").stdout
    work = root / "work"
    work.mkdir()
    run(
        python,
        "-m",
        "devcomp.experiment",
        "--treatment",
        "dc",
        "--envs",
        "2",
        "--population",
        "4",
        "--generations",
        "4",
        "--steps",
        "50",
        "--quiet",
        "--out",
        "runs/dc",
        cwd=work,
    )
    replayed = run(python, "-m", "devcomp.replay", "runs/dc", "--html", "--every", "10", cwd=work)
    assert "= recorded" in replayed.stdout
    for name in ("trajectories.png", "walk-front.gif", "walk-front.html", "replay.json"):
        assert (work / "runs" / "dc" / "replay" / name).is_file(), name
    run(
        python, "-m", "devcomp.study", "run", "--preset", "tiny", "--steps", "20", "--quiet", "--out", "study", cwd=work
    )
    run(python, "-m", "devcomp.study", "analyze", "study", "--resamples", "200", cwd=work)
    assert (work / "study" / "report" / "report.md").is_file()
    # what the tutorial notebook imports (Jupyter brings IPython)
    run(
        python,
        "-c",
        "import numpy, matplotlib.figure, plotly; import devcomp; from devcomp import evolution, replay, viz, web",
        cwd=work,
    )
    # without the cluster extra, Dask is one line naming it
    for target in (["--dask", "local"], ["--slurm", "1"]):
        done = run(
            python,
            "-m",
            "devcomp.study",
            "run",
            "--preset",
            "tiny",
            "--steps",
            "20",
            "--out",
            "s2",
            *target,
            cwd=work,
            check=False,
        )
        assert done.returncode == 2 and done.stderr.strip().count("\n") == 0, done.stderr
        assert "pip install 'devcomp[cluster]'" in done.stderr
