"""generations.csv, the run's per-generation table: plain text whose floats round-trip exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import RunDirError
from .files import TABLE


def _cell(value) -> str:
    if isinstance(value, (float, np.floating)):
        # shortest repr round-trips exactly; NaN means "not applicable" and stays empty
        return "" if value != value else repr(float(value))
    return str(int(value))


def csv_bytes(table: np.ndarray) -> bytes:
    lines = [",".join(table.dtype.names or ())]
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
            parsed.append(
                tuple(int(c) if n in integer else (float(c) if c else float("nan")) for n, c in zip(names, cells))
            )
        return np.array(parsed, dtype=dtype)
    except ValueError as exc:
        raise RunDirError(f"{path}: corrupt ({exc})") from None


def read_table(run_dir) -> np.ndarray:
    """The run's generations.csv as a numpy structured array (`devcomp.runio.read_table`)."""
    return read_csv(Path(run_dir) / TABLE)
