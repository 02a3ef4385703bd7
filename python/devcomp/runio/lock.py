"""One writer per run directory: `RunLock`, an flock the kernel releases however its holder dies."""

from __future__ import annotations

import errno
import fcntl
import os
from pathlib import Path

from .errors import RunDirError, WriteError
from .files import LOCK, RESULT_FILES


def _temporaries(run_dir: Path) -> list:
    """Temporaries of result files left by a killed writer: `.NAME.*tmp`, whatever pid and suffix
    (`.NAME.tmp`, a temporary without them, included)."""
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

    def __init__(self, run_dir: str | os.PathLike[str]):
        self.run_dir = Path(run_dir)
        self.fd: int | None = None

    def __enter__(self) -> RunLock:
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
                    raise RunDirError(
                        f"another process{_holder(path)} is writing {d}: wait for it to end, or stop it, and try again"
                    ) from None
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
            fd, self.fd = self.fd, None
            if fd is not None:
                os.close(fd)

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
