"""Command-line arguments the commands share (experiment, study run)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .sim import SCHEDULES, SimConfig

INT_MAX = 2**31 - 1  # the simulator's integers are C ints


def integer_argument(minimum: int, maximum: int | None = None):
    """An argparse type: an integer in [minimum, maximum], or a one-line error saying which."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if maximum is not None and maximum - minimum < 100 and not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"must be an integer from {minimum} to {maximum}, got {value}")
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"must be an integer at most {maximum}, got {value}")
        return value

    return parse


def directory(text: str) -> Path:
    """A path argument: an empty one is an error, not the current directory."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    return Path(text)


PLUGIN_HELP = (
    "import MODULE first: a module that registers treatments, selection methods or mutation "
    "operators (docs/extending.md); repeatable"
)


def import_plugins(argv, prog: str) -> None:
    """Import the --plugin modules of a command line before its parser is built, since the
    parser's choices (treatments, selections, mutations) come from the registries they fill.
    A module that cannot be imported is a bad argument: one line on stderr, exit 2."""
    import sys

    from . import registry

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--plugin", action="append", default=[])
    known, _ = pre.parse_known_args(sys.argv[1:] if argv is None else argv)
    try:
        registry.import_modules(known.plugin, "this command", field="")
    except ValueError as exc:
        print(f"{prog}: error: argument --plugin: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


def add_schedule_arguments(p: argparse.ArgumentParser) -> None:
    """--schedule and its parameters: how developing weights move from base to target (SimConfig)."""
    p.add_argument(
        "--schedule",
        choices=tuple(SCHEDULES),
        help="developmental schedule of the developing "
        "simulations (default: linear, the published one; the static ones always use it)",
    )
    p.add_argument("--onset", type=float, metavar="F", help="step and sigmoid: where in the run, 0-1")
    p.add_argument("--steepness", type=float, metavar="K", help="sigmoid: steepness")
    p.add_argument("--exponent", type=float, metavar="K", help="power: exponent (k < 1 early, k > 1 late)")


SCHEDULE_FLAGS = ("schedule", "onset", "steepness", "exponent")


def schedule_flags(args) -> dict:
    """The schedule fields the command line named: what `Treatment.check_config` must see as asked
    even when a value is the default (`--schedule linear` to dc-timed is refused, not ignored)."""
    return {k: getattr(args, k) for k in SCHEDULE_FLAGS if getattr(args, k) is not None}


def schedule_config(config: SimConfig, args) -> SimConfig:
    given = schedule_flags(args)
    return SimConfig(**{**config.to_dict(), **given}) if given else config
