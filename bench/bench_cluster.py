"""A study's throughput on two real Dask workers against the local pool, timed in the same run.

    python bench/bench_cluster.py                  # about 3 minutes on 2 cores
    python bench/bench_cluster.py --seeds 2 --repeats 1 --generations 10   # a smoke run

Both sides run the same study (dc and control x E = 2 x --seeds seeds, P, G, 1000-step
simulations) with `python -m devcomp.study run`, as a user would:

- pool: the default local pool, 2 workers x 1 simulator thread;
- dask: `--dask FILE` against a `dask scheduler --scheduler-file FILE` and two
  `dask worker --nthreads 1` processes on 127.0.0.1, started here as a cluster's job
  scripts would start them (the scheduler and workers are up before the clock starts,
  as on a cluster). They stay in this session: with the kernel's autogroup scheduling, a
  process in a session of its own gets a CPU share of its own against the machine's other
  sessions, which on a shared machine would favour Dask by tens of percent.

Throughput is simulations run (summed from the study's log.jsonl) per second of the
study command's wall time, start-up included; the CPU time per simulation of all of a
side's processes (the study and its pool, or the study, scheduler and workers) is printed
too, since on a shared machine wall time also measures the neighbours. The sides take
turns (pool, dask, pool, dask, ...) so that drift in the machine's load hits both; the run
directories must be byte-identical. Before the timed studies it measures what the idle
scheduler and workers use. Goal: dask within 5% of the pool.
"""

import argparse
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def study_args(args, out):
    return [
        sys.executable,
        "-m",
        "devcomp.study",
        "run",
        "--treatments",
        "dc",
        "control",
        "--envs",
        "2",
        "--seeds",
        str(args.seeds),
        "--population",
        str(args.population),
        "--generations",
        str(args.generations),
        "--quiet",
        "--out",
        str(out),
    ]


def tree(root):
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(Path(root).rglob("*")) if p.is_file()}


def timed_study(command, out, workers=None):
    """(wall seconds, simulations, CPU seconds of the study and its workers, load average during it)."""
    cpu = _children_cpu() + (workers.cpu() if workers else 0.0)
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    seconds = time.perf_counter() - start
    cpu = _children_cpu() + (workers.cpu() if workers else 0.0) - cpu
    simulations = sum(json.loads(line)["simulations"] for line in (out / "log.jsonl").read_text().splitlines())
    return seconds, simulations, cpu, os.getloadavg()[0]


def _children_cpu():
    """CPU time of every finished child process (a pool's workers are the study's children)."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


class Workers:
    """A dask scheduler and `n` single-threaded workers, each its own process group in our session."""

    def __init__(self, root: Path, n: int):
        self.file = root / "scheduler.json"
        dask = [sys.executable, "-m", "dask"]
        # Their own process groups (to stop them whole), but this session: see the docstring.
        common = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, preexec_fn=os.setpgrp, cwd=root)
        self.procs = [
            subprocess.Popen(
                dask
                + [
                    "scheduler",
                    "--scheduler-file",
                    str(self.file),
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                ],
                **common,
            )
        ]
        try:
            deadline = time.monotonic() + 60
            while not self.file.exists():
                if time.monotonic() > deadline:
                    raise RuntimeError("the scheduler wrote no scheduler file in 60 s")
                time.sleep(0.05)
            for k in range(n):
                self.procs.append(
                    subprocess.Popen(
                        dask
                        + [
                            "worker",
                            "--scheduler-file",
                            str(self.file),
                            "--nthreads",
                            "1",
                            "--nworkers",
                            "1",
                            "--host",
                            "127.0.0.1",
                            "--no-dashboard",
                            "--local-directory",
                            str(root / f"w{k}"),
                        ],
                        **common,
                    )
                )
            from distributed import Client

            with Client(scheduler_file=str(self.file), timeout=60) as client:
                client.wait_for_workers(n, timeout=60)
        except BaseException:
            self.close()
            raise

    def cpu(self):
        """CPU seconds so far of the scheduler and the workers (each a nanny and its worker process)."""
        import psutil

        total = 0.0
        for proc in self.procs:
            try:
                top = psutil.Process(proc.pid)
                for p in [top] + top.children(recursive=True):
                    t = p.cpu_times()
                    total += t.user + t.system
            except psutil.NoSuchProcess:
                pass
        return total

    def close(self):
        for proc in self.procs:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in self.procs:
            try:
                proc.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


SIDES = ("pool", "dask")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--population", type=int, default=10)
    parser.add_argument("--generations", type=int, default=16, help="control-equivalent budget")
    parser.add_argument("--repeats", type=int, default=3, help="timed studies per side, alternating")
    parser.add_argument("--idle", type=float, default=10.0, help="seconds to measure idle Dask's CPU use")
    args = parser.parse_args()

    with tempfile.TemporaryDirectory(prefix="bench-cluster-") as tmp:
        root = Path(tmp)
        workers = Workers(root, 2)
        try:
            # Dask's floor: what the scheduler and the workers use doing nothing
            time.sleep(2)
            before, start = workers.cpu(), time.perf_counter()
            time.sleep(args.idle)
            idle = (workers.cpu() - before) / (time.perf_counter() - start)
            print(f"idle scheduler and 2 workers: {100 * idle:.1f}% of one core", flush=True)
            rates = {side: [] for side in SIDES}
            seconds = {side: [] for side in SIDES}
            cpu_per_sim = {side: [] for side in SIDES}
            trees = {}
            for r in range(args.repeats):
                for side in SIDES:
                    out = root / f"{side}{r}"
                    extra = ["--dask", str(workers.file)] if side == "dask" else []
                    wall, simulations, cpu, load = timed_study(
                        study_args(args, out) + extra, out, workers if side == "dask" else None
                    )
                    seconds[side].append(wall)
                    rates[side].append(simulations / wall)
                    cpu_per_sim[side].append(1e3 * cpu / simulations)
                    trees.setdefault(side, tree(out / "runs"))
                    print(
                        f"{side} {r}: {wall:6.1f} s, {simulations} simulations, {simulations / wall:6.2f} "
                        f"sims/s, {1e3 * cpu / simulations:5.1f} CPU ms/sim, load average {load:.2f}",
                        flush=True,
                    )
        finally:
            workers.close()
    identical = trees["pool"] == trees["dask"]
    pool, dask = max(rates["pool"]), max(rates["dask"])
    runs = 2 * args.seeds
    print(
        f"\nbench_cluster: {runs} runs (dc, control x E=2 x {args.seeds} seeds), P={args.population}, "
        f"G={args.generations}, 1000-step simulations; best of {args.repeats}"
    )
    print(f"local pool, 2 workers x 1 thread    {pool:7.2f} sims/s  (walls {_walls(seconds['pool'])})")
    print(f"dask, 2 worker processes over TCP   {dask:7.2f} sims/s  (walls {_walls(seconds['dask'])})")
    print(f"dask / pool                         {dask / pool:7.3f}  (goal >= 0.95)")
    print(f"idle Dask (scheduler, 2 workers)    {100 * idle:7.1f}% of one core")
    cpu = " / ".join(f"{min(cpu_per_sim[side]):5.1f}" for side in SIDES)
    print(f"CPU ms per simulation, {' / '.join(SIDES)}  {cpu}  (best of each; every process of a side)")
    print(f"run directories byte-identical      {'yes' if identical else 'NO'}")
    return 0 if identical else 1


def _walls(values):
    return ", ".join(f"{v:.1f} s" for v in values)


if __name__ == "__main__":
    sys.exit(main())
