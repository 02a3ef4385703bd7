"""What a MuJoCo task's simulation costs against MuJoCo's own step, and what random genomes do on it
(docs/performance.md, docs/tasks.md).

    python bench/bench_tasks.py [--rounds 20] [--sims 8] [--steps 1000]
    python bench/bench_tasks.py --genomes 200      # random genomes: standing, motor values
    python bench/bench_tasks.py --rate 40 --tasks cheetah-dir   # ms a simulation of DC generation 0

Timing. For each task and each motor model (the servo with scaled observations, and the torque
model with raw ones), one devcomp simulation (one C++ episode: reset, network, observation
scaling, servo, reward and fault checks, through `task.evaluate_batch` on one thread) against a
Python loop of `mujoco.mj_step` over the same physics steps with the same controls (those the
devcomp episode recorded, set before every mj_step), on the task's own model, in one process. The
four calls alternate round after round (the order reversed every other round); each round gives
paired ratios: episode / its mj_step loop for each motor model (goal <= 1.3), and the servo's
ratio over the torque model's (the servo's and the scaling's own cost, goal <= 1.05), wall and
process CPU time. The loops' states are checked to be the episodes', bit for bit. Then simulations
per second of a batch of the servo on 1 and 2 threads.

Random genomes (--genomes N). N genomes drawn as generation 0 is (each weight clip(N(0, 1), -1, 1),
default_rng(35)), one sheet held static, genome g in environment g mod E at the task's largest E:
the zero controller's fitness per direction; the share of episodes that run all their steps; the
median over genomes of the mean |m|; the median share of steps with |m| > 0.95 (and that share
over all steps), for the torque model with raw observations and for the servo with scaled ones.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from devcomp import tasks
from devcomp.evolution.engine import initial_genomes
from devcomp.sim import SimConfig

MODELS = {"servo": {"motor": "servo", "observations": "scaled"}, "torque": {"motor": "torque", "observations": "raw"}}


def genome(task, envs, seed, scale):
    rng = np.random.default_rng(seed)
    shape = task.shape(envs)
    return rng.uniform(-scale, scale, size=shape), rng.uniform(-scale, scale, size=shape)


def mj_step_loop(mujoco, model, data, init_qpos, init_qvel, controls, states=None):
    """Gymnasium's reset, then for each step its controls, one row per mj_step."""
    mujoco.mj_resetData(model, data)
    data.qpos[:] = init_qpos
    data.qvel[:] = init_qvel
    mujoco.mj_forward(model, data)
    for t, step in enumerate(controls):
        for control in step:
            data.ctrl[:] = control
            mujoco.mj_step(model, data)
        if states is not None:
            states[t] = data.qpos
    return data


def timed(call):
    # the process's CPU time, not the calling thread's: the core runs a batch on its own threads
    # while the calling thread waits for them (and for a stop between simulations)
    wall, cpu = time.perf_counter(), time.process_time()
    call()
    return time.perf_counter() - wall, time.process_time() - cpu


def spread(ratios):
    q = np.quantile(ratios, [0.25, 0.5, 0.75])
    return f"median {q[1]:.3f}  IQR [{q[0]:.3f}, {q[2]:.3f}]  range [{ratios.min():.3f}, {ratios.max():.3f}]"


def bench_task(name, envs, scale, args):
    task = tasks.get(name)
    task.check_available()
    simulator = task._simulate()
    mujoco, model = simulator.mujoco, simulator.model
    base, target = genome(task, envs, seed=2018, scale=scale)
    data = mujoco.MjData(model)
    calls, same, steps = {}, True, {}
    for motor, settings in MODELS.items():
        config = SimConfig(steps=args.steps, **settings)
        replay = task.replay(envs, base, target, 0, config)
        controls = replay.arrays["controls"].reshape(replay.steps, simulator.frame_skip, model.nu)
        # the same physics: the loop's state after each step is the episode's at the next sensing time
        states = np.empty((replay.steps, model.nq))
        mj_step_loop(mujoco, model, data, simulator.init_qpos, simulator.init_qvel, controls, states)
        same = same and np.array_equal(states[:-1], replay.arrays["qpos"][1:])
        steps[motor] = replay.steps
        calls[motor] = lambda c=config: task.evaluate_batch(envs, base[None], target[None], 0, c, threads=1)
        calls[f"{motor} loop"] = lambda c=controls: mj_step_loop(
            mujoco, model, data, simulator.init_qpos, simulator.init_qvel, c
        )
    for call in calls.values():
        call()  # warm-up
    times = {k: [] for k in calls}
    for r in range(args.rounds):
        for k in list(calls) if r % 2 == 0 else list(calls)[::-1]:
            times[k].append(timed(calls[k]))
    t = {k: np.array(v) for k, v in times.items()}  # (rounds, 2): wall, cpu
    print(f"{name} (E = {envs}, weights U[-{scale}, {scale}]): x {simulator.frame_skip} mj_step a step")
    print(f"  the mj_step loops' trajectories are the episodes': {'yes' if same else 'NO'}")
    for motor in MODELS:
        wall, cpu = 1e3 * np.median(t[motor], axis=0)
        print(f"  {motor}: {steps[motor]} steps, {wall:.1f} ms a simulation wall, {cpu:.1f} ms process CPU (medians)")
    for column, what in ((0, "wall"), (1, "process CPU")):
        for motor in MODELS:
            print(
                f"  {motor} / its mj_step loop, {what}: {spread(t[motor][:, column] / t[f'{motor} loop'][:, column])}"
            )
        overhead = (t["servo"][:, column] / t["servo loop"][:, column]) / (
            t["torque"][:, column] / t["torque loop"][:, column]
        )
        print(f"  servo's ratio / torque's ratio, {what}: {spread(overhead)}   (goals <= 1.3 and <= 1.05)")

    bases, targets = (np.stack(x) for x in zip(*(genome(task, envs, seed=s, scale=scale) for s in range(args.sims))))
    env = np.arange(args.sims) % envs
    config = SimConfig(steps=args.steps, **MODELS["servo"])
    rates = {}
    for threads in (1, 2):
        best = 0.0
        for _ in range(args.repeats):
            wall = timed(lambda k=threads: task.evaluate_batch(envs, bases, targets, env, config, threads=k))[0]
            best = max(best, args.sims / wall)
        rates[threads] = best
    print(
        f"  servo batch of {args.sims}: {rates[1]:.2f} sims/s on 1 thread, "
        f"{rates[2]:.2f} on 2 ({rates[2] / rates[1]:.2f}x)"
    )
    return same


