"""SIGINT and SIGTERM as Ctrl-C: how a command is told to stop, so that it stops cleanly.

The evolution engine answers KeyboardInterrupt by saving its last completed generation, so a
command that calls `interrupt_on_signals` (experiment, replay, `study run` and its pool workers)
is stopped by a batch scheduler's SIGTERM, or by a `kill -INT`, as by Ctrl-C in a terminal.
A signal lands only where it is safe: never inside a file being written (`writing`, which every
writer of runio holds), and in a native batch within 64 steps of each running simulation (the
core asks Python's signal handlers while it runs, and drops the unfinished batch).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

_stopping = False  # set once a signal arrived
_writing = 0  # depth of `writing()` sections open in the main thread
_held: int | None = None  # the signal that arrived inside one, raised when the outermost ends


def interrupt_on_signals() -> None:
    """From now on SIGINT and SIGTERM raise KeyboardInterrupt (in the main thread).

    SIGINT too, explicitly: a command started in the background by a script (`cmd &`,
    nohup) inherits SIGINT ignored; and SIGTERM would otherwise kill at once. Call it
    where a command starts, not in a library function, so callers keep their own handlers.
    """
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)


def stopping() -> bool:
    """Whether this process was told to stop (one of the signals arrived since `interrupt_on_signals`)."""
    return _stopping


@contextmanager
def writing() -> Iterator[None]:
    """A section no signal interrupts half-way: a file being written.

    A SIGINT or SIGTERM that arrives inside it (in the main thread, where Python runs signal
    handlers) is raised as KeyboardInterrupt when the outermost section ends, so a write is
    either whole or not started. Outside the main thread it does nothing (no handler runs there).
    """
    global _writing, _held
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _writing += 1
    try:
        yield
    finally:
        _writing -= 1
        if _writing == 0 and _held is not None:
            signum, _held = _held, None
            raise KeyboardInterrupt(signal.Signals(signum).name)


def _interrupt(signum, frame):
    global _stopping, _held
    _stopping = True
    if _writing:
        _held = signum
        return
    raise KeyboardInterrupt(signal.Signals(signum).name)
