"""What a MuJoCo task's simulation costs against MuJoCo's own step (docs/performance.md).

    python bench/bench_tasks.py [--rounds 20] [--sims 8] [--steps 1000]

For each task, one devcomp simulation (one C++ episode: reset, network, observation, reward and
fault checks, through `task.evaluate_batch` on one thread) against a Python loop of `mujoco.mj_step`
over the same physics steps with the same controls (those the devcomp episode recorded), on the
task's own model, in one process: the two alternate round after round (the order swapped every
round), and each round's ratio devcomp / mj_step loop is one paired sample. The median ratio and
its spread are printed, wall and thread CPU time (goal: <= 1.3). The loop's states are checked to
be the episode's, bit for bit. Then simulations per second of a batch on 1 and 2 threads.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from devcomp import tasks
from devcomp.sim import SimConfig


def genome(task, envs, seed, scale):
    rng = np.random.default_rng(seed)
    shape = task.shape(envs)
    return rng.uniform(-scale, scale, size=shape), rng.uniform(-scale, scale, size=shape)


def mj_step_loop(mujoco, model, data, init_qpos, init_qvel, frame_skip, actions, states=None):
    """Gymnasium's reset, then each action held for frame_skip calls of mujoco.mj_step."""
    mujoco.mj_resetData(model, data)
    data.qpos[:] = init_qpos
    data.qvel[:] = init_qvel
    mujoco.mj_forward(model, data)
    for t, action in enumerate(actions):
        data.ctrl[:] = action
        for _ in range(frame_skip):
            mujoco.mj_step(model, data)
        if states is not None:
            states[t] = data.qpos
    return data


def timed(call):
    wall, cpu = time.perf_counter(), time.thread_time()
    call()
    return time.perf_counter() - wall, time.thread_time() - cpu


def spread(ratios):
    q = np.quantile(ratios, [0.25, 0.5, 0.75])
    return f"median {q[1]:.3f}  IQR [{q[0]:.3f}, {q[2]:.3f}]  range [{ratios.min():.3f}, {ratios.max():.3f}]"


def bench_task(name, envs, scale, args):
    task = tasks.get(name)
    task.check_available()
    simulator = task._simulate()
    mujoco, model = simulator.mujoco, simulator.model
    config = SimConfig(steps=args.steps)
    base, target = genome(task, envs, seed=2018, scale=scale)
    replay = task.replay(envs, base, target, 0, config)
    actions = replay.arrays["motors"]
    data = mujoco.MjData(model)

    # the same physics: the loop's state after each step is the episode's at the next sensing time
    states = np.empty((len(actions), model.nq))
    mj_step_loop(mujoco, model, data, simulator.init_qpos, simulator.init_qvel, simulator.frame_skip, actions, states)
    same = np.array_equal(states[:-1], replay.arrays["qpos"][1:])

    one = (base[None], target[None])
    run_devcomp = lambda: task.evaluate_batch(envs, *one, 0, config, threads=1)
    run_loop = lambda: mj_step_loop(
        mujoco, model, data, simulator.init_qpos, simulator.init_qvel, simulator.frame_skip, actions
    )
    run_devcomp(), run_loop()  # warm-up
    walls, cpus = [], []
    for r in range(args.rounds):
        order = (run_devcomp, run_loop) if r % 2 == 0 else (run_loop, run_devcomp)
        times = {}
        for call in order:
            times[call] = timed(call)
        walls.append(times[run_devcomp][0] / times[run_loop][0])
        cpus.append(times[run_devcomp][1] / times[run_loop][1])
    walls, cpus = np.array(walls), np.array(cpus)
    loop_ms = 1e3 * timed(run_loop)[0]

    bases, targets = (np.stack(x) for x in zip(*(genome(task, envs, seed=s, scale=scale) for s in range(args.sims))))
    env = np.arange(args.sims) % envs
    rates = {}
    for threads in (1, 2):
        best = 0.0
        for _ in range(args.repeats):
            wall = timed(lambda k=threads: task.evaluate_batch(envs, bases, targets, env, config, threads=k))[0]
            best = max(best, args.sims / wall)
        rates[threads] = best

    print(f"{name} (E = {envs}, weights U[-{scale}, {scale}]): {replay.steps} steps x {simulator.frame_skip} mj_step")
    print(f"  same trajectory as the mj_step loop: {'yes' if same else 'NO'}; mj_step loop {loop_ms:.1f} ms/episode")
    print(f"  devcomp / mj_step loop, {args.rounds} paired rounds: wall {spread(walls)}")
    print(f"  {'':31s}thread CPU {spread(cpus)}   (goal <= 1.3)")
    scaling = rates[2] / rates[1]
    print(f"  batch of {args.sims}: {rates[1]:.2f} sims/s on 1 thread, {rates[2]:.2f} on 2 ({scaling:.2f}x)")
    return same


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=20, help="paired rounds per task")
    parser.add_argument("--sims", type=int, default=8, help="simulations per batch for sims/s")
    parser.add_argument("--repeats", type=int, default=3, help="batches timed per thread count (best kept)")
    parser.add_argument("--steps", type=int, default=1000)
    args = parser.parse_args()
    # small weights keep the ant on its feet, so that its episodes run the full length
    same = [bench_task("cheetah-dir", 2, 1.0, args), bench_task("ant-dir", 2, 0.05, args)]
    if not all(same):
        raise SystemExit("a devcomp episode left the mj_step loop's trajectory")


if __name__ == "__main__":
    main()
