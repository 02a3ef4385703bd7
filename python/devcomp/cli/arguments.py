"""The flags and argument types the command lines share, each flag declared once with one help text.

A flag that several commands take (`--task`, `--selection`, `--population`, ...) is added by one
function here; a command passes only what differs, its default (`default=`), and whether it takes
one value or several (`many=`: a study's grid takes several, a run one).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from .. import loggers, mutation, registry, selection, tasks, treatments
from ..sim import SCHEDULES, SimConfig

INT_MAX = 2**31 - 1  # the simulator's integers are C ints


def integer_argument(minimum: int, maximum: int | None = None, where: str = ""):
    """An argparse type: an integer in [minimum, maximum], or a one-line error saying which (and
    `where` the range holds: " on task toy-line")."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if maximum is not None and maximum - minimum < 100 and not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"must be an integer from {minimum} to {maximum}{where}, got {value}")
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


def doc(page: str) -> str:
    """A page of docs/ as a message names it, with where it is: a wheel does not carry docs/."""
    return f"docs/{page}, in devcomp's repository and sdist"


PLUGIN_HELP = (
    "import MODULE first: a module that registers treatments, selection methods, mutation "
    f"operators or tasks ({doc('extending.md')}); repeatable"
)


def import_plugins(argv, prog: str) -> None:
    """Import the --plugin modules of a command line before its parser is built, since the
    parser's choices (treatments, selections, mutations, tasks) come from the registries they fill.
    A module that cannot be imported is a bad argument: one line on stderr, exit 2."""
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--plugin", action="append", default=[])
    known, _ = pre.parse_known_args(sys.argv[1:] if argv is None else argv)
    try:
        registry.import_modules(known.plugin, "this command", field="")
    except ValueError as exc:
        print(f"{prog}: error: argument --plugin: {exc}", file=sys.stderr)
        raise SystemExit(2) from None


def peek(argv, flag: str) -> str | None:
    """The value a command line gives `flag`, read before its parser is built (the last one given);
    None when it is absent or has no value, which the parser proper then reports."""
    pre = argparse.ArgumentParser(add_help=False, exit_on_error=False)
    pre.add_argument(flag)
    try:
        known, _ = pre.parse_known_args(sys.argv[1:] if argv is None else argv)
    except argparse.ArgumentError:
        return None
    return getattr(known, flag.lstrip("-").replace("-", "_"))


def given_task(argv) -> str | None:
    """The registered task a command line names with --task (before its parser is built), or None."""
    task = peek(argv, "--task")
    return task if task in tasks.names() else None


#: What each shared flag means: the start of its help on every command that takes it (tests/py/test_cli.py)
HELP = {
    "--plugin": PLUGIN_HELP,
    "--task": "the body, a registered task",
    "--selection": "selection method",
    "--mutation": "mutation operator",
    "--envs": "number of environments E: a run uses environments 0..E-1 of its task",
    "--population": "population size",
    "--generations": "control-equivalent budget; dc and reverse-dc run G/2 generations",
    "--steps": "simulation length in steps; anything but 1000 departs from the published robot: for smoke tests only",
    "--threads": "simulator threads of a run; results are identical whatever N is",
    "--checkpoint-every": "write a checkpoint and the results every K generations; a resumed run keeps its own",
    "--quiet": "plain log lines instead of a progress bar (also the default when stderr is not a terminal)",
    "--schedule": "developmental schedule of the developing simulations (default: linear, the published one; "
    "the static ones always use it)",
    "--onset": "step and sigmoid: where in the run, 0-1",
    "--steepness": "sigmoid: steepness",
    "--exponent": "power: exponent (k < 1 early, k > 1 late)",
    "--log": "send the run to an experiment tracker as it goes (a study: its runs grouped); the run's files "
    "are the same with and without it, and a tracker that fails is one warning",
    "--log-uri": "where the tracker is",
    "--motor": "a MuJoCo task's motor model: servo, the paper's joint-angle target and servo (a new run's "
    "default), or torque, the motor value as the actuator's control (docs/tasks.md)",
    "--observations": "a MuJoCo task's sensors: scaled into [-1, 1] by the task's calibration (a new run's "
    "default), or raw",
}


