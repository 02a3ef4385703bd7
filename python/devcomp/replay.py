"""python -m devcomp.replay: re-simulate a run's champion, check it, and draw what it does.

    python -m devcomp.replay runs/dc-E3-seed0                  # every environment of the run
    python -m devcomp.replay runs/dc-E3-seed0 --env 0 --env 2 --out pictures/
    python -m devcomp.replay runs/dc-E3-seed0 --generation 20  # that generation's champion

Each of the champion's simulations in the chosen environments is run again with
record=True; its fitness must equal the recorded one to the last bit, since the
simulator is deterministic. A difference means the genome, the run's
configuration or the simulator build changed, and is an error. Then it writes
trajectories.png, one timeseries-ENV-KIND.png per simulation and an animation
walk-ENV.gif (and .mp4 where ffmpeg is installed) of the static simulation in
one environment. See docs/viz.md.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Sequence

import numpy as np

from . import evolution, runio, viz
from .runio import RunDirError
from .sim import ENVIRONMENTS, Evaluation, SimConfig, evaluate
from .treatments import Treatment, make_treatment

PROG = "python -m devcomp.replay"
SUMMARY = "replay.json"


class ReplayMismatch(Exception):
    """A replayed simulation did not reproduce the fitness the run recorded."""


@dataclass(frozen=True)
class Replayed:
    """One of the champion's simulations, run again."""

    env: int
    developmental: bool
    label: str               # "static W0", "developing W0 -> W_front"
    recorded: float          # the fitness the run wrote down
    recorded_fault: Optional[bool]  # None where the run did not record it (generation tables)
    evaluation: Evaluation   # the replay, with the per-step record

    @property
    def env_name(self) -> str:
        return ENVIRONMENTS[self.env].name

    @property
    def kind(self) -> str:
        return "developing" if self.developmental else "static"


@dataclass(frozen=True)
class RunChampion:
    """The genome to replay and what the run recorded about it."""

    treatment: Treatment
    config: SimConfig
    genome: np.ndarray       # (S, 5, 8)
    fitness: np.ndarray      # (n,) recorded, per simulation of the treatment
    faults: Optional[np.ndarray]
    generation: Optional[int]  # None: the run champion
    source: str              # where the recorded numbers come from, for messages


def load_run(run_dir) -> tuple:
    """(config.json as a dict, its Treatment, its SimConfig), checked."""
    path = Path(run_dir) / runio.CONFIG
    saved = runio.read_json(path)
    try:
        return saved, make_treatment(saved["treatment"], saved["envs"]), SimConfig(**saved["sim"])
    except (KeyError, TypeError, ValueError) as exc:
        raise RunDirError(f"{path}: not a usable devcomp run configuration ({exc!r})") from None


def run_champion(run_dir, generation: Optional[int] = None) -> RunChampion:
    """The run champion (champion.npz), or the champion of `generation`
    (champions.npz, with the fitness recorded in that row of generations.csv).
    """
    run_dir = Path(run_dir)
    saved, treatment, config = load_run(run_dir)
    if generation is None:
        champion = evolution.load_champion(run_dir)
        source = str(run_dir / runio.CHAMPION)
        if (champion.treatment, champion.envs) != (treatment.name, treatment.envs) or \
                champion.genome.shape != treatment.genome_shape or \
                champion.fitness.shape != (len(treatment.simulations),):
            raise RunDirError(f"{source}: a {champion.treatment} E={champion.envs} champion of shape "
                              f"{champion.genome.shape}, but {run_dir / runio.CONFIG} describes "
                              f"{treatment.name} E={treatment.envs}")
        return RunChampion(treatment, config, champion.genome, champion.fitness, champion.faults,
                           None, source)

    table = evolution.load_table(run_dir)
    genomes = evolution.load_champion_genomes(run_dir)
    if len(genomes) != len(table) or genomes.shape[1:] != treatment.genome_shape:
        raise RunDirError(f"{run_dir / runio.CHAMPIONS}: {genomes.shape[0]} genomes of shape "
                          f"{genomes.shape[1:]}, but {run_dir / runio.TABLE} has {len(table)} generations "
                          f"of {treatment.name} E={treatment.envs}")
    if not 0 <= generation < len(table):
        raise RunDirError(f"{run_dir / runio.TABLE}: generation {generation} is not recorded "
                          f"(the run has generations 0 to {len(table) - 1})")
    row = table[generation]
    names = treatment.env_names
    recorded = np.array([row[("dev_fitness_" if s["developmental"] else "fitness_") + names[s["env"]]]
                         for s in treatment.simulations])
    source = f"{run_dir / runio.CHAMPIONS} and {run_dir / runio.TABLE}, generation {generation}"
    return RunChampion(treatment, config, genomes[generation], recorded, None, generation, source)


