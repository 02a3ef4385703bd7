"""The command lines, the top layer: every module here may import the whole library, none is imported by it.

    devcomp experiment --treatment dc --envs 3     # = python -m devcomp.experiment ...
    devcomp study status studies/repro-e2          # = python -m devcomp.study status ...
    devcomp replay runs/dc-E3-seed0                # = python -m devcomp.replay ...

Modules: `arguments` (the flags the commands share, each declared once), `experiment` (one run),
`study` (a study: run, status, analyze, compare; its status printout in `status`) and `replay`
(a champion re-simulated and drawn). `main` is the console command `devcomp`: its first argument
names the command, the rest are that command's, read and answered exactly as its `python -m` form.
"""

from __future__ import annotations

import argparse
import sys

from .._version import __version__

#: devcomp's subcommands and what each does
COMMANDS = {
    "experiment": "evolve one treatment and write its run directory (python -m devcomp.experiment)",
    "study": "run, follow and analyse studies of many runs (python -m devcomp.study)",
    "replay": "re-simulate a run's champion, check it and draw it (python -m devcomp.replay)",
}


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="devcomp",
        description="Developmental compression against catastrophic forgetting (GECCO 2018): the commands.",
        epilog="`devcomp COMMAND --help` gives a command's own flags.",
    )
    p.add_argument("--version", action="version", version=f"devcomp {__version__}")
    p.add_argument(
        "command",
        choices=tuple(COMMANDS),
        metavar="COMMAND",
        help="; ".join(f"{name}: {what}" for name, what in COMMANDS.items()),
    )
    return p


def main(argv=None) -> int:
    """`devcomp COMMAND ARGS...`: the command's `entry(ARGS)` (its exit code)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    # only the first argument is devcomp's: everything after it, --help too, is the command's
    command = build_parser().parse_args(argv[:1]).command
    # each command loaded only when asked for: their imports differ (the replay's matplotlib, ...)
    if command == "experiment":
        from . import experiment as chosen
    elif command == "study":
        from . import study as chosen  # type: ignore[no-redef]
    else:
        from . import replay as chosen  # type: ignore[no-redef]
    return chosen.entry(argv[1:])
