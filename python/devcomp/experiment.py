"""python -m devcomp.experiment: evolve one treatment and write its run directory.

    python -m devcomp.experiment --treatment dc --envs 3            # quick preset, about 2 minutes
    python -m devcomp.experiment --treatment control --envs 2 --preset paper --seed 7
    python -m devcomp.experiment --resume runs/dc-E3-seed0          # continue an interrupted run
"""
from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path
from typing import Optional

from . import evolution, mutation as mutation_mod, runio, selection as selection_mod, treatments
from .sim import ENVIRONMENTS, SimConfig, default_threads
from .arguments import add_schedule_arguments, schedule_config
from .study.model import Variant
from .treatments import make_treatment

PROG = "python -m devcomp.experiment"


def _integer(minimum: int, maximum: Optional[int] = None):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < minimum or (maximum is not None and value > maximum):
            span = f"from {minimum} to {maximum}" if maximum is not None else f"at least {minimum}"
            raise argparse.ArgumentTypeError(f"must be an integer {span}, got {value}")
        return value
    return parse


def build_parser() -> argparse.ArgumentParser:
    quick, paper = evolution.PRESETS["quick"], evolution.PRESETS["paper"]
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Evolve the GECCO 2018 quadruped under one treatment (control, developmental "
                    "compression, random search or reverse DC) and write a run directory: "
                    "config.json, generations.csv, champion.npz, champions.npz, checkpoint.npz.",
        epilog="Budgets: --generations is the control-equivalent budget G. Control and random run G "
               "generations; dc and reverse-dc simulate twice per environment and run G/2, so every "
               "treatment spends G*P*E nominal simulations.")
    p.add_argument("--treatment", choices=treatments.names(), help="required unless --resume")
    p.add_argument("--selection", choices=selection_mod.names(),
                   help="selection method (default: the treatment's own; the published one is truncation)")
    p.add_argument("--mutation", choices=mutation_mod.names(),
                   help="mutation operator (default: the treatment's own; the published one is 'published')")
    p.add_argument("--envs", type=_integer(1, len(ENVIRONMENTS)), metavar="E",
                   help=f"number of environments, 1-{len(ENVIRONMENTS)}: uses environments 0..E-1 "
                        f"({', '.join(e.name for e in ENVIRONMENTS)}) (default: 2)")
    p.add_argument("--seed", type=_integer(0), metavar="S", help="determines the whole run (default: 0)")
    p.add_argument("--population", type=_integer(1), metavar="P",
                   help=f"population size (quick: {quick.population}, paper: {paper.population})")
    p.add_argument("--generations", type=_integer(1), metavar="G",
                   help=f"control-equivalent budget; dc and reverse-dc run G/2 generations "
                        f"(quick: {quick.generations}, paper: {paper.generations})")
    p.add_argument("--preset", choices=sorted(evolution.PRESETS),
                   help=f"quick (default): P={quick.population}, G={quick.generations}, about two "
                        f"minutes for dc at E=3 on 2 cores; paper: the published P={paper.population}, "
                        f"G={paper.generations} (core-hours)")
    p.add_argument("--threads", type=_integer(1), metavar="N", help="simulator threads (default: all cores); "
                   "results are identical whatever N is")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="run directory (default: runs/{treatment}-E{E}-seed{seed})")
    p.add_argument("--checkpoint-every", type=_integer(1), metavar="K",
                   help="write a checkpoint and the results every K generations (default: 10; on "
                        "--resume: the run's own)")
    p.add_argument("--resume", type=Path, metavar="DIR",
                   help="continue the run in DIR from its checkpoint; --generations may extend it")
    p.add_argument("--steps", type=_integer(1), metavar="T",
                   help="simulation length in steps (default: 1000). Anything else departs from the "
                        "published robot: for smoke tests only")
    add_schedule_arguments(p)
    p.add_argument("--no-reuse", action="store_true",
                   help="simulate every simulation, even those a child shares with its parent "
                        "(identical results, slower; for checking)")
    p.add_argument("--quiet", action="store_true", help="plain log lines instead of a progress bar")
    return p


