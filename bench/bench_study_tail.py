"""A study's tail: what sharing the local pool's cores among the runs going saves.

    python bench/bench_study_tail.py                  # about a minute on 2 cores
    python bench/bench_study_tail.py --generations 40 # longer runs, the same ratio

One control and one DC run of the same seed (published 1000-step robot): the DC run
simulates about a quarter of what the control run does, so on a 2-worker pool it
finishes first and the control run is left alone. With `--threads 1` per run that
run finishes on one core while the other idles; by default (threads=None) it takes
up both from its next generation. Both ways run back to back in this process, so
the wall-time ratio shared / fixed compares like with like. The run directories of
the two ways are also compared byte for byte (results do not depend on threads).
"""

import argparse
import filecmp
import tempfile
import time
from pathlib import Path

from devcomp import study
from devcomp.sim import default_threads


def timed(s: study.Study, out: Path, threads):
    started = time.perf_counter()
    summary = study.run_study(s, out, workers=2, threads=threads)
    assert not summary.failed and not summary.interrupted
    return time.perf_counter() - started, {r["run"]: r["threads"] for r in study.read_log(out)}


def same_runs(a: Path, b: Path) -> bool:
    for path in sorted((a / "runs").rglob("*")):
        if path.is_file() and not filecmp.cmp(path, b / "runs" / path.relative_to(a / "runs"), shallow=False):
            return False
    return True


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=20)
    parser.add_argument("--generations", type=int, default=20)
    args = parser.parse_args()
    s = study.Study(("control", "dc"), (2,), (0,), args.population, args.generations)
    with tempfile.TemporaryDirectory() as tmp:
        fixed, fixed_threads = timed(s, Path(tmp) / "fixed", 1)
        shared, shared_threads = timed(s, Path(tmp) / "shared", None)
        same = same_runs(Path(tmp) / "fixed", Path(tmp) / "shared")
    print(f"## a study's tail: control + DC, E = 2, P = {args.population}, G = {args.generations}, 2 workers")
    print(f"{default_threads()} cores")
    print("| pool | wall s | mean threads, control | mean threads, dc |")
    print("|---|---|---|---|")
    for name, wall, threads in (("1 thread per run", fixed, fixed_threads), ("shared", shared, shared_threads)):
        print(f"| {name} | {wall:.1f} | {threads['control-E2-seed0']:.2f} | {threads['dc-E2-seed0']:.2f} |")
    print(f"shared / fixed wall time: **{shared / fixed:.3f}**; run directories byte-identical: {same}")


if __name__ == "__main__":
    main()
