"""The evolution engine's cost around the simulator.

    python bench/bench_evolution.py                 # both parts, about 4 minutes on 2 cores
    python bench/bench_evolution.py --part reuse    # simulations run per nominal evaluation only
    python bench/bench_evolution.py --part timing   # overhead share and generations per minute only
    python bench/bench_evolution.py --part paper-reuse   # DC at E = 2 and 4 over the paper's 750 generations

reuse: every treatment at E = 1..4 on short simulations (--reuse-steps), reporting
simulations actually run / nominal evaluations. DC and reverse DC expect about
3 / (2 (E + 1)) before clones: a mutation of the base (DC) or of the shared target
(reverse DC) re-runs all 2E simulations, any other sheet one.

paper-reuse: the same share for DC over the paper's generation count (G = 1500, so 750
generations), where the issue sets goals (at most 55% at E = 2, 35% at E = 4); clones grow
as weights reach +/-1 over a long run. A smaller population and short simulations keep it
to a few minutes.

timing: every treatment at P = 200, E = 2 with the published 1000-step simulations
for a few generations, writing a checkpoint every generation (the worst case).
A generation's wall time runs from one evaluator call's start to the next; the
time outside the evaluator is everything else (mutation, selection, bookkeeping,
files). Goal: under 3%.
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

import devcomp
from devcomp import evolution
from devcomp.sim import default_threads
from devcomp.treatments import TREATMENTS, make_treatment


def reuse_part(args):
    config = devcomp.SimConfig(steps=args.reuse_steps)
    print(
        f"## simulations run per nominal evaluation: P={args.reuse_population}, budget "
        f"{args.reuse_generations} control-equivalent generations, {args.reuse_steps}-step simulations"
    )
    print("| treatment | E=1 | E=2 | E=3 | E=4 |")
    print("|---|---|---|---|---|")
    for name in TREATMENTS:
        cells = []
        for envs in (1, 2, 3, 4):
            result = evolution.run(
                name,
                envs,
                seed=1,
                population=args.reuse_population,
                generations=args.reuse_generations,
                config=config,
                threads=args.threads,
            )
            last = result.table[-1]
            ratio = last["simulations"] / last["evaluations"]
            if make_treatment(name, envs).developmental:
                cells.append(f"{ratio:.3f} (no clones: {3 / (2 * (envs + 1)):.3f})")
            else:
                cells.append(f"{ratio:.3f}")
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)


def paper_reuse_part(args):
    config = devcomp.SimConfig(steps=args.reuse_steps)
    print(
        f"## DC over the paper's budget of 1500 control-equivalent generations (750 generations), "
        f"P={args.reuse_population}, {args.reuse_steps}-step simulations"
    )
    print("| E | simulations run / nominal | goal |")
    print("|---|---|---|")
    for envs, goal in ((2, 0.55), (4, 0.35)):
        result = evolution.run(
            "dc", envs, seed=1, population=args.reuse_population, generations=1500, config=config, threads=args.threads
        )
        last = result.table[-1]
        print(f"| {envs} | {last['simulations'] / last['evaluations']:.3f} | <= {goal} |", flush=True)


class TimedEvaluator:
    def __init__(self, threads):
        self.threads, self.calls = threads, []

    def __call__(self, bases, targets, envs, config=None, threads=None):
        start = time.perf_counter()
        result = devcomp.evaluate_batch(bases, targets, envs, config=config, threads=self.threads)
        self.calls.append((start, time.perf_counter(), len(envs)))
        return result


def timing_part(args):
    print(
        f"## P={args.population}, E={args.envs}, 1000-step simulations, {args.threads} threads, "
        f"{args.generations} generations each, checkpoint every generation"
    )
    print(
        "| treatment | generation 0 | later generations (mean) | simulations per later generation "
        "| generations per minute (later) | time outside the evaluator |"
    )
    print("|---|---|---|---|---|---|")
    for name in args.treatments:
        timed = TimedEvaluator(args.threads)
        per = len(make_treatment(name, args.envs).simulations) // args.envs
        with tempfile.TemporaryDirectory() as tmp:
            begin = time.perf_counter()
            evolution.run(
                name,
                args.envs,
                seed=1,
                population=args.population,
                generations=args.generations * per,
                evaluator=timed,
                out=Path(tmp) / "run",
                checkpoint_every=1,
            )
            end = time.perf_counter()
        starts = [begin] + [c[0] for c in timed.calls[1:]] + [end]
        walls = np.diff(starts)
        inside = np.array([c[1] - c[0] for c in timed.calls])
        outside = (walls - inside).sum() / walls.sum()
        later = walls[1:].mean()
        sims = np.mean([c[2] for c in timed.calls[1:]])
        print(
            f"| {name} | {walls[0]:.1f} s | {later:.1f} s | {sims:.0f} | {60 / later:.1f} "
            f"| {outside:.2%} (worst generation {np.max((walls - inside) / walls):.2%}) |",
            flush=True,
        )

    # the same bookkeeping with an evaluator that costs nothing: the absolute overhead
    def instant(bases, targets, envs, config=None, threads=None):
        return np.full(len(envs), 0.11), np.zeros(len(envs), dtype=bool)

    for name in ("control", "dc"):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            result = evolution.run(
                name,
                args.envs,
                seed=1,
                population=args.population,
                generations=100,
                evaluator=instant,
                out=Path(tmp) / "run",
                checkpoint_every=1,
            )
            seconds = time.perf_counter() - start
        print(
            f"{name}: engine alone, {len(result.table)} generations of P={args.population} with a "
            f"checkpoint each: {1e3 * seconds / len(result.table):.1f} ms per generation",
            flush=True,
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--part", choices=["reuse", "paper-reuse", "timing", "both"], default="both")
    parser.add_argument(
        "--treatments", nargs="+", choices=TREATMENTS, default=list(TREATMENTS), help="treatments to time (timing)"
    )
    parser.add_argument("--threads", type=int, default=default_threads())
    parser.add_argument("--population", type=int, default=200)
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--generations", type=int, default=3, help="generations per treatment (timing)")
    parser.add_argument("--reuse-population", type=int, default=40)
    parser.add_argument("--reuse-generations", type=int, default=100)
    parser.add_argument("--reuse-steps", type=int, default=20)
    args = parser.parse_args()
    print(f"bench_evolution: devcomp {devcomp.__version__}, {args.threads} threads")
    if args.part in ("reuse", "both"):
        reuse_part(args)
    if args.part == "paper-reuse":
        paper_reuse_part(args)
    if args.part in ("timing", "both"):
        timing_part(args)


if __name__ == "__main__":
    main()
