"""What a run needs in memory at its peak, from its population and budget: an impossible size is
refused up front, before anything is written, instead of failing hours in."""

from __future__ import annotations

import os


def physical_memory() -> int | None:
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError):
        return None


QUADRUPED_SHEET = (5, 8)  # the published quadruped's controller: what a bare sheet count means


def _genome(genome) -> tuple[int, int]:
    """(sheets, weights a sheet) of a genome shape (sheets, inputs, outputs), or of a count of
    the quadruped's sheets."""
    if isinstance(genome, int):
        return genome, QUADRUPED_SHEET[0] * QUADRUPED_SHEET[1]
    sheets, inputs, outputs = (int(n) for n in genome)
    return sheets, inputs * outputs


def memory_needed(population: int, genome, simulations: int, generations: int) -> int:
    """Bytes a run needs at its peak, roughly: what refuses an impossible size up front.

    `genome` is the treatment's genome shape (sheets, inputs, outputs), the task's controller
    shape for each sheet (`Treatment.genome_shape`); a bare count of sheets is the quadruped's
    5 x 8. Per individual: its genome (sheets x inputs x outputs doubles) in about six copies
    (parents, children, the merged pool, the survivors, the checkpoint and its archive) and
    its per-simulation results likewise; per simulation run, the two weight sheets handed to
    the simulator. Per generation: the champion genome and the table row kept for
    champions.npz and the checkpoint (twice: arrays and archive). Measured against the peak
    resident memory of runs of the quadruped and the MuJoCo shapes (tests/py/test_memory.py),
    it is about twice the growth with the population: an upper bound.
    """
    sheets, weights = _genome(genome)
    genome_bytes = sheets * weights * 8
    per_individual = 6 * genome_bytes + 6 * simulations * (8 + 1) + simulations * (2 * weights * 8 + 4 + 8 + 1)
    per_generation = 2 * (genome_bytes + 500)
    return population * per_individual + generations * per_generation


def _size(n: float) -> str:
    if n < 1024:
        return f"{n:.0f} bytes"
    for unit in ("KiB", "MiB", "GiB", "TiB", "PiB"):
        n /= 1024
        if n < 1024:
            return f"{n:.1f} {unit}"
    return f"{n / 1024:.1f} EiB"


def check_memory(population: int, genome, simulations: int, generations: int) -> None:
    """ValueError when the run could not fit in this machine's memory at all (`memory_needed`)."""
    needed, total = memory_needed(population, genome, simulations, generations), physical_memory()
    if total is not None and needed > total:
        raise ValueError(
            f"population {population} over {generations} generations needs about "
            f"{_size(needed)} of memory, more than this machine's {_size(total)}"
        )