def _label(treatment: Treatment, sim) -> str:
    base, target = treatment.sheet_names[sim["base"]], treatment.sheet_names[sim["target"]]
    return f"developing {base} -> {target}" if sim["developmental"] else f"static {base}"


def check_envs(treatment: Treatment, envs: Optional[Sequence[int]]) -> List[int]:
    """The environment indices to replay (default: all of the run's), each checked."""
    envs = list(range(treatment.envs)) if envs is None else [int(e) for e in envs]
    for e in envs:
        if not 0 <= e < treatment.envs:
            raise ValueError(f"environment {e} is not in this run, which uses 0 to {treatment.envs - 1} "
                             f"({', '.join(treatment.env_names)})")
    return envs


def replay_champion(champion: RunChampion, envs: Optional[Sequence[int]] = None) -> List[Replayed]:
    """Re-simulate the champion in `envs` (default: all of the run's) and check every fitness.

    Raises ReplayMismatch naming each simulation whose fitness (or fault) differs.
    Per environment the static simulation comes first, then the developing one.
    """
    t = champion.treatment
    envs = check_envs(t, envs)
    replayed, mismatches = [], []
    for e in envs:
        for j in (t.static_simulation[e], t.developing_simulation[e]):
            if j < 0:
                continue
            sim = t.simulations[j]
            evaluation = evaluate(champion.genome[sim["base"]], champion.genome[sim["target"]],
                                  env=e, config=champion.config, record=True)
            fault = None if champion.faults is None else bool(champion.faults[j])
            r = Replayed(e, bool(sim["developmental"]), _label(t, sim), float(champion.fitness[j]), fault,
                         evaluation)
            replayed.append(r)
            if evaluation.fitness != r.recorded or (fault is not None and fault != (evaluation.fault is not None)):
                mismatches.append(f"{r.env_name}, {r.label}: replayed fitness {evaluation.fitness!r}"
                                  f"{' (fault)' if evaluation.fault else ''}, recorded {r.recorded!r}"
                                  f"{' (fault)' if fault else ''}")
    if mismatches:
        raise ReplayMismatch(f"replay does not reproduce {champion.source}:\n  " + "\n  ".join(mismatches)
                             + "\nthe genome, the run's configuration or the simulator build has changed "
                               "since the run was made")
    return replayed


