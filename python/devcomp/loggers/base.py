"""The logger plug-in kind: `Logger` (a kind of tracker), `Tracked` (one run in it), `LOGGERS`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..registry import Registry
from ..runio import Champion


class TrackingWarning(UserWarning):
    """A tracker failed or could not be reached: the run goes on, untracked from there."""


class Tracked:
    """One run in a tracker, as `Logger.open` returns it."""

    #: the tracker's id of the run, kept in TRACKING so that a resume continues it
    id: str = ""
    #: generations the tracker already holds (a resumed run's): their rows are not sent again
    logged: int = 0

    def generations(self, rows: Sequence[dict[str, float]]) -> None:
        """Log table rows, each {column: value} with its "generation"."""
        raise NotImplementedError

    def finish(self, champion: Champion, files: Sequence[Path], complete: bool) -> None:
        """Attach the run champion and the run's files; `complete`: the run reached its budget."""
        raise NotImplementedError


class Logger:
    """A kind of tracker, registered by its `name` (`LOGGERS.register(MyLogger())`)."""

    name: str = ""
    #: what `uri` is when none is given (the mlflow logger: a local file store)
    default_uri: str | None = None

    def check(self) -> None:
        """Raise a ValueError naming the install if the tracker's client is missing (called when
        the logger is chosen, before the run starts)."""

    def resolve(self, uri: str | None) -> str | None:
        """`uri` made to mean the same from any working directory (a Dask worker's is its own)."""
        return self.default_uri if uri is None else uri

    def open(
        self, uri: str | None, config: dict, *, group: str | None, name: str | None, resume: str | None
    ) -> Tracked:
        raise NotImplementedError


LOGGERS: Registry[Logger] = Registry("logger", Logger, noun="logger", defined_by=type)


def get(name: str) -> Logger:
    return LOGGERS.get(name)


def names() -> tuple[str, ...]:
    return LOGGERS.names()
