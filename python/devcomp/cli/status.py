"""`study status`: where each study stands, read without touching it (a `study run` may be working on it)."""

from __future__ import annotations

from .. import evolution, runio
from ..runio import RunDirError
from ..sim import default_threads
from ..study import plan as plan_mod
from ..study.lock import is_running
from ..study.model import run_dir
from ..study.status import read_progress


def _partial(study_dir, cell, status) -> str:
    """A partial run: how far it is, where its latest champion stands (is it forgetting?) and how
    many genomes its population still holds (1: collapsed to copies of one, so it has stalled)."""
    where = f"E{cell.envs} seed {cell.seed}, generation {status.completed} of {status.target}"
    if status.latest is None:
        return where
    worst, best = status.latest
    where += f": worst {worst:.4f}, best {best:.4f}"
    try:
        population = runio.read_population(run_dir(study_dir, cell))
    except RunDirError:
        return where  # a checkpoint being replaced, or damaged: its resume deals with it
    n = evolution.distinct_genomes(population)
    return where + f", {n} distinct genome{'' if n == 1 else 's'} of {len(population)}"


def print_status(dirs) -> int:
    """`study status STUDY_DIR...`: each study's runs, cost so far and what is left, printed."""
    for d in dirs:
        p = read_progress(d)
        study = p.study
        print(
            f"{d}: E {' '.join(map(str, study.envs))}, {study.describe()}"
            + ("; a `study run` is working on it" if is_running(d) else "")
        )
        width = max(len(v.name) for v in study.variants())
        for v in study.variants():
            cells = [c for c in study.cells() if c.variant == v]
            states = [p.statuses[c].state for c in cells if c in p.statuses]
            partial = "; ".join(
                _partial(d, c, p.statuses[c]) for c in cells if c in p.statuses and p.statuses[c].state == "partial"
            )
            print(
                f"  {v.name:<{width}}  {len(cells)} runs: {states.count('finished')} finished, "
                f"{states.count('partial')} partial{f' ({partial})' if partial else ''}, "
                f"{states.count('new')} not started"
                + (f", {len(cells) - len(states)} unreadable" if len(states) < len(cells) else "")
            )
        for why in p.unreadable.values():
            print(f"  unreadable: {why}")
        for line in p.warnings:
            print(f"  warning: {line}")
        ms = p.core_ms_per_simulation
        adopted = f", {p.adopted} adopted runs" if p.adopted else ""
        print(
            f"  cost so far: {p.core_seconds / 3600:.2f} core-hours, {p.simulations:,} simulations"
            + (f" at {ms:.1f} ms each" if p.simulations else "")
            + f" (log.jsonl: interrupted attempts{adopted} included)"
            + (f"; {p.cached:,} more answered by the simulation cache" if p.cached else "")
        )
        if p.left:
            hours = ""
            if p.recent_simulations:
                recent = p.recent_core_ms_per_simulation
                core_hours, cores = p.left * recent / 3.6e6, default_threads()
                # the local pool shares every core among the runs going, to the last one
                wall = f"{core_hours / cores:.1f} h on this machine's {cores} cores"
                rate = f"{recent:.1f} ms each, the rate of the latest {p.recent_simulations:,} simulations"
                hours = f", about {core_hours:.2f} core-hours at {rate} ({wall})"
            print(f"  left: about {p.left:,.0f} simulations (expected){hours}")
        else:
            print("  left: nothing; every run has finished")
        plan = plan_mod.read_plan(d)
        if plan is not None:
            print(
                f"  plan ({plan_mod.PLAN}): one-sided Mann-Whitney, {plan.a} > {plan.b} at E = {plan.envs}, "
                f"alpha {plan.alpha}, looks at {', '.join(map(str, plan.looks))} runs a side"
            )
            for line in plan_mod.read_looks(plan, plan_mod.finished_worst(d, plan)):
                print(f"    {line}")
    return 0
