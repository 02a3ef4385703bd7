"""`python -m build` of a clean checkout makes an sdist and a wheel; `auditwheel repair` puts the
wheel's shared libraries (Debian's libode and libccd) inside it under a manylinux tag; a fresh venv
with that wheel (and no extras) has a working devcomp and every command, and with the system's
libode and libccd hidden it still imports and gives the golden runs to the byte.

`python -m build` builds the sdist first and then the wheel from the unpacked sdist, not from the
checkout, so the wheel installed here proves the sdist complete; installing the sdist itself
would compile the core a second time for nothing. The repaired wheel is the built one with the
libraries copied in and the core's RPATH set, so one venv serves both the commands and the
hidden-library check. Slow, so marked `slow`, still part of the suite: 356 s on 2 cores at a load
average of 9-10 from other work (167 s the clone and `python -m build`, the one compile of the
core; 105 s the repair, about 4 s of it, and the venv with the dependencies; 77 s the commands; 6 s
the repaired wheel's own two tests). It tests the committed tree (a `git clone` of this checkout),
as CI sees it.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

from devcomp import runio

REPO = Path(__file__).resolve().parents[2]
#: the golden runs of tests/py/test_golden.py: the four treatments at E = 2, seed 3
GOLDEN = REPO / "tests" / "py" / "data" / "runs-v0.1"


def run(*args, cwd=None, timeout=600, check=True):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    # this venv's executables first: auditwheel runs patchelf from PATH
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    done = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env)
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


def test_ci_runs_exactly_the_readme_test_command():
    readme = (REPO / "README.md").read_text()
    first_block = re.search(r"^```bash\n(.*?)^```", readme, flags=re.M | re.S)
    assert first_block, "README.md has no bash block"
    (command,) = [c.split("#")[0].strip() for c in first_block.group(1).splitlines() if "test" in c.split("#")[0]]
    # .ci/run's commands, past its shell options and the cd to the checkout: the Debian packages
    # of both lists installed, then the README's test command and nothing else
    ci = [line.strip() for line in (REPO / ".ci" / "run").read_text().splitlines()]
    ci = [line for line in ci if line and not line.startswith(("#", "set ", "cd "))]
    assert ci[-1] == command, (ci, command)
    assert all(line.startswith(("export DEBIAN_FRONTEND=", "apt-get ")) for line in ci[:-1]), ci
    installs = " ".join(ci[:-1])
    assert "scripts/debian-packages.txt" in installs and "scripts/debian-packages-test.txt" in installs, ci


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


def shown_tag(shown: str) -> str:
    """The platform tag `auditwheel show` says the wheel's symbol versions allow."""
    match = re.search(r'constrains the platform tag to "([^"]+)"', " ".join(shown.split()))
    assert match, shown
    return match.group(1)


@pytest.fixture(scope="module")
def repaired(built):
    """(the wheel `auditwheel repair` made of the built one, what `auditwheel show` said of the built one)."""
    pytest.importorskip("auditwheel", reason="auditwheel comes with the test extra: pip install -e '.[test]'")
    _, wheel, root = built
    shown = run(sys.executable, "-m", "auditwheel", "show", wheel).stdout
    # the most compatible tag the symbols allow ("auto"), with libode and libccd copied into devcomp.libs/
    run(sys.executable, "-m", "auditwheel", "repair", "--wheel-dir", root / "wheelhouse", wheel)
    (fixed,) = (root / "wheelhouse").glob("*.whl")
    return fixed, shown


@pytest.fixture(scope="module")
def installed(repaired, built):
    """(python of a fresh venv where the repaired wheel, built from the sdist, was installed, the work dir)."""
    wheel, _ = repaired
    root = built[2]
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
    # the console command the wheel installs beside the interpreter: each subcommand is its python -m command
    console = Path(python).parent / "devcomp"
    for command in ("replay", "study", "experiment"):
        assert run(console, command, "--help").stdout == run(python, "-m", f"devcomp.{command}", "--help").stdout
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
    status = run(console, "study", "status", "study", cwd=work).stdout
    assert status == run(python, "-m", "devcomp.study", "status", "study", cwd=work).stdout and "finished" in status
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


@pytest.mark.slow
def test_the_repaired_wheel_carries_libode_and_libccd_under_a_manylinux_tag(built, repaired):
    _, plain, _ = built
    wheel, shown = repaired
    # the build links the system's libraries and so is only linux_x86_64
    assert plain.name.endswith("-linux_x86_64.whl"), plain.name
    assert 'consistent with the following platform tag: "linux_x86_64"' in " ".join(shown.split()), shown
    tag = shown_tag(shown)
    assert re.fullmatch(r"manylinux_2_\d+_x86_64", tag), tag
    assert wheel.name.endswith(f"-{tag}.whl"), (wheel.name, tag)
    # no newer glibc than this machine's
    glibc = tuple(int(x) for x in os.confstr("CS_GNU_LIBC_VERSION").split()[1].split("."))
    assert int(tag.split("_")[2]) <= glibc[1] and glibc[0] == 2, (tag, glibc)
    with zipfile.ZipFile(wheel) as archive:
        names = archive.namelist()
    for lib in ("libode", "libccd"):
        assert any(re.fullmatch(rf"devcomp\.libs/{lib}-[0-9a-f]+\.so[.0-9]*", n) for n in names), (lib, names)
    with zipfile.ZipFile(plain) as archive:
        assert not any(n.startswith("devcomp.libs/") for n in archive.namelist())
    assert f'consistent with the following platform tag: "{tag}"' in " ".join(
        run(sys.executable, "-m", "auditwheel", "show", wheel).stdout.split()
    )


