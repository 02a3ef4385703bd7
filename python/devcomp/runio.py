"""Files of a run directory: atomic, byte-reproducible writes and checked reads.

Every file is written to a temporary name in the same directory, fsynced and
renamed over the old one, so an interrupted run never leaves a half-written
file. NPZ archives are written with fixed zip timestamps and JSON with a fixed
key order, so the same run gives the same bytes. One process at a time writes a
run directory (`RunLock`), and a failed write is a `WriteError` naming the file.
See docs/failures.md for what each failure leaves behind.
"""
from __future__ import annotations

import errno
import fcntl
import io
import json
import os
import secrets
import shlex
import zipfile
from pathlib import Path
from typing import Dict, Iterable, Optional

import numpy as np

CONFIG = "config.json"
TABLE = "generations.csv"
CHAMPION = "champion.npz"
CHECKPOINT = "checkpoint.npz"
CHAMPIONS = "champions.npz"  # every generation's champion genome
RESULT_FILES = (CONFIG, TABLE, CHAMPION, CHECKPOINT, CHAMPIONS)
LOCK = ".lock"  # empty; held (flock) by the one process writing the run. Not a result.

# zip's earliest representable time: a constant, so archives do not depend on the clock
_ZIP_EPOCH = (1980, 1, 1, 0, 0, 0)


class RunDirError(Exception):
    """A run directory or one of its files cannot be used; the message names the file."""


class DamagedFileError(RunDirError):
    """A result file derived from the checkpoint is unreadable: resuming from the checkpoint rebuilds it."""


class WriteError(RunDirError):
    """Writing `path` failed (disk full, read-only, not a directory...); `errno` says why."""

    def __init__(self, path, error: OSError, verb: str = "write"):
        self.path, self.errno = Path(path), error.errno
        self.reason = error.strerror or str(error)
        super().__init__(f"cannot {verb} {path}: {self.reason}")


def quote(path) -> str:
    """`path` as a shell word, so a printed command can be pasted even with spaces in it."""
    return shlex.quote(str(path))


def describe_os_error(exc: OSError) -> str:
    """One line for an OSError that escaped: what could not be done to which file, and why."""
    if isinstance(exc, WriteError):
        return str(exc)
    where = exc.filename if exc.filename is not None else "a file"
    return f"cannot write {where}: {exc.strerror or exc}"


def remedy(error_number: Optional[int]) -> str:
    """What the user can do about a failed write, by its errno."""
    if error_number in (errno.ENOSPC, errno.EDQUOT):
        return "free space"
    if error_number in (errno.EROFS, errno.EACCES, errno.EPERM):
        return "make the directory writable"
    if error_number in (errno.ENOTDIR, errno.EEXIST, errno.ENOENT, errno.EISDIR):
        return "fix the path"
    return "fix the cause"


def _temporary(path: Path) -> Path:
    # pid and a random suffix: two processes writing the same name never share a temporary
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")


def atomic_write(path: Path, data: bytes) -> None:
    path = Path(path)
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


# ---------------------------------------------------------------- one writer per run directory

def _temporaries(run_dir: Path) -> list:
    """Temporaries of result files left by a killed writer (any pid, and the old fixed names)."""
    return [p for name in RESULT_FILES for p in run_dir.glob(f".{name}.*tmp")]


