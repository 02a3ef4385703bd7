"""Simulations per second from Python: a loop of evaluate() against the batch call.

    python bench/bench_sim.py [--sims 24] [--repeats 3]

evaluate() is one native call per simulation, so its loop is the native
per-simulation cost plus a few microseconds of Python. The batch call on one
thread should match it (goal: within 3%); on all cores it should scale
(goal: 2 threads at least 1.8x one thread on 2 cores).
"""

import argparse
import time

import numpy as np

import devcomp
from devcomp.sim import default_threads


def best_rate(run, n, repeats):
    """Simulations per second, best of `repeats` (the least disturbed run)."""
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = max(best, n / (time.perf_counter() - start))
    return best


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sims", type=int, default=24, help="simulations per timed call")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()

    rng = np.random.default_rng(2018)
    bases = np.clip(rng.normal(size=(args.sims, 5, 8)), -1, 1)
    envs = np.arange(args.sims) % 4
    cores = default_threads()

    loop = best_rate(lambda: [devcomp.evaluate(b, env=int(e)) for b, e in zip(bases, envs)], args.sims, args.repeats)
    one = best_rate(lambda: devcomp.evaluate_batch(bases, envs=envs, threads=1), args.sims, args.repeats)
    many = best_rate(lambda: devcomp.evaluate_batch(bases, envs=envs, threads=cores), args.sims, args.repeats)

    print(f"bench_sim: {args.sims} simulations of {devcomp.SimConfig().steps} steps, best of {args.repeats}")
    print(f"evaluate() loop            {loop:8.2f} sims/s  ({1e3 / loop:6.2f} ms/sim)")
    print(f"evaluate_batch, 1 thread   {one:8.2f} sims/s  ({1e3 / one:6.2f} ms/sim)")
    print(f"evaluate_batch, {cores} threads  {many:8.2f} sims/s")
    print(f"batch 1 thread / loop      {one / loop:8.3f}  (goal >= 0.97)")
    print(f"{cores} threads / 1 thread       {many / one:8.3f}  (goal >= 1.8 on 2 cores)")


if __name__ == "__main__":
    main()
