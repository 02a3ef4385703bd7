"""What a study cost, measured from its run log, and what the paper preset would cost at that rate."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..sim import SimConfig
from ..study import model, presets, simcache
from ..study.model import Cell, Variant
from .columns import Column, Columns
from .format import Table
from .results import Results


@dataclass(frozen=True)
class _Cost:
    """A row of the cost table: a treatment at one E, measured in this study or estimated for the
    paper preset."""

    grid: str
    e: int
    treatment: str
    runs: int
    share: float
    ms: float
    hours: float


COST = Columns(
    "cost",
    "measured ms per simulation and share simulated per treatment, and the paper preset's estimated core-hours",
    (
        Column("grid", "`this study` (measured) or `paper preset (estimate)`", lambda r: r.grid),
        Column("E", "the number of environments", lambda r: r.e),
        Column("treatment", "the variant (this study) or the paper's treatment", lambda r: r.treatment),
        Column("runs", "finished runs (this study) or the preset's seeds", lambda r: r.runs),
        Column(
            "simulated_share",
            "median over runs of the simulations run over the nominal ones (the rest reused); expected for the preset",
            lambda r: r.share,
        ),
        Column(
            "core_ms_per_simulation",
            "core milliseconds per simulation run (seconds x simulator threads over simulations run); for the preset, "
            "scaled to its 1000-step simulations",
            lambda r: r.ms,
        ),
        Column("core_hours", "core-hours measured (this study) or estimated (the preset)", lambda r: r.hours),
    ),
)


def cost_table(results: Results) -> tuple[Table, dict]:
    """Measured cost per treatment (from the run log), and what the paper preset would cost.

    core ms per simulation = sum(seconds x simulator threads) / simulations run, over the
    attempts that ran something; simulated share = simulations run / nominal ones (reuse).
    """
    attempts: dict[str, list[dict]] = {}
    for r in results.log:
        if r.get("simulations", 0) - r.get("cached", 0) > 0 and r.get("seconds", 0) > 0:
            attempts.setdefault(r["run"], []).append(r)
    rows, measured = [], {}
    total_seconds, total_sims = 0.0, 0
    for e in results.study.envs:
        for v in results.variants:
            g = results.groups[(v, e)]
            share = (
                float(np.median([tab["simulations"][-1] / tab["evaluations"][-1] for tab in g.tables]))
                if g.tables
                else math.nan
            )
            seconds = sims = 0
            for seed in g.seeds:
                for r in attempts.get(Cell(v.treatment, e, seed, v.selection, v.mutation).name, []):
                    seconds += r["seconds"] * r.get("threads", 1)
                    sims += r["simulations"] - r.get("cached", 0)  # run, not answered by the cache
            total_seconds, total_sims = total_seconds + seconds, total_sims + sims
            ms = model.ms_per_simulation(seconds, sims)
            measured[(v, e)] = (share, ms)
            rows.append(COST.row(_Cost("this study", e, v.name, g.runs, share, ms, seconds / 3600)))
    overall_ms = model.ms_per_simulation(total_seconds, total_sims)
    # simulation time scales with its steps; the paper preset runs the published 1000
    steps_ratio = SimConfig().steps / results.study.sim.steps
    paper, paper_total, covered = presets.PRESETS["paper"], 0.0, False
    envs = paper_envs(results)
    grid = model.Study(paper.treatments, envs, (0,), paper.population, paper.generations, task=results.study.task)
    for e in envs:
        for t in paper.treatments:
            share, ms = _share_and_ms(measured, Variant(t), e, overall_ms, results.study.task)
            if model.covered(grid, Cell(t, e, 0)):  # the simulation cache answers the run
                share /= simcache.VERIFY_EVERY
                covered = True
            ms *= steps_ratio
            hours = paper.seeds * paper.generations * paper.population * e * share * ms / 3.6e6
            paper_total += hours
            rows.append(COST.row(_Cost("paper preset (estimate)", e, t, paper.seeds, share, ms, hours)))
    summary = {
        "overall_core_ms_per_simulation": overall_ms * steps_ratio,
        "paper_core_hours": paper_total,
        "paper_covered": covered,  # some of its runs take their simulations from others
        "measured_simulations": total_sims,
        "measured_core_seconds": total_seconds,
    }
    return COST.table(rows), summary


def paper_envs(results: Results) -> tuple[int, ...]:
    """The paper preset's E that the study's task has (all three for the quadruped; 2 for cheetah-dir)."""
    return tuple(e for e in presets.PRESETS["paper"].envs if e <= results.task.max_envs)


def _share_and_ms(measured, t, e, overall_ms, task):
    """Share of simulations run and ms per simulation for (t, e) on `task`: measured if we have it, otherwise
    the expected share scaled by what we measured for that treatment at another E, and the overall rate."""
    if (t, e) in measured and not math.isnan(measured[(t, e)][0]):
        share, ms = measured[(t, e)]
        return share, ms if not math.isnan(ms) else overall_ms
    same = [(k[1], v) for k, v in measured.items() if k[0] == t and not math.isnan(v[0])]
    if same:
        e0, (share0, ms0) = same[0]
        ratio = share0 / model.expected_share(t, e0, task)
        return model.expected_share(t, e, task) * ratio, ms0 if not math.isnan(ms0) else overall_ms
    return model.expected_share(t, e, task), overall_ms