def _resume_arguments(parser, args) -> None:
    """On --resume the run's own settings hold: a flag that contradicts them is an error."""
    saved = runio.read_json(args.resume / runio.CONFIG)
    if args.preset is not None:
        preset = evolution.PRESETS[args.preset]
        args.population = preset.population if args.population is None else args.population
        args.generations = preset.generations if args.generations is None else args.generations
    given = {"treatment": args.treatment, "envs": args.envs, "seed": args.seed,
             "population": args.population, "steps": args.steps,
             "no-reuse": args.no_reuse or None}
    have = {"treatment": saved.get("treatment"), "envs": saved.get("envs"), "seed": saved.get("seed"),
            "population": saved.get("population"), "steps": (saved.get("sim") or {}).get("steps"),
            "no-reuse": not saved.get("reuse", True)}
    for flag, value in given.items():
        if value is not None and value != have[flag]:
            parser.error(f"argument --{flag}: {value} contradicts the run being resumed "
                         f"({have[flag]} in {args.resume / runio.CONFIG})")
    if args.out is not None and args.out.resolve() != args.resume.resolve():
        parser.error("argument --out: a resumed run writes to its own directory (--resume DIR)")


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    progress = "log" if args.quiet else "bar"
    threads = args.threads or default_threads()
    started = time.monotonic()
    out = args.resume or args.out
    try:
        if args.resume is not None:
            _resume_arguments(parser, args)
            out = args.resume
            print(f"resuming {out}", flush=True)
            result = evolution.resume(out, generations=args.generations, threads=threads,
                                      checkpoint_every=args.checkpoint_every, progress=progress,
                                      selection=args.selection, mutation=args.mutation)
        else:
            if args.treatment is None:
                parser.error("argument --treatment: required (or --resume DIR)")
            envs = 2 if args.envs is None else args.envs
            seed = 0 if args.seed is None else args.seed
            preset_name = args.preset or "quick"
            preset = evolution.PRESETS[preset_name]
            population = args.population or preset.population
            budget = args.generations or preset.generations
            treatment = make_treatment(args.treatment, envs)
            generations = treatment.generations(budget)
            if generations < 1:
                parser.error(f"argument --generations: must be at least 2 for {args.treatment}, which "
                             f"runs half the control-equivalent budget; got {budget}")
            variant = Variant.make(args.treatment, args.selection, args.mutation)
            out = args.out or Path("runs") / f"{variant.name}-E{envs}-seed{seed}"
            config = schedule_config(SimConfig() if args.steps is None else SimConfig(steps=args.steps), args)
            _describe(treatment, population, budget, generations, seed, threads, out, preset_name,
                      args.steps)
            result = evolution.run(args.treatment, envs, seed, population, budget, config=config,
                                   threads=threads, reuse=not args.no_reuse, out=out,
                                   checkpoint_every=args.checkpoint_every or runio.DEFAULT_CHECKPOINT_EVERY,
                                   progress=progress, selection=args.selection, mutation=args.mutation)
    except KeyboardInterrupt:
        print(f"\ninterrupted: the last completed generation is kept in {out}; continue with\n"
              f"  {PROG} --resume {out}", file=sys.stderr, flush=True)
        return 130
    except (runio.RunDirError, ValueError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    _summarise(result, time.monotonic() - started)
    return 0


def _describe(treatment, population, budget, generations, seed, threads, out, preset_name, steps):
    paper = evolution.PRESETS["paper"]
    per = len(treatment.simulations) // treatment.envs
    print(f"{treatment.name}, E={treatment.envs} ({', '.join(treatment.env_names)}), seed {seed}: "
          f"{generations} generations of {population}"
          + (f" (half of the {budget}-generation control-equivalent budget)" if per == 2 else "")
          + f", {budget * population * treatment.envs:,} nominal simulations, {threads} threads",
          flush=True)
    if (population, budget) != (paper.population, paper.generations):
        print(f"scaled down from the paper (preset {preset_name}): population {population} instead of "
              f"{paper.population}, budget {budget} generations instead of {paper.generations}; "
              f"--preset paper runs the published budget", flush=True)
    if steps is not None and steps != SimConfig().steps:
        print(f"--steps {steps}: simulations of {steps} steps, not the published robot's "
              f"{SimConfig().steps}", flush=True)
    print(f"writing to {out}", flush=True)


def _summarise(result, seconds: float) -> None:
    last = result.table[-1]
    c = result.champion
    envs = ", ".join(f"{n} {f:.4f}" for n, f in zip(result.treatment.env_names, c.env_fitness))
    print(f"done: {len(result.table)} generations, {last['evaluations']:,} evaluations, "
          f"{last['simulations']:,} simulated ({last['simulations'] / last['evaluations']:.0%}), "
          f"{seconds:.0f} s")
    print(f"run champion (born in generation {c.generation}): score {c.score:.4f}, "
          f"worst environment {c.min_fitness:.4f} ({envs})")
    d = result.run_dir
    print(f"results in {d}/: {', '.join(runio.RESULT_FILES)}")
    print(f"load them with devcomp.evolution.load_table({str(d)!r}) and "
          f"devcomp.evolution.load_champion({str(d)!r})")


def _interrupt(signum, frame):
    raise KeyboardInterrupt(signal.Signals(signum).name)


if __name__ == "__main__":
    # A batch scheduler stops a job with SIGTERM: treat it as Ctrl-C, which saves the last
    # completed generation. Installed here, not in main(), so callers keep their own handlers.
    signal.signal(signal.SIGTERM, _interrupt)
    sys.exit(main())