def add_plugin(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plugin", action="append", metavar="MODULE", help=HELP["--plugin"])


def add_task(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--task",
        choices=tasks.names(),
        help=f"{HELP['--task']} (default: {default}); the MuJoCo bodies need pip install 'devcomp[tasks]' "
        f"({doc('tasks.md')})",
    )


def add_selection(p: argparse.ArgumentParser, many: bool = False) -> None:
    p.add_argument(
        "--selection",
        choices=selection.names(),
        nargs="+" if many else None,
        metavar="S" if many else None,  # one value: argparse shows the choices
        help=f"{HELP['--selection']}, from {', '.join(selection.names())} (default: the treatment's own; "
        "the published one is truncation)" + ("; each one given is combined with every treatment" if many else ""),
    )


def add_mutation(p: argparse.ArgumentParser, many: bool = False) -> None:
    p.add_argument(
        "--mutation",
        choices=mutation.names(),
        nargs="+" if many else None,
        metavar="M" if many else None,
        help=f"{HELP['--mutation']}, from {', '.join(mutation.names())} (default: the treatment's own; "
        "the published one is 'published')" + ("; each one given is combined with every treatment" if many else ""),
    )


def add_envs(p: argparse.ArgumentParser, default: str, task: str | None = None, many: bool = False) -> None:
    """--envs E. Its upper limit is the task's number of environments: `task`'s (checked as the flag
    is read), or, when the task is not known before the parse (a study's comes from its preset or
    study.json), the study's check of its grid."""
    body = tasks.get(task or tasks.DEFAULT)
    envs = f"1-{body.max_envs} on {body.name} ({', '.join(body.env_names)})"
    limit = envs if task is not None else f"from 1 to the task's number of environments, {envs}"
    p.add_argument(
        "--envs",
        type=integer_argument(1, body.max_envs, "" if body.name == tasks.DEFAULT else f" on task {body.name}")
        if task is not None
        else integer_argument(1),
        metavar="E",
        nargs="+" if many else None,
        help=f"{HELP['--envs']}; E is {limit} (default: {default})",
    )


def add_population(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--population", type=integer_argument(1), metavar="P", help=f"{HELP['--population']} (default: {default})"
    )


def add_generations(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--generations", type=integer_argument(1), metavar="G", help=f"{HELP['--generations']} (default: {default})"
    )


def add_steps(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--steps", type=integer_argument(2, INT_MAX), metavar="T", help=f"{HELP['--steps']} (default: {default})"
    )


def add_body_settings(p: argparse.ArgumentParser) -> None:
    """--motor and --observations: a MuJoCo task's settings, stated by every new run (the quadruped
    refuses them, naming the field)."""
    p.add_argument("--motor", choices=("servo", "torque"), help=HELP["--motor"])
    p.add_argument("--observations", choices=("scaled", "raw"), help=HELP["--observations"])


def body_settings(config: SimConfig, args: argparse.Namespace) -> SimConfig:
    """`config` with the --motor and --observations given on the command line."""
    given = {name: getattr(args, name) for name in ("motor", "observations") if getattr(args, name) is not None}
    return SimConfig(**{**config.to_dict(), **given}) if given else config


def add_threads(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--threads", type=integer_argument(1, INT_MAX), metavar="N", help=f"{HELP['--threads']} (default: {default})"
    )


def add_checkpoint_every(p: argparse.ArgumentParser, default: str) -> None:
    p.add_argument(
        "--checkpoint-every",
        type=integer_argument(1),
        metavar="K",
        help=f"{HELP['--checkpoint-every']} (default: {default})",
    )


def add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true", help=HELP["--quiet"])


def add_log(p: argparse.ArgumentParser) -> None:
    """--log LOGGER and --log-uri URI (the logger's own default without it)."""
    p.add_argument(
        "--log",
        choices=loggers.names(),
        help=f"{HELP['--log']}; mlflow needs pip install 'devcomp[track]' ({doc('study.md')})",
    )
    p.add_argument(
        "--log-uri",
        metavar="URI",
        help=f"{HELP['--log-uri']}: mlflow's tracking URI, a server (http://HOST:PORT) or a local store "
        "(a directory; default: ./mlruns)",
    )


def log_of(parser: argparse.ArgumentParser, args: argparse.Namespace) -> tuple[str, str | None] | None:
    """The (logger, uri) of --log and --log-uri, its client checked; --log-uri alone is an error."""
    if args.log is None:
        if args.log_uri is not None:
            parser.error("--log-uri needs --log")
        return None
    if args.log_uri is not None and not args.log_uri.strip():
        parser.error("argument --log-uri: must not be empty")
    logger = loggers.get(args.log)
    try:
        logger.check()
    except ValueError as exc:
        parser.error(str(exc))
    _show_tracking_warnings(parser.prog)
    return (args.log, logger.resolve(args.log_uri))


def _show_tracking_warnings(prog: str) -> None:
    """A tracker's warning on a command line: one line, as the command's other messages."""
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, loggers.TrackingWarning):
            print(f"{prog}: warning: {message}", file=sys.stderr, flush=True)
        else:
            shown(message, category, filename, lineno, file, line)

    warnings.showwarning = show


def add_schedule_arguments(p: argparse.ArgumentParser) -> None:
    """--schedule and its parameters: how developing weights move from base to target (SimConfig)."""
    p.add_argument("--schedule", choices=tuple(SCHEDULES), help=HELP["--schedule"])
    p.add_argument("--onset", type=float, metavar="F", help=HELP["--onset"])
    p.add_argument("--steepness", type=float, metavar="K", help=HELP["--steepness"])
    p.add_argument("--exponent", type=float, metavar="K", help=HELP["--exponent"])


SCHEDULE_FLAGS = ("schedule", "onset", "steepness", "exponent")


def schedule_flags(args) -> dict:
    """The schedule fields the command line named: what `Treatment.check_config` must see as asked
    even when a value is the default (`--schedule linear` to dc-timed is refused, not ignored)."""
    return {k: getattr(args, k) for k in SCHEDULE_FLAGS if getattr(args, k) is not None}


def schedule_config(config: SimConfig, args, treatment_names=()) -> SimConfig:
    """`config` with the schedule flags given. A flag for a schedule field one of the
    `treatment_names` fixes is refused naming that treatment (`dc-step --onset 0.3`), before the
    flags meet a schedule the user did not choose."""
    given = schedule_flags(args)
    for name in treatment_names:
        own = treatments.spec(name).sim
        for field, value in given.items():
            if field in own and value != own[field]:
                raise ValueError(
                    f"treatment {name} fixes SimConfig.{field} = {own[field]!r}, got {value!r}; "
                    "leave it out, or choose a treatment that takes it"
                )
        for field, value in given.items():
            if field in own and len(treatment_names) == 1:  # in a grid it may be for another treatment
                raise ValueError(f"treatment {name} fixes SimConfig.{field} = {value!r} already: leave --{field} out")
    if not given:
        return config
    try:
        return SimConfig(**{**config.to_dict(), **given})
    except ValueError as exc:
        if "schedule" in given:
            raise
        raise ValueError(f"{exc} (no --schedule was given, so the schedule is {config.schedule!r})") from None
