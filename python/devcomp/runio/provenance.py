"""provenance.json: what code, on what machine, made each attempt at a run.

One record per attempt (`started`, then one per `resumed`), appended, never rewritten: the devcomp
version; the source's git commit and whether it was dirty, when run from a checkout; a hash of the
simulation code; the versions of Python, numpy, scipy, ODE and, where imported, MuJoCo and
Gymnasium; the machine (platform, CPU model, cores, host) and the attempt's start time.

It is not a result file (`RESULT_FILES`): the results of a run do not depend on it, config.json
keeps its bytes, and a run without it loads, resumes and analyses as any other. Two equal runs
differ here (its times and attempts), so comparisons of run files leave it out.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import os
import platform
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy

from .._version import __version__
from .files import atomic_write, json_bytes

PROVENANCE = "provenance.json"
PROVENANCE_FORMAT = "devcomp-provenance-1"

#: The simulation code, whose hash says whether two runs simulate alike: the native core and the
#: Python modules that simulate and evolve. Paths from the source root (a checkout).
SIMULATION_SOURCES = (
    "cpp",
    "python/src",
    "python/devcomp/sim.py",
    "python/devcomp/tasks",
    "python/devcomp/treatments.py",
    "python/devcomp/selection.py",
    "python/devcomp/mutation.py",
    "python/devcomp/evolution/engine.py",
)
#: What makes a checkout dirty: changed or untracked files under these (results folders are not source).
SOURCE_PATHS = ("cpp", "python", "CMakeLists.txt", "pyproject.toml")

_PACKAGE = Path(__file__).resolve().parents[1]  # .../devcomp


def source_root() -> Path | None:
    """The checkout this devcomp is imported from (an editable install), or None (an installed wheel)."""
    root = _PACKAGE.parents[1]
    if (root / "cpp").is_dir() and (root / ".git").exists() and (root / "python" / "devcomp") == _PACKAGE:
        return root
    return None


def _files(paths) -> list[Path]:
    out: list[Path] = []
    for p in paths:
        if p.is_dir():
            out += [f for f in p.rglob("*") if f.is_file() and "__pycache__" not in f.parts]
        elif p.is_file():
            out.append(p)
    return out


def _digest(files: list[Path], base: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(files, key=lambda f: f.relative_to(base).as_posix()):
        data = f.read_bytes()
        h.update(f"{f.relative_to(base).as_posix()}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()


def simulation_sources(root: Path | None = None) -> dict:
    """{"sha256", "basis"}: the hash of the simulation code. From a checkout ("source"): the files
    of SIMULATION_SOURCES; installed ("installed"): the same Python modules and the compiled core.
    Equal hashes of one basis: the same simulation code."""
    if root is not None:
        return {"sha256": _digest(_files([root / p for p in SIMULATION_SOURCES]), root), "basis": "source"}
    python = [_PACKAGE.parent / p.removeprefix("python/") for p in SIMULATION_SOURCES if p.startswith("python/devcomp")]
    core = list(_PACKAGE.glob("_core*.so")) + list(_PACKAGE.glob("_core*.pyd"))
    files = [f for f in _files(python) if f.suffix == ".py"] + core
    return {"sha256": _digest(files, _PACKAGE.parent), "basis": "installed"}


def _git(root: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout


def source_revision(root: Path | None) -> dict | None:
    """{"commit", "dirty"} of a checkout (dirty: SOURCE_PATHS differ from the commit, changed or
    untracked), None when not run from one or git cannot tell."""
    if root is None:
        return None
    commit = _git(root, "rev-parse", "HEAD")
    status = _git(root, "status", "--porcelain", "--untracked-files=normal", "--", *SOURCE_PATHS)
    if commit is None or status is None:
        return None
    return {"commit": commit.strip(), "dirty": bool(status.strip())}


def _ode_version() -> str | None:
    """ODE's version from pkg-config, else the name of the libode the compiled core has loaded."""
    try:
        done = subprocess.run(["pkg-config", "--modversion", "ode"], capture_output=True, text=True, timeout=10)
        if done.returncode == 0 and done.stdout.strip():
            return done.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                if "libode" in line:
                    return os.path.basename(os.path.realpath(line.split()[-1]))
    except OSError:
        pass
    return None


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _versions() -> dict:
    versions = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "ode": _ode_version(),
    }
    # where used: a MuJoCo task imports them
    for name in ("mujoco", "gymnasium"):
        if name in sys.modules:
            try:
                versions[name] = importlib.metadata.version(name)
            except importlib.metadata.PackageNotFoundError:
                versions[name] = getattr(sys.modules[name], "__version__", None)
    return versions


def attempt(action: str) -> dict:
    """The record of one attempt at a run, `action` "started" or "resumed", made now."""
    root = source_root()
    return {
        "action": action,
        "started_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "devcomp_version": __version__,
        "source": source_revision(root),
        "simulation_sources": simulation_sources(root),
        "versions": _versions(),
        "machine": {
            "platform": platform.platform(),
            "cpu": _cpu_model(),
            "cores": os.cpu_count(),
            "host": socket.gethostname(),
        },
    }


def read_provenance(run_dir) -> list[dict]:
    """The attempts recorded in `run_dir`, oldest first; [] when it has no provenance.json or an
    unreadable one (provenance tells, it never stops a run)."""
    path = Path(run_dir) / PROVENANCE
    try:
        value = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return []
    attempts = value.get("attempts") if isinstance(value, dict) else None
    return [a for a in attempts if isinstance(a, dict)] if isinstance(attempts, list) else []


def append_attempt(run_dir, record: dict) -> dict:
    """Add `record` to `run_dir`'s provenance.json (made if absent; an unreadable one is replaced
    by the attempts it could still give, none) and return it."""
    attempts = read_provenance(run_dir) + [record]
    atomic_write(Path(run_dir) / PROVENANCE, json_bytes({"format": PROVENANCE_FORMAT, "attempts": attempts}))
    return record