def random_genomes(name, n, steps):
    task = tasks.get(name)
    envs = task.max_envs
    sheets = initial_genomes(np.random.default_rng(35), n, 1, task.shape(envs))[:, 0]
    for motor, settings in MODELS.items():
        config = SimConfig(steps=steps, **settings)
        zero = task.baseline(envs, config)
        full, mean_abs, saturated, pooled = [], [], [], []
        for g, w in enumerate(sheets):
            r = task.replay(envs, w, None, g % envs, config)
            m = np.abs(r.arrays["motors"])
            full.append(r.steps == steps)
            mean_abs.append(m.mean())
            saturated.append((m > 0.95).mean())
            pooled.append(m.ravel() > 0.95)
        print(
            f"{name} E = {envs}, {motor}: zero controller {', '.join(repr(float(x)) for x in zero)}; {n} genomes: "
            f"{np.mean(full):.3f} run all {steps} steps, median mean |m| {np.median(mean_abs):.3f}, "
            f"median share of steps |m| > 0.95 {np.median(saturated):.3f} "
            f"(over all steps {np.concatenate(pooled).mean():.3f})",
            flush=True,
        )


def rate(name, n, steps):
    """ms per simulation of n DC generation-0 genomes (base and target sheets, genome g in
    environment g mod 2) on one thread, each motor model three times in turn: what a study pays."""
    task = tasks.get(name)
    envs = min(2, task.max_envs)
    genomes = initial_genomes(np.random.default_rng(1), n, 2, task.shape(envs))
    env = np.arange(n) % envs
    times: dict[str, list] = {motor: [] for motor in MODELS}
    for _ in range(3):
        for motor, settings in MODELS.items():
            config = SimConfig(steps=steps, **settings)
            wall, cpu = time.perf_counter(), time.process_time()
            task.evaluate_batch(envs, genomes[:, 0], genomes[:, 1], env, config, threads=1)
            times[motor].append((1e3 * (time.perf_counter() - wall) / n, 1e3 * (time.process_time() - cpu) / n))
    for motor, t in times.items():
        walls, cpus = (", ".join(f"{x:.1f}" for x in column) for column in zip(*t))
        print(f"{name} E = {envs}, {motor}: ms a simulation, wall {walls}; process CPU {cpus}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=20, help="paired rounds per task")
    parser.add_argument("--sims", type=int, default=8, help="simulations per batch for sims/s")
    parser.add_argument("--repeats", type=int, default=3, help="batches timed per thread count (best kept)")
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--genomes", type=int, metavar="N", help="the random-genome figures instead of timing")
    parser.add_argument("--rate", type=int, metavar="N", help="ms a simulation of N DC generation-0 genomes")
    parser.add_argument("--tasks", nargs="+", default=["cheetah-dir", "ant-dir"])
    args = parser.parse_args()
    if args.rate:
        for name in args.tasks:
            rate(name, args.rate, args.steps)
        return
    if args.genomes:
        for name in args.tasks:
            random_genomes(name, args.genomes, args.steps)
        return
    # small weights keep the torque-driven ant on its feet, so that its episodes run the full length
    scales = {"cheetah-dir": (2, 1.0), "ant-dir": (2, 0.05)}
    same = [bench_task(name, *scales.get(name, (2, 1.0)), args) for name in args.tasks]
    if not all(same):
        raise SystemExit("a devcomp episode left the mj_step loop's trajectory")


if __name__ == "__main__":
    main()
