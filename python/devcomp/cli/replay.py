"""`python -m devcomp.replay` (or `devcomp replay`): re-simulate a run's champion, check it, and draw what it does.

    python -m devcomp.replay runs/dc-E3-seed0                  # every environment of the run
    python -m devcomp.replay runs/dc-E3-seed0 --env 0 --env 2 --out pictures/
    python -m devcomp.replay runs/dc-E3-seed0 --generation 20  # that generation's champion

Each of the champion's simulations in the chosen environments is run again with
record=True; its fitness must equal the recorded one to the last bit, since the
simulator is deterministic. A difference means the genome, the run's
configuration or the simulator build changed, and is an error (the replay and
its check are `devcomp.replay.champion`, the pictures `devcomp.replay.pictures`; this module is
the command). Then it writes trajectories.png, one timeseries-ENV-KIND.png per simulation and an
animation walk-ENV.gif (and .mp4 where ffmpeg is installed) of the static simulation in
one environment. On a task other than the quadruped the plots are drawn from the
per-step arrays its replay records, and the animation is the MuJoCo body rendered
headless (devcomp.replay.render; a task without a body has none); the 3-D page
(--html) is the quadruped's only. See docs/viz.md.

Every argument is checked before anything is simulated; an error is one line
(exit code 2; 1 when the replay does not reproduce the run; 130 when interrupted).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from .. import runio, tasks
from ..interrupt import interrupt_on_signals
from ..replay.champion import Replayed, ReplayMismatch, RunChampion, check_envs, load_run, replay_champion, run_champion
from ..replay.pictures import animated_steps, animation_note, frame_stride, write_pictures
from ..runio import RunDirError
from .arguments import INT_MAX, directory, integer_argument

PROG = "python -m devcomp.replay"
SUMMARY = "replay.json"
MAX_FPS = 100  # a GIF's frame delay is in hundredths of a second


def _summary(champion: RunChampion, replayed: Sequence[Replayed], files: Sequence[Path], out: Path) -> dict:
    task = champion.treatment.task
    return {
        # the task is named only when not the quadruped: a default is written as absence
        **({} if task.name == tasks.DEFAULT else {"task": task.name}),
        "treatment": champion.treatment.name,
        "envs": champion.treatment.envs,
        "generation": champion.generation,
        "recorded_in": champion.source,
        "simulations": [
            {
                "env": r.env_name,
                "kind": r.kind,
                "label": r.label,
                "fitness": r.fitness,
                "recorded": r.recorded,
                "fault": r.fault,
            }
            for r in replayed
        ],
        "files": [str(p.relative_to(out)) for p in files],
    }


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Re-simulate a run's champion in each environment, check that it reproduces the "
        "recorded fitness exactly, and write a top-down trajectory plot, a time series of "
        "sensors and motors per simulation, and an animation of the robot walking.",
    )
    env = integer_argument(0, INT_MAX)  # the run's task bounds it (check_envs)
    p.add_argument("run_dir", type=directory, metavar="RUN_DIR", help="a directory written by devcomp.experiment")
    p.add_argument(
        "--env",
        type=env,
        action="append",
        metavar="E",
        help="replay environment E only (repeatable; default: every environment of the run)",
    )
    p.add_argument(
        "--generation",
        type=integer_argument(0, INT_MAX),
        metavar="G",
        help="replay generation G's champion (from champions.npz) instead of the run champion",
    )
    p.add_argument(
        "--out",
        type=directory,
        metavar="DIR",
        help="where to write (default: RUN_DIR/replay, or RUN_DIR/replay-generation-G)",
    )
    p.add_argument("--animate", type=env, metavar="E", help="environment to animate (default: the first replayed one)")
    p.add_argument("--no-animation", action="store_true", help="plots only")
    p.add_argument(
        "--every",
        type=integer_argument(1, INT_MAX),
        metavar="N",
        help="animate every N-th step (default: 10, so 100 frames for 1000 steps; smaller for an episode "
        "under 300 steps, so that an animation has 30 frames, or one a step where it has fewer)",
    )
    p.add_argument(
        "--fps",
        type=integer_argument(1, MAX_FPS),
        default=10,
        help=f"animation frames per second, 1 to {MAX_FPS} (default: 10)",
    )
    p.add_argument(
        "--html",
        action="store_true",
        help="also write walk-ENV.html, the animated environment in 3-D in one offline page "
        "(devcomp.web, plotly): play, slider, orbit; --every thins it",
    )
    return p


def _make_out(out: Path) -> list[Path]:
    """Create the output directory before anything is simulated, so a path that cannot be
    written is refused at once. Returns the directories created (deepest first)."""
    if out.exists() and not out.is_dir():
        raise RunDirError(f"{out}: exists and is not a directory; choose another --out")
    made = [p for p in [out, *out.parents] if not p.exists()]
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise runio.WriteError(exc.filename or out, exc, "create") from None
    if not os.access(out, os.W_OK):
        _remove_empty(made)
        raise RunDirError(f"cannot write {out}: not writable; choose another --out")
    return made


def _entries(out: Path) -> set[str]:
    try:
        return set(os.listdir(out))
    except OSError:  # not there yet, or not a directory (refused later, in one line)
        return set()


def _take_back(out: Path, before: set[str], made: Sequence[Path]) -> None:
    """A failed replay's output is absent: the files it added to `out` and the directories it made."""
    if out.is_dir():
        runio.files.take_back(out, before, made)
    else:
        _remove_empty(made)


