"""A study's runs as tables: the paper's table, the tests, specialisation, faults and cost.

    results = analysis.collect("studies/repro-e2")
    analysis.fitness_table(results, rng, 10000).markdown()

Only finished runs are analysed (a partial run would pull the curves and the
champions toward an earlier generation); `Results.states` says how many there
are of how many. Reported fitness is the non-developmental (static) fitness per
environment, as in the paper. Rows are variants (a treatment with a selection
method and a mutation operator, see devcomp.study.Variant). Figures and
report.md are devcomp.report.

Every number a report shows is computed here; devcomp.report only draws and words them.

Modules, one idea each: `results` (collecting a study's finished runs), `columns` (a table's
columns, each declared once: name, value, meaning), `tables` (the paper's table, the tests,
faults), `forgetting` (specialisation per variant and per run), `cost` (the cost table), `paper`
(the paper's published numbers), `baselines` (standing still, mutation alone), `curves` (what the
figures draw: curves with their bands, the best runs) and `format` (a `Table`, and how one value
is written).
"""

from .baselines import neutral_compression, stand_still_fitness, zero_controller_fitness
from .columns import Column, Columns, reference
from .cost import COST, cost_table
from .curves import CURVE_POINTS, DRIFT_LINEAGES, BestRun, Curve, best_runs, curve, drift_band
from .forgetting import RUNS, SPECIALISATION, runs_table, specialisation_table
from .format import Table
from .paper import PAPER_CLAIM, PAPER_MAX, PAPER_MIN, PAPER_PAIRS, REVERSE_PAIR, paper_shift
from .results import Group, NoFinishedRun, Results, collect
from .tables import (
    CL_RESAMPLES,
    FAULTS,
    FITNESS,
    POWER_TRIALS,
    TESTS,
    faults_table,
    fitness_table,
    test_families,
    tests_table,
)

#: every table a study's report writes, in its order: FILE.csv and FILE.md each
TABLES = (FITNESS, TESTS, SPECIALISATION, RUNS, FAULTS, COST)

__all__ = [
    "CL_RESAMPLES",
    "CURVE_POINTS",
    "DRIFT_LINEAGES",
    "BestRun",
    "COST",
    "Column",
    "Columns",
    "Curve",
    "FAULTS",
    "FITNESS",
    "PAPER_CLAIM",
    "PAPER_MAX",
    "PAPER_MIN",
    "PAPER_PAIRS",
    "POWER_TRIALS",
    "Group",
    "NoFinishedRun",
    "REVERSE_PAIR",
    "RUNS",
    "Results",
    "SPECIALISATION",
    "TABLES",
    "TESTS",
    "Table",
    "best_runs",
    "collect",
    "cost_table",
    "curve",
    "drift_band",
    "faults_table",
    "fitness_table",
    "neutral_compression",
    "paper_shift",
    "reference",
    "runs_table",
    "specialisation_table",
    "stand_still_fitness",
    "test_families",
    "tests_table",
    "zero_controller_fitness",
]
