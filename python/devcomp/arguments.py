"""Command-line arguments the commands share (experiment, study run)."""
from __future__ import annotations

import argparse

from .sim import SCHEDULES, SimConfig


def add_schedule_arguments(p: argparse.ArgumentParser) -> None:
    """--schedule and its parameters: how developing weights move from base to target (SimConfig)."""
    p.add_argument("--schedule", choices=tuple(SCHEDULES), help="developmental schedule of the developing "
                   "simulations (default: linear, the published one; the static ones always use it)")
    p.add_argument("--onset", type=float, metavar="F", help="step and sigmoid: where in the run, 0-1")
    p.add_argument("--steepness", type=float, metavar="K", help="sigmoid: steepness")
    p.add_argument("--exponent", type=float, metavar="K", help="power: exponent (k < 1 early, k > 1 late)")


def schedule_config(config: SimConfig, args) -> SimConfig:
    given = {k: getattr(args, k) for k in ("schedule", "onset", "steepness", "exponent") if getattr(args, k) is not None}
    return SimConfig(**{**config.to_dict(), **given}) if given else config
