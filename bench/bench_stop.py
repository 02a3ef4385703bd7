"""How long a run takes to exit after SIGTERM (docs/failures.md: "The stop is prompt").

    python bench/bench_stop.py                          # ant-dir-full, E = 4, P = 12: 0.25-0.4 s episodes
    python bench/bench_stop.py --task quadruped --steps 20000

Starts `python -m devcomp.experiment` on the task, waits until generation 0 is saved, sends SIGTERM
at a point spread over the following generation (so it lands inside episodes), and times the
process from the signal to its exit. Reports each round and the median and largest. Needs the
tasks extra for a MuJoCo task.
"""

from __future__ import annotations

import argparse
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def one_stop(args: argparse.Namespace, out: Path, delay: float) -> float:
    command = [sys.executable, "-m", "devcomp.experiment", "--task", args.task, "--treatment", "control"]
    command += ["--envs", str(args.envs), "--population", str(args.population), "--generations", "50"]
    command += ["--checkpoint-every", "1", "--quiet", "--out", str(out)]
    if args.steps:
        command += ["--steps", str(args.steps)]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    table = out / "generations.csv"
    while not (table.exists() and len(table.read_text().splitlines()) >= 2):
        if process.poll() is not None:
            raise SystemExit(f"the run ended before its first generation: {process.stderr.read()}")
        time.sleep(0.01)
    time.sleep(delay)
    sent = time.monotonic()
    process.send_signal(signal.SIGTERM)
    process.wait(600)
    stopped = time.monotonic() - sent
    if process.returncode != 130:
        raise SystemExit(f"exit {process.returncode}, not 130: {process.stderr.read()}")
    return stopped


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="ant-dir-full")
    p.add_argument("--envs", type=int, default=4)
    p.add_argument("--population", type=int, default=12)
    p.add_argument("--steps", type=int, default=0, help="steps a simulation (default: the task's)")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--spread", type=float, default=2.0, help="seconds over which the signal's moment is spread")
    args = p.parse_args()
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.rounds):
            delay = args.spread * (k + 0.5) / args.rounds
            times.append(one_stop(args, Path(tmp) / f"run{k}", delay))
            print(f"round {k}: SIGTERM {delay:.2f} s after generation 0 was saved, exit 130 after {times[-1]:.3f} s")
    median, largest = statistics.median(times), max(times)
    print(f"{args.task} E={args.envs} P={args.population}: median {median:.3f} s, largest {largest:.3f} s")


if __name__ == "__main__":
    main()
