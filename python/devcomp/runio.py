"""Files of a run directory: atomic, byte-reproducible writes and checked reads.

Every file is written to a temporary name in the same directory, fsynced and
renamed over the old one, so an interrupted run never leaves a half-written
file. NPZ archives are written with fixed zip timestamps and JSON with a fixed
key order, so the same run gives the same bytes.
"""
from __future__ import annotations

import io
import json
import os
import zipfile
from pathlib import Path
from typing import Dict, Iterable

import numpy as np

CONFIG = "config.json"
TABLE = "generations.csv"
CHAMPION = "champion.npz"
CHECKPOINT = "checkpoint.npz"
CHAMPIONS = "champions.npz"  # every generation's champion genome
RESULT_FILES = (CONFIG, TABLE, CHAMPION, CHECKPOINT, CHAMPIONS)

# zip's earliest representable time: a constant, so archives do not depend on the clock
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)


class RunDirError(Exception):
    """A run directory or one of its files cannot be used; the message names the file."""


def atomic_write(path: Path, data: bytes) -> None:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    # make the rename itself durable
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def npz_bytes(arrays: Dict[str, np.ndarray]) -> bytes:
    """An .npz archive (readable by numpy.load) whose bytes depend only on the arrays."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as archive:
        for name, value in arrays.items():
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)
            info = zipfile.ZipInfo(name + ".npy", date_time=_ZIP_EPOCH)
            info.external_attr = 0o644 << 16
            archive.writestr(info, member.getvalue())
    return buffer.getvalue()


def read_npz(path: Path, required: Iterable[str]) -> Dict[str, np.ndarray]:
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


def _cell(value) -> str:
    if isinstance(value, (float, np.floating)):
        # shortest repr round-trips exactly; NaN means "not applicable" and stays empty
        return "" if value != value else repr(float(value))
    return str(int(value))


def csv_bytes(table: np.ndarray) -> bytes:
    lines = [",".join(table.dtype.names)]
    lines += [",".join(_cell(v) for v in row) for row in table.tolist()]
    return ("\n".join(lines) + "\n").encode()


def read_csv(path: Path) -> np.ndarray:
    """A generations.csv back as a structured array (integer and float64 columns)."""
    path = Path(path)
    try:
        header, *rows = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise RunDirError(f"{path}: cannot read ({exc})") from None
    names = header.split(",")
    integer = {"generation", "evaluations", "simulations", "faults"}
    dtype = np.dtype([(n, np.int64 if n in integer else np.float64) for n in names])
    try:
        parsed = []
        for line, row in enumerate(rows, start=2):
            cells = row.split(",")
            if len(cells) != len(names):
                raise ValueError(f"line {line} has {len(cells)} cells, the header {len(names)}")
            parsed.append(tuple(int(c) if n in integer else (float(c) if c else float("nan"))
                                for n, c in zip(names, cells)))
        return np.array(parsed, dtype=dtype)
    except ValueError as exc:
        raise RunDirError(f"{path}: corrupt ({exc})") from None


def existing_results(run_dir: Path) -> list:
    return [name for name in RESULT_FILES if (Path(run_dir) / name).exists()]
