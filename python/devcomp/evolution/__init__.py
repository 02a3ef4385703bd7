"""The evolution engine: the paper's genetic algorithm over any registered treatment, reproducible
and resumable.

    result = devcomp.evolution.run(treatment="dc", envs=2, seed=1, population=20, generations=40)
    result.table["fitness_min"], result.champion.genome

- `engine`: one generation at a time (`Evolution`), the seed contract (`make_rng`), the table's
  columns (`table_dtype`) and the rules a run's sizes obey (`target_generations`, `check_population`);
- `driver`: `run` and `resume`, which write the run directory (through `devcomp.runio`);
- `progress`: the bar or log lines a run shows;
- `memory`: what a run needs in memory, refused up front when the machine has less.

A run's files and the types they hold (`Champion`, `RunState`, the default checkpoint interval
`DEFAULT_CHECKPOINT_EVERY`) are `devcomp.runio`'s (`read_table`, `read_champion`, ...). See
docs/evolution.md for the design and the interpretation choices.
"""

from .driver import PRESETS, Preset, RunResult, resume, run
from .engine import (
    Evaluator,
    Evolution,
    Threads,
    check_population,
    distinct_genomes,
    initial_genomes,
    make_rng,
    positive_integer,
    table_dtype,
    target_generations,
)
from .memory import check_memory

__all__ = [
    "PRESETS",
    "Evaluator",
    "Evolution",
    "Preset",
    "RunResult",
    "Threads",
    "check_memory",
    "check_population",
    "distinct_genomes",
    "initial_genomes",
    "make_rng",
    "positive_integer",
    "resume",
    "run",
    "table_dtype",
    "target_generations",
]
