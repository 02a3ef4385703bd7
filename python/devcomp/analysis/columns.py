"""A table's columns, each declared once: its name, how its value is computed from a row, and what it
means. The CSV header, every row, the row of a group without runs, the words report.md gives a
column and docs/study.md's description of the tables all come from these declarations (the docs are
checked against them by tests/py/test_columns.py), so a new statistic is one `Column` and its test.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from .format import Table


class _Own:
    """The `empty` of a column whose value needs no runs (E, the variant, the count of runs)."""

    def __repr__(self) -> str:
        return "OWN"


#: `Column.empty`: the column's own value, also in a row of a group without runs
OWN: Any = _Own()
#: `Column.words`: the column is worded in the phrase of the column before it
WORDED_ABOVE = ""


@dataclass(frozen=True)
class Column:
    """One column of a table.

    Parameters
    ----------
    name
        Its CSV and Markdown header.
    meaning
        What it holds, in a sentence (docs/study.md's column tables).
    value
        Its value, computed from the table's row (each table has its own kind of row).
    empty
        Its value in the row of a group without runs, where the table writes one: NaN (written
        as an empty CSV cell) unless a count (0), or `OWN` for a value that needs no runs.
    words
        How report.md's paragraph on the table words it, None where the paragraph does not
        (`WORDED_ABOVE`: in the phrase of the column before).
    """

    name: str
    meaning: str
    value: Callable[[Any], Any]
    empty: Any = math.nan
    words: str | None = None


@dataclass(frozen=True)
class Columns:
    """The columns of one report table, written as `FILE.csv` and `FILE.md`.

    Parameters
    ----------
    file
        The file's name without its suffix (`table` for table.csv and table.md).
    summary
        What the file holds, as docs/study.md's files table says it.
    columns
        Its columns, in order.
    """

    file: str
    summary: str
    columns: tuple[Column, ...]

    def __post_init__(self):
        names = [c.name for c in self.columns]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.file}: a column name repeats: {names}")

    @property
    def names(self) -> list[str]:
        """The header."""
        return [c.name for c in self.columns]

    def row(self, row: Any) -> list:
        """Every column's value from one row."""
        return [c.value(row) for c in self.columns]

    def empty_row(self, row: Any) -> list:
        """The row of a group without runs: `empty` for each column, the value where that is `OWN`."""
        return [c.value(row) if c.empty is OWN else c.empty for c in self.columns]

    def table(self, rows: Iterable[list]) -> Table:
        return Table(self.names, list(rows))

    def phrases(self) -> list[str]:
        """The words report.md's paragraph gives the columns, in column order."""
        return [c.words for c in self.columns if c.words]

    def reference(self) -> str:
        """docs/study.md's table of the file's columns: each name and meaning."""
        lines = [f"`{self.file}.csv`:", "", "| column | meaning |", "|---|---|"]
        return "\n".join(lines + [f"| `{c.name}` | {c.meaning} |" for c in self.columns]) + "\n"


# The columns a row of one variant at one E starts with: the row has `e`, `v` (the Variant) and `g`
# (its Group).
ENVS = Column("E", "the number of environments", lambda r: r.e, OWN)
VARIANT = Column(
    "treatment",
    "the variant: its treatment, then its selection method and mutation operator where not the treatment's own",
    lambda r: r.v.name,
    OWN,
)
RUN_COUNT = Column("runs", "finished runs of the variant at this E", lambda r: r.g.runs, OWN)


def reference(tables: Iterable[Columns]) -> str:
    """docs/study.md's description of the tables' columns: one table of names and meanings each."""
    return "\n".join(t.reference() for t in tables)


def listed(phrases: Sequence[str]) -> str:
    """Phrases as one list in a sentence: "a, b, and c" ("a and b" for two)."""
    if len(phrases) <= 2:
        return " and ".join(phrases)
    return ", ".join(phrases[:-1]) + ", and " + phrases[-1]
