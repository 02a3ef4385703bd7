"""`python -m devcomp.study` (or `devcomp study`): the command line over the study model, its runners and
its analysis.

    python -m devcomp.study run --preset pop200-g150 --out studies/pop200-g150
    python -m devcomp.study run --treatments dc control --selection truncation lexicase --envs 2 \\
        --seeds 5 --population 20 --generations 120 --out studies/mine --dask tcp://head:8786
    python -m devcomp.study analyze studies/pop200-g150          # STUDY_DIR/report/
    python -m devcomp.study compare studies/a studies/b --out studies/a-vs-b
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .. import cluster, runio, tasks, treatments
from ..interrupt import interrupt_on_signals
from ..runio import RunDirError
from ..sim import SimConfig
from ..study.model import STUDY_FILE, Study, check_cells, load_study
from ..study.presets import PRESETS, StudyPreset
from ..study.run import run_study
from .arguments import (
    add_body_settings,
    add_checkpoint_every,
    add_envs,
    add_generations,
    add_log,
    add_mutation,
    add_plugin,
    add_population,
    add_quiet,
    add_schedule_arguments,
    add_selection,
    add_steps,
    add_task,
    add_threads,
    body_settings,
    directory,
    doc,
    import_plugins,
    integer_argument as _integer,
    log_of,
    schedule_config,
    schedule_flags,
)
from .status import print_status

PROG = "python -m devcomp.study"

# ---------------------------------------------------------------- the command

#: More seeds than any study needs (the paper has 100 per cell); guards against a typo's huge grid.
MAX_SEEDS = 10_000


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Studies: many runs of the GECCO 2018 experiment "
        "(treatments x E x seeds), run locally or on Dask, and their analysis.",
    )
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser(
        "run",
        help="run (or continue) a study",
        description="Run every unfinished run of the study into STUDY_DIR/runs/. Run it "
        "again to continue: finished runs are skipped, interrupted ones resumed.",
    )
    presets = "; ".join(
        f"{k}: {' '.join(v.treatments)}"
        + (f" x selection {' '.join(v.selections)}" if v.selections != (None,) else "")
        + f" x E {' '.join(map(str, v.envs))} x {v.seeds} seeds, P={v.population}, "
        f"G={v.generations}" + (f", {v.sim}" if v.sim else "")
        for k, v in PRESETS.items()
    )
    r.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help=f"the grid and budget ({presets}); the flags "
        "below override it (default: repro-e2; on a rerun: the study's own study.json)",
    )
    add_plugin(r)
    r.add_argument(
        "--treatments",
        nargs="+",
        choices=treatments.names(),
        metavar="T",
        help=f"treatments, from {', '.join(treatments.names())}",
    )
    add_selection(r, many=True)
    add_mutation(r, many=True)
    add_task(r, default=f"the preset's, {tasks.DEFAULT} for the paper's presets")
    add_envs(r, default="the preset's", many=True)
    r.add_argument("--seeds", type=_integer(1, MAX_SEEDS), metavar="N", help="seeds 0..N-1 per treatment and E")
    add_population(r, default="the preset's")
    add_generations(r, default="the preset's")
    add_steps(r, default="the preset's, 1000 for the paper's presets")
    add_body_settings(r)
    add_schedule_arguments(r)
    r.add_argument("--out", type=directory, required=True, metavar="STUDY_DIR")
    r.add_argument(
        "--adopt-from",
        nargs="+",
        type=directory,
        metavar="STUDY_DIR",
        help="copy in the finished runs of these studies that are cells of this one (same treatment, E, "
        "seed, methods, P, G, simulator), instead of running them again",
    )
    r.add_argument(
        "--workers",
        type=_integer(1),
        metavar="N",
        help="runs at once (default: one per core; with --dask local, its worker processes)",
    )
    add_threads(r, default="locally, the cores shared among the runs going; 1 on Dask")
    r.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on a Dask scheduler: its address (tcp://host:8786), a scheduler file "
        "(written by `dask scheduler --scheduler-file FILE.json`), or 'local' for a "
        "LocalCluster of --workers processes",
    )
    r.add_argument(
        "--connect-timeout",
        type=_seconds,
        metavar="SECONDS",
        help=f"with --dask ADDRESS or FILE, or --slurm: how long the scheduler may take to accept and answer "
        f"(default {cluster.CONNECT_TIMEOUT:g}; never the wait for batch jobs to start)",
    )
    # Slurm through dask-jobqueue (devcomp.cluster.JobQueue; unset: dask's jobqueue.slurm config)
    s = r.add_argument_group(
        "Slurm",
        f"run on Dask workers submitted as Slurm jobs by dask-jobqueue's SLURMCluster ({doc('study.md')}); "
        "its scheduler runs in this process",
    )
    s.add_argument("--slurm", type=_integer(1), metavar="JOBS", help="batch jobs to keep running")
    s.add_argument("--slurm-partition", metavar="NAME", help="partition (dask-jobqueue's queue)")
    s.add_argument("--slurm-account", metavar="NAME")
    s.add_argument(
        "--slurm-cores",
        type=_integer(1),
        metavar="N",
        help="CPUs per job, shared out as one worker per run (default 1)",
    )
    s.add_argument("--slurm-memory", metavar="SIZE", help="memory per job, e.g. 4GB (default 1GB per core)")
    s.add_argument("--slurm-walltime", metavar="HH:MM:SS", help="per job (default 00:30:00)")
    s.add_argument("--slurm-log-directory", type=directory, metavar="DIR", help="jobs' output (default STUDY_DIR/jobs)")
    add_checkpoint_every(r, default=str(runio.DEFAULT_CHECKPOINT_EVERY))
    add_quiet(r)
    add_log(r)
    a = sub.add_parser("analyze", help="the paper's table, tests and figures into STUDY_DIR/report/")
    a.add_argument("study_dir", type=directory, metavar="STUDY_DIR")
    a.add_argument("--out", type=directory, metavar="DIR", help="default: STUDY_DIR/report")
    _add_analysis_arguments(a)
    st = sub.add_parser(
        "status",
        help="where each study stands: runs finished, partial and not started, cost so far and left",
        description="Read studies without touching them (a `study run` may be working on them).",
    )
    st.add_argument("study_dirs", type=directory, nargs="+", metavar="STUDY_DIR")
    c = sub.add_parser(
        "compare",
        help="several studies side by side: the paper's table and tests for each, one figure of their run champions",
        description="Put studies of the same E side by side (for example another P, G or "
        "simulator), each row labelled with its study's settings.",
    )
    c.add_argument("study_dirs", type=directory, nargs="+", metavar="STUDY_DIR")
    c.add_argument("--out", type=directory, required=True, metavar="DIR")
    _add_analysis_arguments(c)
    return p


def _add_analysis_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of analyze and compare: the bootstrap and the seeds read."""
    p.add_argument(
        "--resamples",
        type=_integer(100),
        default=10000,
        metavar="N",
        help="bootstrap resamples for the tables (default: 10000)",
    )
    p.add_argument("--seed", type=_integer(0), default=0, help="bootstrap seed (default: 0)")
    p.add_argument(
        "--seeds",
        type=_integer(1, MAX_SEEDS),
        metavar="N",
        help="read seeds 0..N-1 only, the seeds every cell holds when a study stopped part-way "
        "through a seed (default: all)",
    )