def _remove_empty(made: Sequence[Path]) -> None:
    """Undo `_make_out` where nothing was written, so a failed replay leaves no trace."""
    for p in made:
        try:
            p.rmdir()
        except OSError:
            return


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.env is not None and len(set(args.env)) != len(args.env):
        twice = sorted({e for e in args.env if args.env.count(e) > 1})
        parser.error(f"argument --env: {', '.join(map(str, twice))} given more than once")
    out = args.out or args.run_dir / ("replay" if args.generation is None else f"replay-generation-{args.generation}")
    made: list[Path] = []  # directories this command created, removed again if it fails
    before = _entries(out)  # what a failure leaves in out
    try:
        return _replay(args, out, made)
    except KeyboardInterrupt:
        _remove_empty(made)
        print(
            f"\ninterrupted: the run directory is only read, nothing of it is lost; {out} may hold some "
            f"of the pictures ({SUMMARY} is written last); run the command again",
            file=sys.stderr,
        )
        return 130
    except ReplayMismatch as exc:
        _take_back(out, before, made)
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 1
    except runio.WriteError as exc:
        _take_back(out, before, made)
        print(
            f"{PROG}: error: {exc}; the run directory is only read, nothing of it is lost; "
            f"{runio.remedy(exc.errno)} and run the command again",
            file=sys.stderr,
        )
        return 2
    except OSError as exc:
        _take_back(out, before, made)
        print(f"{PROG}: error: {runio.describe_os_error(exc)}", file=sys.stderr)
        return 2
    except (RunDirError, ValueError, RuntimeError) as exc:
        _take_back(out, before, made)
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2


def _replay(args, out: Path, made: list[Path]) -> int:
    """The command once its arguments parsed: every check first, then simulate, then draw."""
    started = time.monotonic()
    _, treatment, _ = load_run(args.run_dir)
    if args.html and treatment.task.name != tasks.DEFAULT:
        raise ValueError(
            f"--html: the 3-D page draws the published quadruped only, not task {treatment.task.name}; "
            "the plots and the animation are written without it"
        )
    envs = check_envs(treatment, args.env)
    if args.animate is not None and not args.no_animation and args.animate not in envs:
        raise ValueError(f"--animate {args.animate}: environment {args.animate} is not replayed; pick one of {envs}")
    champion = run_champion(args.run_dir, args.generation)
    made.extend(_make_out(out))
    replayed = replay_champion(champion, envs)
    for r in replayed:
        print(
            f"{r.env_name:>6}  {r.label:<28} fitness {r.fitness:.6f}  "
            f"= recorded{'  (fault: ' + r.fault + ')' if r.fault else ''}"
        )
    animate_env = None if args.no_animation else (replayed[0].env if args.animate is None else args.animate)
    who = "run champion" if champion.generation is None else f"generation {champion.generation} champion"
    on = "" if treatment.task.name == tasks.DEFAULT else f" on {treatment.task.name}"
    title = f"{champion.treatment.name} E={champion.treatment.envs}{on}, {who}"
    every = args.every
    if animate_env is not None:
        steps = animated_steps(replayed, animate_env)
        every = frame_stride(steps, args.every)
    files = write_pictures(replayed, out, animate_env, every, args.fps, title)
    for path in files:
        if path.name.startswith("walk-") and path.suffix == ".gif":
            print(f"{path.name}: {animation_note(steps, every)}")
    if animate_env is not None and treatment.task.name != tasks.DEFAULT:
        from ..replay import render

        if render.gymnasium_environment(treatment.task) is None:
            print(f"no animation: task {treatment.task.name} has no MuJoCo body to render")
    if args.html:
        from .. import web  # plotly, only for the page

        shown = replayed[0].env if args.animate is None else args.animate
        page_every = frame_stride(animated_steps(replayed, shown), args.every)
        files.append(web.write_replay_page(replayed, out, args.animate, page_every, title))
    summary = _summary(champion, replayed, files, out)
    runio.atomic_write(out / SUMMARY, (json.dumps(summary, indent=2) + "\n").encode())
    print(
        f"wrote {len(files) + 1} files to {out}/ in {time.monotonic() - started:.1f} s: "
        f"{', '.join(p.name for p in files)}, {SUMMARY}"
    )
    return 0


def entry(argv=None) -> int:
    """The command as a process runs it (`python -m devcomp.replay`, `devcomp replay`): main() with
    SIGINT and SIGTERM as Ctrl-C, installed here, not in main(), so that callers of main() keep
    their own handlers."""
    interrupt_on_signals()
    return main(argv)
