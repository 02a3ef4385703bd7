"""The memory check counts the task's controller shape: the estimate of a MuJoCo run bounds its
measured peak resident memory from above, and not by more than a few times (the quadruped's
40 weights a sheet would underestimate it)."""

import json
import subprocess
import sys

import pytest

from devcomp import evolution, treatments

MEASURE = """
import json, sys, tempfile
from devcomp import SimConfig, evolution
task, envs, small, large = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])


def status(field):  # bytes, from /proc/self/status (Linux: kB)
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) * 1024 for line in f if line.startswith(field + ":"))


def run(population):
    with tempfile.TemporaryDirectory() as d:
        evolution.run("dc", envs, 0, population, 2, config=SimConfig(steps=5), out=d + "/r", threads=1, task=task)


run(small)  # first: what any run holds (imports, the model, the simulator)
base = status("VmRSS")
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")  # the peak (VmHWM) starts again from here
run(large)
print(json.dumps([base, status("VmHWM")]))
"""


def test_the_estimate_bounds_a_mujoco_runs_measured_peak(tmp_path):
    pytest.importorskip("mujoco")
    task, envs, small, large = "cheetah-dir", 2, 50, 1600
    done = subprocess.run(
        [sys.executable, "-c", MEASURE, task, str(envs), str(small), str(large)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    if done.returncode != 0 and "clear_refs" in done.stderr:
        pytest.skip("this kernel does not let a process reset its peak memory (/proc/self/clear_refs)")
    assert done.returncode == 0, done.stderr
    low, high = json.loads(done.stdout)
    measured = high - low  # what the large population adds at its peak
    t = treatments.make_treatment("dc", envs, task)
    assert t.genome_shape == (3, 18, 6)

    def estimate(population, genome):
        return evolution.memory.memory_needed(population, genome, len(t.simulations), t.generations(2))

    estimated = estimate(large, t.genome_shape) - estimate(small, t.genome_shape)
    assert measured <= estimated <= 3 * measured, (measured, estimated)
    # counted as the quadruped's 5 x 8 sheets, the estimate falls short of the measured peak
    assert estimate(large, t.sheets) - estimate(small, t.sheets) < measured