def _study_from_args(parser: argparse.ArgumentParser, args: argparse.Namespace) -> Study:
    given_preset = args.preset is not None
    existing = (args.out / STUDY_FILE).exists()
    if existing and not given_preset:
        base = load_study(args.out)
        preset = StudyPreset(
            base.treatments,
            base.envs,
            len(base.seeds),
            base.population,
            base.generations,
            selections=base.selections,
            task=base.task,
        )
        sim, mutations = base.sim, base.mutations
    else:
        preset = PRESETS[args.preset or "repro-e2"]
        sim, mutations = SimConfig(**preset.sim), (None,)
    if args.steps is not None:
        sim = SimConfig(**{**sim.to_dict(), "steps": args.steps})
    sim = body_settings(sim, args)
    sim = schedule_config(sim, args, tuple(args.treatments or preset.treatments))
    try:
        if given_preset or not existing:  # a new study states its task's settings (motor, observations)
            sim = tasks.get(args.task or preset.task).new_run_config(sim)
        study = Study(
            treatments=tuple(args.treatments or preset.treatments),
            envs=tuple(args.envs or preset.envs),
            seeds=tuple(range(args.seeds or preset.seeds)),
            population=args.population or preset.population,
            generations=args.generations or preset.generations,
            sim=sim,
            selections=tuple(args.selection or preset.selections),
            mutations=tuple(args.mutation or mutations),
            task=args.task or preset.task,
        )
        # a schedule flag must apply to every treatment of the grid (the study's own cells are
        # checked when study.json is written: `prepare`)
        named = schedule_flags(args)
        if named:
            check_cells(study, study.cells(), named)
    except ValueError as exc:
        parser.error(str(exc))
    return study


#: The Slurm flags that only apply with --slurm JOBS.
SLURM_DETAILS = ("partition", "account", "cores", "memory", "walltime", "log_directory")