class RunLock:
    """An exclusive flock on RUN_DIR/.lock for as long as a process writes the run.

    A second writer is refused at once. The kernel releases the lock when the
    holder dies, however it dies, so a stale .lock file never blocks anyone.
    Taking the lock creates the directory (and its parents) if needed and
    removes temporaries a killed writer left. Leaving the `with` block on an
    exception undoes what taking the lock created if nothing else was written,
    so a refused or failed command leaves no trace.
    """

    def __init__(self, run_dir):
        self.run_dir = Path(run_dir)
        self.fd: Optional[int] = None

    def __enter__(self) -> "RunLock":
        d, path = self.run_dir, self.run_dir / LOCK
        self.made_dirs = [p for p in [d, *d.parents] if not p.exists()]  # deepest first
        for _ in range(100):
            try:
                d.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise WriteError(exc.filename or d, exc, "create") from None
            try:
                fd, self.created = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666), True
            except FileExistsError:
                try:
                    fd, self.created = os.open(path, os.O_RDWR | os.O_CLOEXEC), False
                except FileNotFoundError:
                    continue  # removed between our two opens by a holder undoing its trace
                except OSError as exc:
                    raise WriteError(path, exc) from None
            except OSError as exc:
                if exc.errno == errno.ENOENT:
                    continue  # the directory itself was just removed the same way
                raise WriteError(path, exc) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                os.close(fd)
                if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
                    raise RunDirError(f"another process{_holder(path)} is writing {d}: wait for it to "
                                      f"end, or stop it, and try again") from None
                raise WriteError(path, exc, "lock") from None
            # the previous holder may have removed the file after we opened it: then ours is no lock
            try:
                if os.stat(path).st_ino == os.fstat(fd).st_ino:
                    break
            except FileNotFoundError:
                pass
            os.close(fd)
        else:
            raise RunDirError(f"{path}: cannot take the lock (it keeps disappearing)")
        self.fd = fd
        for tmp in _temporaries(d):
            try:
                tmp.unlink()
            except OSError:
                pass
        self.before = set(os.listdir(d)) - {LOCK}
        return self

    def __exit__(self, kind, value, traceback) -> None:
        try:
            if kind is not None and self._wrote_nothing():
                if self.created:
                    (self.run_dir / LOCK).unlink(missing_ok=True)
                for p in self.made_dirs:
                    p.rmdir()
        except OSError:
            pass  # best effort: the error being raised matters more
        finally:
            os.close(self.fd)
            self.fd = None

    def _wrote_nothing(self) -> bool:
        return set(os.listdir(self.run_dir)) - {LOCK} == self.before


def _holder(path: Path) -> str:
    """' (pid N)' of the process holding the flock on `path`, from /proc/locks where readable."""
    try:
        st = os.stat(path)
        inode = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
        with open("/proc/locks") as f:
            for line in f:
                fields = line.split()
                # "1: FLOCK  ADVISORY  WRITE 1234 fd:00:5678 0 EOF" (waiters have "->" in field 1)
                if len(fields) >= 6 and fields[1] == "FLOCK" and fields[3] == "WRITE" and fields[5] == inode:
                    return f" (pid {fields[4]})"
    except (OSError, ValueError, IndexError):
        pass
    return ""


# ---------------------------------------------------------------- memory

def physical_memory() -> Optional[int]:
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError):
        return None


def memory_needed(population: int, sheets: int, simulations: int, generations: int) -> int:
    """Bytes a run needs at its peak, roughly: what refuses an impossible size up front.

    Per individual: its genome (sheets x 40 doubles) in about six copies (parents,
    children, the merged pool, the survivors, the checkpoint and its archive) and
    its per-simulation results likewise; per simulation run, the two weight
    sheets handed to the simulator. Per generation: the champion genome and the
    table row kept for champions.npz and the checkpoint (twice: arrays and archive).
    """
    genome = sheets * 40 * 8
    per_individual = 6 * genome + 6 * simulations * (8 + 1) + simulations * (2 * 40 * 8 + 4 + 8 + 1)
    per_generation = 2 * (genome + 500)
    return population * per_individual + generations * per_generation


def _size(n: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"):
        if n < 1024 or unit == "EiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024


def check_memory(population: int, sheets: int, simulations: int, generations: int) -> None:
    """ValueError when the run could not fit in this machine's memory at all."""
    needed, total = memory_needed(population, sheets, simulations, generations), physical_memory()
    if total is not None and needed > total:
        raise ValueError(f"population {population} over {generations} generations needs about "
                         f"{_size(needed)} of memory, more than this machine's {_size(total)}")
