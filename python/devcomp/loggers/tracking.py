"""A logger driven for one run, off the engine's path (`track`), and the logger's own file (`TRACKING`)."""

from __future__ import annotations

import json
import queue
import threading
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..runio import Champion, atomic_write
from .base import Logger, TrackingWarning, get

#: the logger's own file in a run directory: the tracker's run id, so that a resume continues it.
#: Not a result: the run's own files are the same with and without it.
TRACKING = "tracking.json"
TRACKING_FORMAT = "devcomp-tracking-1"

#: seconds the end of a run waits for a tracker that lags before it goes on without it
FINISH_TIMEOUT = 60.0


def row_values(row: np.void) -> dict[str, float]:
    """A table row as {column: number} (NaN columns left out: a tracker has no value for them)."""
    values = {}
    for column in row.dtype.names or ():
        value = row[column].item()
        if isinstance(value, float) and value != value:
            continue
        values[column] = value
    return values


class Tracking:
    """A logger driven for one run, off the engine's path.

    The engine calls `generation` after each generation and `close` at the end; both return at
    once. A thread sends to the tracker. The first failure (an exception of the logger, a tracker
    that cannot be reached) stops the sending and is warned once, on the engine's thread, at its
    next call.
    """

    def __init__(
        self,
        logger: Logger,
        uri: str | None,
        config: dict,
        run_dir: Path | None,
        group: str | None = None,
        name: str | None = None,
    ):
        self.logger, self.uri, self.run_dir = logger, uri, run_dir
        self.error: str | None = None
        self._warned = False
        self._queue: queue.Queue[tuple[str, Any]] = queue.Queue()
        resume = _read_id(run_dir, logger.name, uri)
        self._thread = threading.Thread(
            target=self._send, args=(config, group, name, resume), daemon=True, name="devcomp-tracking"
        )
        self._thread.start()

    def generation(self, row: np.void) -> None:
        self._warn()
        if self.error is None:
            self._queue.put(("row", row_values(row)))

    def close(self, champion: Champion | None, complete: bool, timeout: float = FINISH_TIMEOUT) -> None:
        """Send the end (champion None: the run stopped before its first generation) and wait for
        the tracker, at most `timeout` seconds."""
        if self.error is None:
            self._queue.put(("end", (champion, complete)))
        self._queue.put(("stop", None))
        self._thread.join(timeout)
        if self._thread.is_alive() and self.error is None:
            self.error = f"it did not answer within {timeout:.0f} s; the rest of the run is not logged"
        self._warn()

    def _warn(self) -> None:
        if self.error is not None and not self._warned:
            self._warned = True
            warnings.warn(
                TrackingWarning(
                    f"logger {self.logger.name!r} ({self.uri}): {self.error}; the run goes on, untracked from here"
                ),
                stacklevel=3,
            )

    def _send(self, config, group, name, resume) -> None:
        try:
            tracked = self.logger.open(self.uri, config, group=group, name=name, resume=resume)
            if self.run_dir is not None and tracked.id != resume:
                _write_id(self.run_dir, self.logger.name, self.uri, tracked.id)
            held: tuple[str, Any] | None = None  # an item taken while gathering rows, not yet handled
            while True:
                what, item = held if held is not None else self._queue.get()
                held = None
                if what == "stop":
                    return
                if what == "row":
                    rows = [item]
                    # rows that queued while the tracker answered go in one call
                    while held is None:
                        try:
                            taken = self._queue.get_nowait()
                        except queue.Empty:
                            break
                        if taken[0] == "row":
                            rows.append(taken[1])
                        else:
                            held = taken
                    rows = [r for r in rows if r["generation"] >= tracked.logged]
                    if rows:
                        tracked.generations(rows)
                elif what == "end":
                    champion, complete = item
                    if champion is not None:
                        tracked.finish(champion, self._files(), complete)
        except Exception as exc:
            self.error = " ".join(f"{type(exc).__name__}: {exc}".split())[:500]

    def _files(self) -> list[Path]:
        if self.run_dir is None:
            return []
        from .. import runio

        return [self.run_dir / n for n in (runio.CONFIG, *runio.RESULT_FILES) if (self.run_dir / n).is_file()]


def _read_id(run_dir: Path | None, logger: str, uri: str | None) -> str | None:
    """The tracker's run id a previous attempt of the run kept, for the same logger and uri."""
    if run_dir is None:
        return None
    try:
        record = json.loads((run_dir / TRACKING).read_text())
        kept = record["runs"][f"{logger} {uri}"]
    except (OSError, ValueError, KeyError, TypeError):
        return None  # no file, or one damaged: a new tracker run
    return kept if isinstance(kept, str) else None


def _write_id(run_dir: Path, logger: str, uri: str | None, run_id: str) -> None:
    try:
        record = json.loads((run_dir / TRACKING).read_text())
        runs = record["runs"] if isinstance(record.get("runs"), dict) else {}
    except (OSError, ValueError, AttributeError):
        runs = {}
    runs[f"{logger} {uri}"] = run_id
    text = json.dumps({"format": TRACKING_FORMAT, "runs": runs}, indent=1, sort_keys=True) + "\n"
    atomic_write(run_dir / TRACKING, text.encode())


def track(
    log: tuple[str, str | None] | None,
    config: dict,
    run_dir: Path | None,
    group: str | None = None,
    name: str | None = None,
) -> Tracking | None:
    """The tracking of a run for `log` = (logger name, uri or None), or None without one."""
    if log is None:
        return None
    logger = get(log[0])
    if name is None and run_dir is not None:
        name = run_dir.resolve().name  # a lone run is named as its directory
    return Tracking(logger, logger.resolve(log[1]), config, run_dir, group, name)
