"""`python -m build` of a clean checkout makes an sdist and a wheel; a fresh venv with that wheel
(and no extras) has a working devcomp and every command.

`python -m build` builds the sdist first and then the wheel from the unpacked sdist, not from the
checkout, so the wheel installed here proves the sdist complete; installing the sdist itself
would compile the core a second time for nothing. Slow, so marked `slow`, still part of the
suite: 205 s on 2 cores busy with other work (54 s `python -m build`, the one compile of the
core; 83 s the venv and the install of the dependencies; 65 s the commands). It tests the
committed tree (a `git clone` of this checkout), as CI sees it.
"""

import os
import re
import shutil
import subprocess
import sys
import tarfile
import zipfile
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


def project_version() -> str:
    """The version in pyproject.toml, the one place it is written (read without tomllib, for 3.10)."""
    match = re.search(r'^version = "([^"]+)"$', (REPO / "pyproject.toml").read_text(), re.MULTILINE)
    assert match, "pyproject.toml has no version line"
    return match.group(1)


def test_the_citation_names_the_software_its_version_and_the_paper():
    yaml = pytest.importorskip("yaml")
    citation = yaml.safe_load((REPO / "CITATION.cff").read_text())
    assert citation["cff-version"] == "1.2.0"
    assert (citation["title"], citation["version"], citation["license"]) == ("devcomp", project_version(), "MIT")
    (paper,) = citation["references"]
    assert paper["doi"] == "10.1145/3205455.3205615" and paper["year"] == 2018
    assert [a["family-names"] for a in paper["authors"]] == ["Beaulieu", "Kriegman", "Bongard"]
    assert "MIT License" in (REPO / "LICENSE").read_text()


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """(sdist, wheel, work dir): what `python -m build` made of a clone of this repository."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed (apt-get install git)")
    if subprocess.run(["git", "-C", str(REPO), "rev-parse", "--git-dir"], capture_output=True).returncode != 0:
        pytest.skip(f"{REPO} is not a git checkout, so there is no clean tree to clone")
    pytest.importorskip("build", reason="python -m build comes with the test extra: pip install -e '.[test]'")
    root = tmp_path_factory.mktemp("install")
    run("git", "clone", "--quiet", REPO, root / "src")
    run(sys.executable, "-m", "build", "--outdir", root / "dist", root / "src", timeout=1200)
    (sdist,) = (root / "dist").glob("*.tar.gz")
    (wheel,) = (root / "dist").glob("*.whl")
    return sdist, wheel, root


@pytest.fixture(scope="module")
def installed(built):
    """(python of a fresh venv where the wheel built from the sdist was installed, the work dir)."""
    _, wheel, root = built
    # the base interpreter, not this venv's (a venv made from a venv would see its packages)
    base = getattr(sys, "_base_executable", sys.executable)
    run(base, "-m", "venv", root / "venv")
    python = root / "venv" / "bin" / "python"
    run(python, "-m", "pip", "install", "--quiet", wheel, timeout=1200)
    return python, root


@pytest.mark.slow
def test_the_sdist_and_the_wheel_hold_what_they_should(built):
    sdist, wheel, _ = built
    top = f"devcomp-{project_version()}"
    assert sdist.name == f"{top}.tar.gz"
    with tarfile.open(sdist) as archive:
        names = set(archive.getnames())
    for path in ("LICENSE", "CITATION.cff", "README.md", "pyproject.toml", "CMakeLists.txt", "python/src/_core.cpp"):
        assert f"{top}/{path}" in names, path
    assert any(n.startswith(f"{top}/cpp/devcomp/") for n in names)
    assert not any(n.startswith(f"{top}/docs/results/") for n in names), "the study results are not source"
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
    assert any(re.fullmatch(r"devcomp/_core\..*\.so", n) for n in names), "the wheel has no compiled core"
    assert any(n.startswith(f"{top}.dist-info/") and n.endswith("/LICENSE") for n in names), "no LICENSE"


@pytest.mark.slow
def test_every_command_works_after_a_plain_install(installed):
    python, root = installed
    # the installed package, not the checkout, runs a simulation
    where = run(
        python, "-c", "import numpy, devcomp; print(devcomp.__file__, devcomp.evaluate(numpy.zeros((5, 8))).fitness)"
    )
    assert str(root / "venv") in where.stdout.split()[0], where.stdout
    # what was installed is the package alone: none of the extras
    listed = run(python, "-m", "pip", "list", "--format=freeze").stdout.lower()
    for extra in ("dask==", "distributed==", "pytest==", "nbclient==", "gymnasium==", "mujoco=="):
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