# Run inside the mount namespace, by the venv's python: the system's libraries cannot be loaded by
# name, the four golden runs into argv[1], then which libode and libccd files this process mapped.
GOLDEN_RUNS = """
import ctypes, json, sys
from pathlib import Path
for name in sys.argv[2:]:
    try:
        ctypes.CDLL(name)
    except OSError:
        pass
    else:
        sys.exit(f"{name} still loads: it is not hidden")
import devcomp
from devcomp import evolution
for name in ("control", "dc", "random", "reverse-dc"):
    evolution.run(name, 2, 3, 4, 12, config=devcomp.SimConfig(steps=60), out=Path(sys.argv[1]) / name,
                  selection="truncation", mutation="published")
maps = {line.split()[-1] for line in open("/proc/self/maps") if "libode" in line or "libccd" in line}
print(json.dumps(sorted(maps)))
"""

# Bind-mounts an empty file over each library (private to this mount namespace), checks that the
# built wheel's core cannot load then, and runs GOLDEN_RUNS.
HIDE_AND_RUN = """
set -euo pipefail
empty=$1 python=$2 plain=$3 out=$4 sonames=$5; shift 5
for lib in "$@"; do mount --bind "$empty" "$lib"; done
if "$python" -c 'import ctypes, sys; ctypes.CDLL(sys.argv[1])' "$plain" 2> "$out/plain-core.err"; then
  echo "the built wheel's core loaded with its libraries hidden" >&2
  exit 3
fi
"$python" "$out/golden.py" "$out/runs" $sonames
"""


def system_libraries(core: Path) -> dict[str, Path]:
    """{soname: the file it resolves to} of the core's libode and libccd, as `ldd` finds them."""
    found = {}
    for line in run("ldd", core).stdout.splitlines():
        match = re.match(r"\s*((libode|libccd)\.so\.\d+) => (\S+)", line)
        if match:
            found[match.group(1)] = Path(match.group(3)).resolve()
    assert sorted(s.split(".")[0] for s in found) == ["libccd", "libode"], found
    return found


@pytest.mark.slow
def test_the_repaired_wheel_gives_the_golden_runs_with_the_systems_libode_hidden(built, installed, tmp_path):
    if os.geteuid() != 0:
        pytest.skip("hiding the system's libode takes a mount namespace (unshare -m), so root")
    if shutil.which("unshare") is None or run("unshare", "-m", "true", check=False).returncode != 0:
        pytest.skip("unshare -m does not work here, so the system's libode cannot be hidden")
    _, plain, _ = built
    python, root = installed
    with zipfile.ZipFile(plain) as archive:
        (member,) = [n for n in archive.namelist() if re.fullmatch(r"devcomp/_core\..*\.so", n)]
        core = Path(archive.extract(member, tmp_path / "plain"))
    libraries = system_libraries(core)
    (tmp_path / "empty").touch()
    (tmp_path / "golden.py").write_text(GOLDEN_RUNS)
    done = run(
        "unshare",
        "-m",
        "bash",
        "-c",
        HIDE_AND_RUN,
        "hide",
        tmp_path / "empty",
        python,
        core,
        tmp_path,
        " ".join(libraries),
        *libraries.values(),
        timeout=900,
    )
    # the hiding works: the build's own core finds an empty file where a library was
    refused = (tmp_path / "plain-core.err").read_text()
    assert "libode" in refused or "libccd" in refused, refused
    # the repaired core mapped the copies in the venv's devcomp.libs/, and no other libode or libccd
    mapped = [Path(p) for p in json.loads(done.stdout.splitlines()[-1])]
    libs = root / "venv" / "lib"
    assert sorted(p.name.split("-")[0] for p in mapped) == ["libccd", "libode"], mapped
    assert all(p.parent.name == "devcomp.libs" and p.is_relative_to(libs) for p in mapped), mapped
    # the golden runs, byte for byte (config.json apart from the versions of numpy and the like), as
    # test_golden.py compares them: the run's lock and provenance.json are not result files
    for name in ("control", "dc", "random", "reverse-dc"):
        golden, ours = GOLDEN / f"{name}-E2-seed3", tmp_path / "runs" / name
        made = sorted(p.name for p in ours.iterdir() if p.name not in (runio.LOCK, runio.PROVENANCE))
        assert made == sorted(p.name for p in golden.iterdir()), name
        for path in golden.iterdir():
            mine = (ours / path.name).read_bytes()
            if path.name == runio.CONFIG:
                strip = lambda b: {k: v for k, v in json.loads(b).items() if not k.endswith("_version")}
                assert strip(mine) == strip(path.read_bytes()), name
            else:
                assert mine == path.read_bytes(), (name, path.name)