def _refuse_ignored(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """A flag that would be ignored is an error, never a silent no-op."""
    if args.command == "run" and args.slurm is None:
        given = [f"--slurm-{k.replace('_', '-')}" for k in SLURM_DETAILS if getattr(args, f"slurm_{k}") is not None]
        if given:
            parser.error(f"{', '.join(given)} only apply with --slurm JOBS (without it the study runs here)")
    if (
        args.command == "run"
        and args.workers is not None
        and (args.slurm is not None or args.dask not in (None, "local"))
    ):
        parser.error(
            "--workers sets the processes of the local pool or of --dask local; a Dask scheduler's "
            "workers and --slurm's jobs bring their own"
        )
    if args.command == "compare":
        seen: dict[Path, Path] = {}
        for d in args.study_dirs:
            if d.resolve() in seen:
                parser.error(f"{d} is given twice (as {seen[d.resolve()]}): compare each study once")
            seen[d.resolve()] = d


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
    return value


def _dask_target(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None | str | cluster.JobQueue:
    """Where `study run` sends its runs: None (a local pool), its --dask string, or a JobQueue from --slurm."""
    if getattr(args, "connect_timeout", None) is not None and args.dask in (None, "local") and args.slurm is None:
        parser.error(
            "--connect-timeout bounds connecting to --dask ADDRESS or FILE, or --slurm: give one, or leave it out"
        )
    if getattr(args, "slurm", None) is None:
        return args.dask
    if args.dask is not None:
        parser.error("--dask and --slurm are alternatives: give one")
    log_directory = getattr(args, "slurm_log_directory", None) or (Path(args.out) / "jobs")
    try:
        return cluster.JobQueue(
            "slurm",
            jobs=args.slurm,
            cores=args.slurm_cores,
            memory=args.slurm_memory,
            walltime=args.slurm_walltime,
            queue=args.slurm_partition,
            account=args.slurm_account,
            threads=args.threads or 1,
            log_directory=os.fspath(Path(log_directory).resolve()),
        )
    except ValueError as exc:
        parser.error(str(exc))


def main(argv=None) -> int:
    import_plugins(argv, PROG)
    parser = build_parser()
    args = parser.parse_args(argv)
    _refuse_ignored(parser, args)
    try:
        if args.command in ("analyze", "compare"):
            return _analyze(args)
        if args.command == "status":
            return print_status(args.study_dirs)
        study = _study_from_args(parser, args)
        interrupt_on_signals()
        mode = "log" if args.quiet or not sys.stderr.isatty() else "bar"
        dask = _dask_target(parser, args)
        summary = run_study(
            study,
            args.out,
            workers=args.workers,
            threads=args.threads,
            dask=dask,
            checkpoint_every=args.checkpoint_every,
            progress=mode,
            adopt_from=tuple(args.adopt_from or ()),
            connect_timeout=args.connect_timeout or cluster.CONNECT_TIMEOUT,
            log=log_of(parser, args),
        )
    except OSError as exc:
        print(f"{PROG}: error: {runio.describe_os_error(exc)}", file=sys.stderr)
        return 2
    except (RunDirError, ValueError, cluster.ClusterError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    actions = ("skipped", "adopted", "started", "resumed", "repaired")
    counts = {a: sum(r["action"] == a for r in summary.done) for a in actions}
    print(
        f"runs: {counts['started']} started, {counts['resumed']} resumed, "
        + (f"{counts['repaired']} repaired, " if counts["repaired"] else "")
        + (f"{counts['adopted']} adopted, " if counts["adopted"] else "")
        + f"{counts['skipped']} already finished, {len(summary.failed)} failed",
        flush=True,
    )
    for r in summary.done:
        if r["action"] == "repaired":
            print(f"  {r['run']}: rebuilt from its checkpoint ({r['damage']})")
    for name, error in summary.failed.items():
        print(f"  {name}: {error}", file=sys.stderr)
    again = f"{PROG} run --out {runio.quote(args.out)}"
    if summary.interrupted:
        print(f"interrupted: every run keeps its last checkpoint; continue with\n  {again}", file=sys.stderr)
        return 130
    if summary.failed:
        print(f"after fixing what is named above, continue with\n  {again}", file=sys.stderr)
        return 1
    print(f"analyse it with\n  {PROG} analyze {runio.quote(args.out)}")
    return 0


def _analyze(args) -> int:
    """analyze and compare: unreadable runs named on the console, no finished run an error."""
    # here, not at the top: the analysis loads scipy and the report matplotlib (seconds of start-up),
    # which `study run` and `study status` do not need
    from .. import analysis, report

    def warn(problem: str) -> None:
        print(f"{PROG}: warning: cannot read a run, left out: {problem}", file=sys.stderr)

    how = {"resamples": args.resamples, "seed": args.seed, "seeds": args.seeds, "on_problem": warn}
    try:
        if args.command == "analyze":
            written = report.analyze(args.study_dir, args.out, **how, require_finished=True)
        else:
            written = report.compare(args.study_dirs, args.out, **how, require_finished=True)
    except analysis.NoFinishedRun as exc:
        again = f"{PROG} run --out {runio.quote(exc.study_dir)}"
        if exc.states.get(analysis.results.OTHER_TASK):  # no rerun finishes them: they are not this study's
            print(
                f"{PROG}: error: {exc}; take the runs of another task (named above) out of its runs/, then {again}",
                file=sys.stderr,
            )
        else:
            print(f"{PROG}: error: {exc}; finish them with {again}", file=sys.stderr)
        return 1
    print(f"report in {written}/: report.md, tables (CSV and Markdown), figures (PNG and SVG)")
    return 0


def entry(argv=None) -> int:
    """The command as a process runs it (`python -m devcomp.study`, `devcomp study`); `study run`
    installs its own signal handlers (main)."""
    return main(argv)
