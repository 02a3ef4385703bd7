"""The named studies (`study run --preset NAME`): each preset's grid, budget, simulator, selection
methods and task, and what it is for (docs/study.md)."""

from __future__ import annotations

import math
from typing import NamedTuple

from .. import tasks

#: The paper's prose variants of the simulator (shared/spec/simulation.md).
PROSE_SIM = {"touch": "signed", "joint_range": math.pi / 2}


class StudyPreset(NamedTuple):
    treatments: tuple
    envs: tuple
    seeds: int
    population: int
    generations: int  # control-equivalent budget, as in devcomp.evolution
    sim: dict = {}  # SimConfig fields that differ from the published robot
    selections: tuple = (None,)
    description: str = ""
    task: str = tasks.DEFAULT


PRESETS = {
    "paper": StudyPreset(
        ("dc", "control", "random", "reverse-dc"),
        (2, 3, 4),
        100,
        200,
        1500,
        description="the published grid (a cluster job; docs/study.md has its cost)",
    ),
    "repro-e2": StudyPreset(
        ("dc", "control", "random", "reverse-dc"),
        (2,),
        10,
        20,
        120,
        description="our first reproduction, about an hour on 2 cores",
    ),
    "tiny": StudyPreset(("dc", "control"), (2,), 3, 4, 6, description="a smoke test (pair it with --steps)"),
    # docs/results/population.md
    "pop200-g150": StudyPreset(
        ("dc", "control", "random"),
        (2,),
        10,
        200,
        150,
        description="the published population at a tenth of the budget, ~11 core-hours",
    ),
    "paper-e2": StudyPreset(
        ("control", "dc"),
        (2,),
        2,
        200,
        1500,
        description="the published population and budget at E = 2, ~6 core-hours a seed pair",
    ),
    "prose-g150": StudyPreset(
        ("control", "dc"),
        (2,),
        2,
        200,
        150,
        sim=PROSE_SIM,
        description="pop200-g150 with the paper's prose simulator (signed touch, +/-90 deg)",
    ),
    "pop20-g120": StudyPreset(
        ("dc", "control", "random"),
        (2,),
        10,
        20,
        120,
        description="the small corner: repro-e2 without reverse DC (adopt its runs, or selection-e2's)",
    ),
    "pop20-g1500": StudyPreset(
        ("dc", "control"), (2,), 5, 20, 1500, description="a small population with the published generations"
    ),
    "base-mutation": StudyPreset(
        ("dc-base-mutation", "dc"),
        (2,),
        2,
        200,
        150,
        description="DC with W0-only mutation (the published code) beside DC",
    ),
    # docs/results/paper-table.md: the paper's table at P = 200 and a tenth of its budget
    "table-e2": StudyPreset(
        ("dc", "control", "random", "reverse-dc"),
        (2,),
        10,
        200,
        150,
        description="pop200-g150 with reverse DC (adopt its runs), ~3 core-hours for reverse DC",
    ),
    "table-e34": StudyPreset(
        ("dc", "control", "random", "reverse-dc"),
        (3, 4),
        10,
        200,
        150,
        description="the paper's E = 3 and 4 rows at P = 200, G = 150, ~50 core-hours",
    ),
    # docs/results/schedules.md
    "schedules-e2": StudyPreset(
        ("dc", "dc-step", "dc-sigmoid", "dc-timed", "control"),
        (2,),
        5,
        20,
        120,
        description="DC's developmental programs beside linear DC and control, under an hour",
    ),
    # docs/results/extensions.md
    "selection-e2": StudyPreset(
        ("dc", "control"),
        (2,),
        5,
        20,
        120,
        selections=("truncation", "worst-env", "lexicase", "afpo"),
        description="DC and control under four selection methods, about an hour",
    ),
    # docs/results/tasks.md: the paper's setting on MuJoCo bodies (the tasks extra)
    "cheetah-dir-e2": StudyPreset(
        ("dc", "control", "random"),
        (2,),
        10,
        20,
        120,
        description="HalfCheetah forward and backward, one controller: about an hour on 2 cores",
        task="cheetah-dir",
    ),
    "ant-dir-e4": StudyPreset(
        ("dc", "control", "random"),
        (4,),
        10,
        20,
        120,
        description="Ant toward +x, -x, +y and -y, one controller: several core-hours",
        task="ant-dir",
    ),
}
