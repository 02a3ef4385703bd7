"""The files of a run directory by name, and how bytes reach them: atomic writes, and the NPZ and
JSON encodings whose bytes depend only on their contents.

Every file is written to a temporary name in the same directory, fsynced and
renamed over the old one, so an interrupted run never leaves a half-written
file; a SIGINT or SIGTERM that arrives during a write or an archive's encoding is raised when it
ends (devcomp.interrupt.writing). NPZ archives are written with fixed zip timestamps and JSON with a fixed
key order, so the same run gives the same bytes. Reads check what they read and
fail as a `RunDirError` naming the file.
"""

from __future__ import annotations

import io
import json
import os
import secrets
import shutil
import zipfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..interrupt import writing
from .errors import RunDirError, WriteError

CONFIG = "config.json"
TABLE = "generations.csv"
CHAMPION = "champion.npz"
CHECKPOINT = "checkpoint.npz"
CHAMPIONS = "champions.npz"  # every generation's champion genome
RESULT_FILES = (CONFIG, TABLE, CHAMPION, CHECKPOINT, CHAMPIONS)
LOCK = ".lock"  # empty; held (flock) by the one process writing the run. Not a result.

# zip's earliest representable time: a constant, so archives do not depend on the clock
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)


def existing_results(run_dir: Path) -> list:
    return [name for name in RESULT_FILES if (Path(run_dir) / name).exists()]


def _temporary(path: Path) -> Path:
    # pid and a random suffix: two processes writing the same name never share a temporary
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")


def atomic_write(path: Path, data: bytes) -> None:
    with writing():
        _atomic_write(Path(path), data)


def _atomic_write(path: Path, data: bytes) -> None:
    tmp = _temporary(path)
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        # make the rename itself durable
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            # the old file, if any, is still whole: only the temporary is gone
            raise WriteError(path, exc) from exc
        raise


def atomic_write_with(path: Path, write: Callable[[Path], object]) -> Path:
    """`write(temporary)` for a writer that takes a file name (an animation's), then renamed over
    `path` as `atomic_write` does: `path` is whole or absent. The temporary keeps `path`'s suffix,
    which such writers read the format from; a failure, or a signal, removes it."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}-{secrets.token_hex(4)}{path.suffix}")
    try:
        write(tmp)
        with writing():
            os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise WriteError(path, exc) from exc
        raise
    return path


@contextmanager
def output_dir(out: Path) -> Iterator[Path]:
    """A command's output directory, whole or absent: `out` (and its missing parents) created on
    entry; if the body raises, every entry it added to `out` and every directory it created are
    removed again, so a failed or refused command leaves nothing (files it replaced stay, whole)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise RunDirError(f"{out}: exists and is not a directory")
    made = [p for p in [out, *out.parents] if not p.exists()]
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise WriteError(Path(exc.filename or out), exc, "create") from None
    before = set(os.listdir(out))
    try:
        yield out
    except BaseException:
        take_back(out, before, made)
        raise


def take_back(out: Path, before: set[str], made: Iterable[Path]) -> None:
    """Remove what a failed command added to `out` (entries not in `before`) and the directories
    it created (`made`, deepest first, each only if empty)."""
    try:
        added = set(os.listdir(out)) - before
    except OSError:
        added = set()
    for name in added:
        path = Path(out) / name
        try:
            shutil.rmtree(path) if path.is_dir() and not path.is_symlink() else path.unlink()
        except OSError:
            pass
    for p in made:
        try:
            p.rmdir()
        except OSError:
            return


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """An .npz archive (readable by numpy.load) whose bytes depend only on the arrays."""
    buffer = io.BytesIO()
    # a signal inside zipfile's writer would leave it open, and its close then fails
    with writing(), zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as archive:
        for name, value in arrays.items():
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)
            info = zipfile.ZipInfo(name + ".npy", date_time=_ZIP_EPOCH)
            info.external_attr = 0o644 << 16
            archive.writestr(info, member.getvalue())
    return buffer.getvalue()


def read_npz(path: Path, required: Iterable[str]) -> dict[str, np.ndarray]:
    """Every array of the archive, checked: a damaged or incomplete file is a RunDirError."""
    path = Path(path)
    if not path.is_file():
        raise RunDirError(f"{path}: no such file")
    try:
        # our own handle, so a failing np.load cannot leak it
        with open(path, "rb") as f, np.load(f, allow_pickle=False) as archive:
            # reading every member checks its zip CRC, so flipped bytes are caught here
            arrays = {name: archive[name] for name in archive.files}
    except Exception as exc:  # zipfile, numpy and OS errors all mean the same thing here
        raise RunDirError(f"{path}: corrupt or truncated ({type(exc).__name__}: {exc})") from None
    missing = [name for name in required if name not in arrays]
    if missing:
        raise RunDirError(f"{path}: corrupt or not a devcomp file: missing {', '.join(missing)}")
    return arrays


def json_bytes(value) -> bytes:
    return (json.dumps(value, indent=2, allow_nan=False) + "\n").encode()


def read_json(path: Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise RunDirError(f"{path}: no such file")
    try:
        value = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RunDirError(f"{path}: corrupt or truncated ({exc})") from None
    if not isinstance(value, dict):
        raise RunDirError(f"{path}: expected a JSON object")
    return value
