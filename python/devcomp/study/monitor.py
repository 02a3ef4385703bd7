"""The progress of a running study on the console: runs done, running and left, and an ETA."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .. import runio
from .model import Cell, RunStatus, Study, cell_cost, run_dir


class Monitor:
    """Runs done, running and left, and an ETA from the work done in this invocation.

    Work is counted in expected simulations (`cell_cost`); a running run's share
    is read from the rows of its generations.csv (written at each checkpoint).
    """

    interval = 5.0

    def __init__(self, study: Study, study_dir: Path, statuses: dict[Cell, RunStatus], mode: str | None):
        self.study, self.study_dir, self.mode = study, study_dir, mode
        self.cost = {c: cell_cost(study, c) for c in statuses}
        self.target = {c: s.target for c, s in statuses.items()}
        self.completed = {c: s.completed for c, s in statuses.items()}
        self.finished_cells = {c for c, s in statuses.items() if s.state == "finished"}
        self.failed_cells: set[Cell] = set()
        self.total = sum(self.cost.values())
        self.start_work = self._work()
        self.started = time.monotonic()
        self.last_log = 0.0
        self.bar = None
        self._mtimes: dict[Cell, int] = {}

    def start(self, slots: int, sharing: str) -> None:
        left = len(self.cost) - len(self.finished_cells)
        self._say(
            f"study {self.study_dir}: {len(self.cost)} runs, {len(self.finished_cells)} finished, "
            f"{left} to run on {slots} slots, {sharing}"
        )
        if self.mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(
                total=round(self.total),
                initial=round(self.start_work),
                unit="sim",
                unit_scale=True,
                file=sys.stderr,
                dynamic_ncols=True,
                bar_format="{l_bar}{bar}| {elapsed}<{remaining} {postfix}",
            )
        self.update(min(slots, left), max(0, left - slots))

    def _work(self) -> float:
        return sum(self.cost[c] * min(1.0, self.completed[c] / self.target[c]) for c in self.cost)

    def _refresh(self) -> None:
        for c in self.cost:
            if c in self.finished_cells:
                continue
            path = run_dir(self.study_dir, c) / runio.TABLE
            try:
                mtime = path.stat().st_mtime_ns
            except OSError:
                continue  # not written yet, or its directory is gone: the run's own failure says so
            if self._mtimes.get(c) != mtime:
                self._mtimes[c] = mtime
                try:
                    self.completed[c] = max(0, len(path.read_text().splitlines()) - 1)
                except OSError:
                    pass

    def finished(self, cell: Cell, record: dict) -> None:
        self.finished_cells.add(cell)
        self.completed[cell] = self.target[cell]
        if self.mode == "log":
            self._say(
                f"{cell.name}: {record['action']}, {record['seconds']:.0f} s, "
                f"champion worst environment {record.get('champion_min_fitness', float('nan')):.4f}"
            )

    def failed(self, cell: Cell, error: str) -> None:
        self.failed_cells.add(cell)
        self._say(f"{cell.name}: FAILED: {error}")

    def lost(self, name: str, text: str) -> None:
        """A run's worker died and the run goes on in a fresh one: said on stderr, also when quiet."""
        line = f"{name}: {text}"
        if self.bar is not None:
            self.bar.write(line, file=sys.stderr)
        else:
            print(line, file=sys.stderr, flush=True)

    def update(self, running: int, left: int) -> None:
        if self.mode is None:
            return
        self._refresh()
        work = self._work()
        done = len(self.finished_cells)
        elapsed = time.monotonic() - self.started
        rate = (work - self.start_work) / elapsed if elapsed > 0 else 0.0
        eta = (self.total - work) / rate if rate > 0 else float("nan")
        status = f"runs done {done}, running {running}, left {left}" + (
            f", failed {len(self.failed_cells)}" if self.failed_cells else ""
        )
        if self.bar is not None:
            self.bar.set_postfix_str(status, refresh=False)
            self.bar.update(round(work) - self.bar.n)
        elif time.monotonic() - self.last_log >= 60 or running + left == 0:
            self.last_log = time.monotonic()
            self._say(
                f"{status}; {work / self.total:.0%} of the work, elapsed {_duration(elapsed)}, eta {_duration(eta)}"
            )

    def _say(self, text: str) -> None:
        if self.mode is None:
            return
        line = f"[{time.strftime('%H:%M:%S')}] {text}"
        if self.bar is not None:
            self.bar.write(line, file=sys.stderr)
        else:
            print(line, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _duration(seconds: float) -> str:
    if seconds != seconds:
        return "unknown"
    seconds = int(round(seconds))
    return (
        f"{seconds // 3600}h{seconds % 3600 // 60:02d}m" if seconds >= 3600 else f"{seconds // 60}m{seconds % 60:02d}s"
    )
