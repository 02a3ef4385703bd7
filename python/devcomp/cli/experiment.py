"""`python -m devcomp.experiment` (or `devcomp experiment`): evolve one treatment and write its run directory.

    python -m devcomp.experiment --treatment dc --envs 3            # quick preset, about 2 minutes
    python -m devcomp.experiment --treatment control --envs 2 --preset paper --seed 7
    python -m devcomp.experiment --resume runs/dc-E3-seed0          # continue an interrupted run

Every failure is one line on stderr naming the file and the way on (exit code 2;
130 when interrupted). docs/failures.md says what each failure leaves behind.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from .. import evolution, runio, tasks, treatments
from ..interrupt import interrupt_on_signals
from ..sim import SimConfig, default_threads
from ..treatments import make_treatment
from .arguments import (
    add_body_settings,
    add_checkpoint_every,
    add_envs,
    add_generations,
    add_log,
    add_mutation,
    add_plugin,
    add_population,
    add_quiet,
    add_schedule_arguments,
    add_selection,
    add_steps,
    add_task,
    add_threads,
    body_settings,
    directory,
    doc,
    given_task,
    import_plugins,
    integer_argument,
    log_of,
    peek,
    schedule_config,
    schedule_flags,
)

PROG = "python -m devcomp.experiment"


def build_parser(task: str = tasks.DEFAULT) -> argparse.ArgumentParser:
    """The parser; `task` (the one the command line names, or the resumed run's) bounds --envs."""
    quick, paper = evolution.PRESETS["quick"], evolution.PRESETS["paper"]
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Evolve the GECCO 2018 quadruped under one treatment (control, developmental "
        "compression, random search or reverse DC) and write a run directory: "
        "config.json, generations.csv, champion.npz, champions.npz, checkpoint.npz.",
        epilog="Budgets: --generations is the control-equivalent budget G. Control and random run G "
        "generations; dc and reverse-dc simulate twice per environment and run G/2, so every "
        "treatment spends G*P*E nominal simulations.",
    )
    add_plugin(p)
    p.add_argument("--treatment", choices=treatments.names(), help="required unless --resume")
    add_task(p, default=f"{tasks.DEFAULT}, the published robot")
    add_selection(p)
    add_mutation(p)
    add_envs(p, default="2", task=task)
    p.add_argument("--seed", type=integer_argument(0), metavar="S", help="determines the whole run (default: 0)")
    add_population(p, default=f"the preset's; quick: {quick.population}, paper: {paper.population}")
    add_generations(p, default=f"the preset's; quick: {quick.generations}, paper: {paper.generations}")
    p.add_argument(
        "--preset",
        choices=sorted(evolution.PRESETS),
        help=f"quick (default): P={quick.population}, G={quick.generations}, about two "
        f"minutes for dc at E=3 on 2 cores; paper: the published P={paper.population}, "
        f"G={paper.generations} (core-hours)",
    )
    add_threads(p, default="all cores")
    p.add_argument(
        "--out", type=directory, metavar="DIR", help="run directory (default: runs/{treatment}-E{E}-seed{seed})"
    )
    add_checkpoint_every(p, default=str(runio.DEFAULT_CHECKPOINT_EVERY))
    p.add_argument(
        "--resume",
        type=directory,
        metavar="DIR",
        help="continue the run in DIR from its checkpoint; --generations may extend it",
    )
    add_steps(p, default=str(SimConfig().steps))
    add_body_settings(p)
    add_schedule_arguments(p)
    p.add_argument(
        "--no-reuse",
        action="store_true",
        help="simulate every simulation, even those a child shares with its parent "
        "(identical results, slower; for checking)",
    )
    add_quiet(p)
    add_log(p)
    return p


def _task_of(argv) -> str:
    """The task a command line runs: its --task, else the resumed run's (when it can be read), else the default."""
    named = given_task(argv)
    if named is not None:
        return named
    resume = peek(argv, "--resume")
    if resume:
        try:
            saved = runio.read_json(Path(resume) / runio.CONFIG).get("task", tasks.DEFAULT)
        except (runio.RunDirError, OSError, AttributeError):
            return tasks.DEFAULT  # the resume itself names what is wrong
        if saved in tasks.names():
            return saved
    return tasks.DEFAULT


def _resume_arguments(parser, args) -> None:
    """On --resume the run's own settings hold: a flag that contradicts them is an error."""
    saved = runio.read_json(args.resume / runio.CONFIG)
    if args.preset is not None:
        preset = evolution.PRESETS[args.preset]
        args.population = preset.population if args.population is None else args.population
        args.generations = preset.generations if args.generations is None else args.generations
    given = {
        "task": args.task,
        "treatment": args.treatment,
        "envs": args.envs,
        "seed": args.seed,
        "population": args.population,
        "steps": args.steps,
        "no-reuse": args.no_reuse or None,
    }
    have = {
        "task": saved.get("task", tasks.DEFAULT),
        "treatment": saved.get("treatment"),
        "envs": saved.get("envs"),
        "seed": saved.get("seed"),
        "population": saved.get("population"),
        "steps": (saved.get("sim") or {}).get("steps"),
        "no-reuse": not saved.get("reuse", True),
    }
    sim = saved.get("sim") or {}
    for flag, value in schedule_flags(args).items():  # a resumed run keeps its schedule: say so, never ignore
        given[flag], have[flag] = value, sim.get(flag, "linear" if flag == "schedule" else None)
    for flag, value in given.items():
        if value is not None and value != have[flag]:
            parser.error(
                f"argument --{flag}: {value} contradicts the run being resumed "
                f"({have[flag]} in {args.resume / runio.CONFIG})"
            )
    if args.out is not None and args.out.resolve() != args.resume.resolve():
        parser.error("argument --out: a resumed run writes to its own directory (--resume DIR)")


def main(argv=None) -> int:
    import_plugins(argv, PROG)
    parser = build_parser(_task_of(argv))
    args = parser.parse_args(argv)
    progress = "log" if args.quiet or not sys.stderr.isatty() else "bar"
    threads = args.threads or default_threads()
    started = time.monotonic()
    out = args.resume or args.out
    log = log_of(parser, args)
    try:
        if args.resume is not None:
            _resume_arguments(parser, args)
            out = args.resume
            print(f"resuming {out}", flush=True)
            result = evolution.resume(
                out,
                generations=args.generations,
                threads=threads,
                checkpoint_every=args.checkpoint_every,
                progress=progress,
                selection=args.selection,
                mutation=args.mutation,
                log=log,
            )
        else:
            if args.treatment is None:
                parser.error("argument --treatment: required (or --resume DIR)")
            envs = 2 if args.envs is None else args.envs
            seed = 0 if args.seed is None else args.seed
            preset_name = args.preset or "quick"
            preset = evolution.PRESETS[preset_name]
            population = args.population or preset.population
            budget = args.generations or preset.generations
            task = args.task or tasks.DEFAULT
            try:
                treatment = make_treatment(args.treatment, envs, task)
            except ValueError as exc:
                parser.error(f"argument --envs: {exc}")
            try:
                generations = evolution.target_generations(treatment, budget)
            except ValueError as exc:
                parser.error(f"argument --generations: {exc}")
            methods = runio.variant_methods(args.treatment, args.selection, args.mutation)
            name = runio.run_name(args.treatment, envs, seed, *methods)
            out = args.out or (Path("runs") / name if task == tasks.DEFAULT else Path("runs") / task / name)
            # a new run states its task's settings (a MuJoCo task's motor and observations)
            config = SimConfig() if args.steps is None else SimConfig(steps=args.steps)
            config = treatment.task.new_run_config(body_settings(config, args))
            config = schedule_config(config, args, (args.treatment,))
            treatment.check_config(config, schedule_flags(args))
            _describe(treatment, population, budget, generations, seed, threads, out, preset_name, args.steps)
            result = evolution.run(
                args.treatment,
                envs,
                seed,
                population,
                budget,
                config=config,
                threads=threads,
                reuse=not args.no_reuse,
                out=out,
                checkpoint_every=args.checkpoint_every or runio.DEFAULT_CHECKPOINT_EVERY,
                progress=progress,
                selection=args.selection,
                mutation=args.mutation,
                task=task,
                log=log,
            )
    except KeyboardInterrupt:
        print(f"\ninterrupted: {_kept(out)}", file=sys.stderr, flush=True)
        return 130
    except runio.WriteError as exc:
        print(f"{PROG}: error: {exc}; {_way_on(out, runio.remedy(exc.errno))}", file=sys.stderr)
        return 2
    except MemoryError:
        print(
            f"{PROG}: error: out of memory; {_way_on(out, 'free memory (or use a smaller --population)')}",
            file=sys.stderr,
        )
        return 2
    except OSError as exc:  # a path the run directory's own checks did not reach
        print(
            f"{PROG}: error: {runio.describe_os_error(exc)}; {_way_on(out, runio.remedy(exc.errno))}", file=sys.stderr
        )
        return 2
    except (runio.RunDirError, ValueError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    _summarise(result, time.monotonic() - started)
    return 0


def _resume_command(out) -> str:
    return f"{PROG} --resume {runio.quote(out)}"


def _completed(out) -> int | None:
    """Generations saved in `out`'s table, or None when it has none (or cannot be read)."""
    try:
        return len(runio.read_csv(Path(out) / runio.TABLE))
    except runio.RunDirError:
        return None


def _kept(out) -> str:
    """What an interrupted command leaves in `out`, and how to go on."""
    if out is None or not (Path(out) / runio.CONFIG).exists():
        return "nothing was written; run the command again"
    completed = _completed(out)
    if not completed:
        return (
            f"no generation was completed, so none is kept in {out}; {_resume_command(out)} "
            f"starts it again from generation 0"
        )
    return f"generations 0 to {completed - 1} are kept in {out}; continue with\n  {_resume_command(out)}"


def _way_on(out, remedy: str) -> str:
    """After a failed write: what is intact, and the command that continues."""
    if out is None or not (Path(out) / runio.CONFIG).exists():
        return f"nothing was written; {remedy} and run the command again"
    if (Path(out) / runio.CHECKPOINT).exists():
        kept = "the last checkpoint is intact"
    else:
        kept = "no checkpoint was written yet (resuming starts from generation 0)"
    return f"{kept}; {remedy} and run {_resume_command(out)}"


def _describe(treatment, population, budget, generations, seed, threads, out, preset_name, steps):
    paper = evolution.PRESETS["paper"]
    per = len(treatment.simulations) // treatment.envs
    spent = generations * per  # the control-equivalent generations the run spends: budget rounded down
    if per == 1:
        share = ""
    elif spent == budget:
        share = f" (half of the {budget}-generation control-equivalent budget)"
    else:
        share = (
            f" (--generations {budget} rounded down to {spent}: each {treatment.name} generation spends "
            f"{per} of the control-equivalent budget)"
        )
    print(
        ("" if treatment.task.published else f"task {treatment.task.name}: ")
        + f"{treatment.name}, E={treatment.envs} ({', '.join(treatment.env_names)}), seed {seed}: "
        f"{_count(generations, 'generation')} of {population}{share}"
        + f", {spent * population * treatment.envs:,} nominal simulations, {_count(threads, 'thread')}",
        flush=True,
    )
    if (population, budget) != (paper.population, paper.generations):
        print(
            f"scaled down from the paper (preset {preset_name}): population {population} instead of "
            f"{paper.population}, budget {budget} generations instead of {paper.generations}; "
            f"--preset paper runs the published budget",
            flush=True,
        )
    if steps is not None and steps != SimConfig().steps:
        body = "the published robot's" if treatment.task.published else "the task's"
        print(f"--steps {steps}: simulations of {steps} steps, not {body} {SimConfig().steps}", flush=True)
    print(f"writing to {out}", flush=True)


def _count(n: int, noun: str) -> str:
    """'1 generation', '3 generations'."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _summarise(result, seconds: float) -> None:
    last = result.table[-1]
    c = result.champion
    envs = ", ".join(f"{n} {f:.4f}" for n, f in zip(result.treatment.env_names, c.env_fitness))
    print(
        f"done: {_count(len(result.table), 'generation')} in {seconds:.0f} s; {last['evaluations']:,} nominal "
        f"simulations (the paper's budget count), {last['simulations']:,} actually simulated "
        f"({last['simulations'] / last['evaluations']:.0%}: a child re-runs only the simulations its "
        f"mutation can change)"
    )
    print(
        f"run champion (born in generation {c.generation}): score {c.score:.4f} (the mean fitness of "
        f"its {len(c.fitness)} simulations), worst environment {c.min_fitness:.4f} ({envs})"
    )
    print(_against_standing_still(result))
    if c.faults.any():
        names = result.treatment.env_names
        faulted = [
            f"{names[s['env']]} {'developing' if s['developmental'] else 'static'}" for s in c.simulations[c.faults]
        ]
        print(
            f"the run champion's faulted simulations: {', '.join(faulted)} (a fault's score and rank: "
            f"{doc('tasks.md')}, 'Faults')"
        )
    d = result.run_dir
    print(f"results in {d}/: {', '.join(runio.RESULT_FILES)} (columns and terms: {doc('evolution.md')})")
    print(f"load them with devcomp.runio.read_table({str(d)!r}) and devcomp.runio.read_champion({str(d)!r})")


def _against_standing_still(result) -> str:
    """The run champion against its task's zero controller (every weight 0: the quadruped stands
    still), as the reports read it: a specialist while its worst environment is below standing still."""
    from .. import analysis  # here: the analysis loads scipy, seconds of start-up

    t, c = result.treatment, result.champion
    config = runio.read_config(result.run_dir).sim
    zero = analysis.zero_controller_fitness(config, t.envs, t.task.name)
    still = analysis.stand_still_fitness(config, t.envs, t.task.name)
    each = ", ".join(f"{n} {f:.4f}" for n, f in zip(t.env_names, zero))
    worst = int(np.argmin(c.env_fitness))
    if c.min_fitness < still:
        verdict = f"a specialist: worse than standing still in {t.env_names[worst]} ({c.min_fitness:.4f} < {still:.4f})"
    else:
        verdict = f"a generalist: at least standing still in every environment (worst {c.min_fitness:.4f})"
    return f"standing still (the zero controller) scores {still:.4f} ({each}); the run champion is {verdict}"


def entry(argv=None) -> int:
    """The command as a process runs it (`python -m devcomp.experiment`, `devcomp experiment`): main()
    with SIGINT and SIGTERM as Ctrl-C, installed here, not in main(), so that callers of main() keep
    their own handlers."""
    interrupt_on_signals()
    return main(argv)
