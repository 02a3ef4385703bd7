"""The observation scaling of the MuJoCo tasks: each element's mean and standard deviation over a
fixed calibration, which the tasks store in their definitions (devcomp/tasks/mujoco/bodies.py, Body's
observation_mean and observation_sd; docs/tasks.md, "Observations").

    python scripts/calibrate_tasks.py            # print each task's constants
    python scripts/calibrate_tasks.py --check    # exit 1 unless they equal the stored ones

The calibration: GENOMES genomes drawn as generation 0 is (each weight clip(N(0, 1), -1, 1),
numpy's default_rng(SEED)), each one sheet held static, genome g in environment g mod E at the
task's largest E, under the servo with raw observations, SimConfig.steps (1000) steps or until the
episode ends. Every observation the network sensed, in every step of every episode, counts once:
mean and standard deviation (numpy, population sd) per element. The episode is the core's, bit for
bit the same on every machine, so the constants are too.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from devcomp import tasks
from devcomp.evolution.engine import initial_genomes
from devcomp.sim import SimConfig

GENOMES = 20
SEED = 2018
#: the tasks calibrated, and those that share a calibrated body
CALIBRATED = ("cheetah-dir", "ant-dir")


def calibrate(name: str, genomes: int = GENOMES, seed: int = SEED, steps: int | None = None):
    """(mean, sd) of each observation element over the calibration, as tuples of floats."""
    task = tasks.get(name)
    envs = task.max_envs
    config = SimConfig(motor="servo", observations="raw", **({} if steps is None else {"steps": steps}))
    sheets = initial_genomes(np.random.default_rng(seed), genomes, 1, task.shape(envs))[:, 0]
    observed = task.body.observations
    sensed = [
        task.replay(envs, w, None, g % envs, config).arrays["sensors"][:, :observed] for g, w in enumerate(sheets)
    ]
    o = np.concatenate(sensed)
    return tuple(float(x) for x in o.mean(axis=0)), tuple(float(x) for x in o.std(axis=0))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true", help="compare with the stored constants")
    args = parser.parse_args(argv)
    differ = []
    for name in CALIBRATED:
        mean, sd = calibrate(name)
        body = tasks.get(name).body
        if args.check:
            if (mean, sd) != (body.observation_mean, body.observation_sd):
                differ.append(name)
            continue
        print(f"# {name}")
        print(f"observation_mean={mean!r},")
        print(f"observation_sd={sd!r},")
    if differ:
        print(f"the stored observation calibration differs from the script's: {', '.join(differ)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
