"""What sending a run to MLflow costs (--log mlflow), against the same run unlogged.

    python bench/bench_logging.py                      # the README's default run: dc, E = 3, quick preset
    python bench/bench_logging.py --generations 20     # a shorter check

Runs the same run three times: unlogged, logged to a local file store, and logged to an
`mlflow server` this script starts on 127.0.0.1 (SQLite store). Reports each run's wall time and
its ratio to the unlogged one, the process's CPU seconds (every thread) and their ratio, the
seconds the engine's thread spent in the tracker's calls (`Tracking.generation` and `close`: a
row queued, the end waited for), and the CPU seconds of the thread that sends (MLflow's client and
its requests), by that thread's own clock. The last two are what logging adds; unlike the whole
runs' ratios they hold on a machine busy with other work. Goal: at most 2% over the unlogged run.
Needs pip install 'devcomp[track]'.
"""

from __future__ import annotations

import argparse
import resource
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from devcomp import evolution, loggers
from devcomp.sim import default_threads


def start_server(root: Path) -> tuple[subprocess.Popen, str]:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    command = [sys.executable, "-m", "mlflow", "server", "--host", "127.0.0.1", "--port", str(port), "--workers", "1"]
    command += ["--backend-store-uri", f"sqlite:///{root}/db.sqlite", "--default-artifact-root", str(root / "art")]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 180
    while True:
        try:
            urllib.request.urlopen(url + "/health", timeout=2).close()
            return process, url
        except OSError:
            if process.poll() is not None or time.monotonic() > deadline:
                raise SystemExit("mlflow server did not start") from None
            time.sleep(0.5)


class EngineSide:
    """Seconds the engine's thread spends in the tracker's calls, and the CPU seconds of the
    sending thread (its own clock: what logging adds, whatever else the machine runs)."""

    def __init__(self):
        self.seconds = self.sender_cpu = 0.0
        self.generation, self.close = loggers.Tracking.generation, loggers.Tracking.close
        self.send = loggers.Tracking._send
        bench = self

        def send(self, *args):  # the sending thread's whole body, so its clock at the end is its CPU
            try:
                bench.send(self, *args)
            finally:
                bench.sender_cpu += time.thread_time()

        def generation(self, row):
            started = time.perf_counter()
            bench.generation(self, row)
            bench.seconds += time.perf_counter() - started

        def close(self, champion, complete, timeout=loggers.FINISH_TIMEOUT):
            started = time.perf_counter()
            bench.close(self, champion, complete, timeout)
            bench.seconds += time.perf_counter() - started

        loggers.Tracking.generation, loggers.Tracking.close = generation, close
        loggers.Tracking._send = send


def _cpu() -> float:
    """CPU seconds of this process so far, every thread (the simulator's and the sender's): less
    swayed than wall time by other work on the machine."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--treatment", default="dc")
    p.add_argument("--envs", type=int, default=3)
    p.add_argument("--population", type=int, default=evolution.PRESETS["quick"].population)
    p.add_argument("--generations", type=int, default=evolution.PRESETS["quick"].generations)
    p.add_argument("--threads", type=int, default=default_threads())
    p.add_argument("--repeats", type=int, default=1, help="rounds of the three runs, interleaved (median ratio)")
    args = p.parse_args()
    side = EngineSide()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        server, url = start_server(root / "server")
        try:
            cases = [("unlogged", None), ("local store", ("mlflow", str(root / "mlruns"))), ("server", ("mlflow", url))]
            times: dict[str, list[float]] = {name: [] for name, _ in cases}
            cpus: dict[str, list[float]] = {name: [] for name, _ in cases}  # this process's, every thread
            print(
                f"{args.treatment} E={args.envs} P={args.population} G={args.generations}, "
                f"{args.threads} simulator threads"
            )
            for round_ in range(args.repeats):
                for name, log in cases:
                    side.seconds = side.sender_cpu = 0.0
                    out = root / f"{name.replace(' ', '-')}-{round_}"
                    started, cpu = time.perf_counter(), _cpu()
                    result = evolution.run(
                        args.treatment,
                        args.envs,
                        1,
                        args.population,
                        args.generations,
                        threads=args.threads,
                        out=out,
                        log=log,
                    )
                    times[name].append(time.perf_counter() - started)
                    cpus[name].append(_cpu() - cpu)
                    base = times["unlogged"][-1]
                    print(
                        f"{name:12s} {times[name][-1]:8.2f} s  ratio {times[name][-1] / base:.4f}  "
                        f"CPU {cpus[name][-1]:8.2f} s  ratio {cpus[name][-1] / cpus['unlogged'][-1]:.4f}  "
                        f"engine thread in tracker calls {side.seconds:.3f} s ({side.seconds / base:.2%})  "
                        f"sender thread CPU {side.sender_cpu:.3f} s ({side.sender_cpu / cpus['unlogged'][-1]:.2%} "
                        f"of the unlogged run's CPU)  "
                        f"{len(result.table)} generations",
                        flush=True,
                    )
                    # logging never changes a run
                    plain = root / f"unlogged-{round_}" / "generations.csv"
                    assert (out / "generations.csv").read_bytes() == plain.read_bytes()
            for name in ("local store", "server"):
                wall = statistics.median(t / u for t, u in zip(times[name], times["unlogged"]))
                print(f"{name}: median ratio to unlogged {wall:.4f} over {len(times[name])} round(s)")
                cpu = statistics.median(t / u for t, u in zip(cpus[name], cpus["unlogged"]))
                print(f"{name}: median CPU ratio to unlogged {cpu:.4f}")
        finally:
            server.terminate()
            server.wait(30)


if __name__ == "__main__":
    main()
