"""Replays: a run's champion simulated again, checked against its record, and drawn.

    champion = replay.run_champion("runs/dc-E3-seed0")
    replayed = replay.replay_champion(champion)    # raises ReplayMismatch unless every fitness is reproduced

Modules: `champion` (re-simulate and check: what the report and web page use), `pictures` (a
replay drawn: plots and the animation) and `render` (a MuJoCo body drawn headless). This face
imports `champion` only, so that replaying loads no matplotlib. The command is
`python -m devcomp.replay` (`devcomp.cli.replay`; docs/viz.md).
"""

from .champion import Replayed, ReplayMismatch, RunChampion, check_envs, load_run, replay_champion, run_champion

__all__ = ["ReplayMismatch", "Replayed", "RunChampion", "check_envs", "load_run", "replay_champion", "run_champion"]