def write_pictures(replayed: Sequence[Replayed], out, animate_env: Optional[int] = None,
                   every: int = 10, fps: int = 10, title: str = "") -> List[Path]:
    """trajectories.png, timeseries-ENV-KIND.png per simulation, walk-ENV.gif/.mp4 of one static one."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    title = f"{title}\n" if title else ""

    def save(fig, name):
        path = out / name
        fig.savefig(path, dpi=100)
        written.append(path)

    save(viz.trajectory_plot([r.evaluation for r in replayed],
                             labels=[f"{r.env_name}, {r.label}" for r in replayed],
                             title=f"{title}torso paths, top down"), "trajectories.png")
    for r in replayed:
        save(viz.timeseries_plot(r.evaluation, title=f"{title}{r.env_name}, {r.label}: "
                                                     f"fitness {r.evaluation.fitness:.6f}"),
             f"timeseries-{r.env_name}-{r.kind}.png")
    if animate_env is not None:
        shown = [r for r in replayed if r.env == animate_env and not r.developmental]
        if not shown:
            raise ValueError(f"environment {animate_env} was not replayed; pick one of "
                             f"{sorted({r.env for r in replayed})}")
        r = shown[0]
        label = f"{r.env_name}, {r.label}: fitness {r.evaluation.fitness:.6f}"
        suffixes = [".gif"] + ([".mp4"] if viz.can_write_mp4() else [])
        for suffix in suffixes:
            written.append(viz.animate(r.evaluation, out / f"walk-{r.env_name}{suffix}", every=every,
                                       fps=fps, title=label))
    return written


def _summary(champion: RunChampion, replayed: Sequence[Replayed], files: Sequence[Path], out: Path) -> dict:
    return {
        "treatment": champion.treatment.name, "envs": champion.treatment.envs,
        "generation": champion.generation, "recorded_in": champion.source,
        "simulations": [{"env": r.env_name, "kind": r.kind, "label": r.label,
                         "fitness": r.evaluation.fitness, "recorded": r.recorded,
                         "fault": r.evaluation.fault} for r in replayed],
        "files": [str(p.relative_to(out)) for p in files],
    }


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Re-simulate a run's champion in each environment, check that it reproduces the "
                    "recorded fitness exactly, and write a top-down trajectory plot, a time series of "
                    "sensors and motors per simulation, and an animation of the robot walking.")
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="a directory written by devcomp.experiment")
    p.add_argument("--env", type=int, action="append", metavar="E",
                   help="replay environment E only (repeatable; default: every environment of the run)")
    p.add_argument("--generation", type=int, metavar="G",
                   help="replay generation G's champion (from champions.npz) instead of the run champion")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="where to write (default: RUN_DIR/replay, or RUN_DIR/replay-generation-G)")
    p.add_argument("--animate", type=int, metavar="E",
                   help="environment to animate (default: the first replayed one)")
    p.add_argument("--no-animation", action="store_true", help="plots only")
    p.add_argument("--every", type=int, default=10, metavar="N",
                   help="animate every N-th step (default: 10, so 100 frames for 1000 steps)")
    p.add_argument("--fps", type=int, default=10, help="animation frames per second (default: 10)")
    p.add_argument("--html", action="store_true", help="also write walk-ENV.html, the animated environment "
                   "in 3-D in one offline page (devcomp.web, plotly): play, slider, orbit; --every thins it")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    started = time.monotonic()
    out = args.out or args.run_dir / ("replay" if args.generation is None else f"replay-generation-{args.generation}")
    try:
        _, treatment, _ = load_run(args.run_dir)
        check_envs(treatment, args.env)
        champion = run_champion(args.run_dir, args.generation)
        replayed = replay_champion(champion, args.env)
        for r in replayed:
            print(f"{r.env_name:>6}  {r.label:<28} fitness {r.evaluation.fitness:.6f}  "
                  f"= recorded{'  (fault: ' + r.evaluation.fault + ')' if r.evaluation.fault else ''}")
        animate_env = None if args.no_animation else (replayed[0].env if args.animate is None else args.animate)
        who = "run champion" if champion.generation is None else f"generation {champion.generation} champion"
        title = f"{champion.treatment.name} E={champion.treatment.envs}, {who}"
        files = write_pictures(replayed, out, animate_env, args.every, args.fps, title)
        if args.html:
            from . import web  # plotly, only for the page
            files.append(web.write_replay_page(replayed, out, args.animate, args.every, title))
        summary = _summary(champion, replayed, files, out)
        runio.atomic_write(out / SUMMARY, (json.dumps(summary, indent=2) + "\n").encode())
    except ReplayMismatch as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 1
    except (RunDirError, ValueError, RuntimeError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {len(files) + 1} files to {out}/ in {time.monotonic() - started:.1f} s: "
          f"{', '.join(p.name for p in files)}, {SUMMARY}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
