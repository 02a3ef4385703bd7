"""A faulted simulation never wins (issue 36, rule 3).

On a MuJoCo body a blow-up is rewarded before MuJoCo's warning fires, so a faulted episode can
score far above any sound one. A new MuJoCo run states SimConfig(faults="rank-last"): a genome
with a faulted simulation ranks below every genome without one, in selection and as the champion.
A config without the setting means what it meant ("scored": ranked by its score like any other),
so the committed MuJoCo studies keep their bytes. The unstable body here is HalfCheetah-v5 with
its gears ten times Gymnasium's, driven by torque.
"""

import re
from pathlib import Path

import numpy as np
import pytest

import devcomp
from devcomp import evolution, tasks
from devcomp.evolution.engine import ranked_last

gymnasium = pytest.importorskip("gymnasium", reason="the MuJoCo tasks need devcomp[tasks]")
from devcomp.tasks.mujoco import Body, Direction, MujocoTask  # noqa: E402

GEARED = "geared-cheetah"
SETTINGS = dict(steps=200, motor="torque", observations="raw")


@pytest.fixture(scope="module")
def geared(tmp_path_factory):
    xml = Path(gymnasium.__file__).parent.joinpath("envs", "mujoco", "assets", "half_cheetah.xml").read_text()
    path = tmp_path_factory.mktemp("geared") / "half_cheetah_geared.xml"
    path.write_text(re.sub(r'gear="([0-9.]+)"', lambda m: f'gear="{float(m.group(1)) * 10:g}"', xml))
    body = Body(
        "HalfCheetah-v5",
        (("xml_file", str(path)),),
        observations=17,
        actuators=6,
        observed_qpos_from=1,
        ctrl_cost_weight=0.1,
    )
    task = MujocoTask(
        GEARED,
        "HalfCheetah-v5 geared up tenfold (unstable)",
        body,
        (Direction("forward", 0, 1.0), Direction("backward", 0, -1.0)),
    )
    tasks.register(task)
    yield task
    tasks.unregister(GEARED)


def evolve(faults, generations=3):
    t = devcomp.make_treatment("control", 2, GEARED)
    evo = evolution.Evolution(t, 12, 1, devcomp.SimConfig(**SETTINGS, faults=faults), threads=2)
    champions = []
    for _ in range(generations):
        evo.step()
        champions.append(evo.champion())
    return evo, champions


def test_unstated_a_blown_up_genome_wins_as_it_always_did(geared):
    evo, champions = evolve(None, generations=1)
    faulted = evo.current.faults.any(axis=1)
    assert faulted.any() and not faulted.all(), "the body must fault for some genomes, not all"
    assert champions[0].faults.any()  # the blow-up's reward made it the champion
    best_sound = evo.current.scores[~faulted].max()
    assert champions[0].score > 10 * best_sound


def test_rank_last_a_faulted_genome_never_wins_nor_outranks_a_sound_one(geared):
    evo, champions = evolve("rank-last")
    assert not any(c.faults.any() for c in champions)
    faulted = evo.current.faults.any(axis=1)
    # truncation keeps every sound genome before any faulted one: the survivors' faulted are the rest
    if faulted.any():
        assert faulted[np.argmax(faulted) :].all()


def test_a_new_mujoco_run_states_rank_last_and_the_quadruped_refuses_it(geared):
    assert geared.new_run_config(devcomp.SimConfig()).faults == "rank-last"
    assert tasks.get("cheetah-dir").new_run_config(devcomp.SimConfig(faults="scored")).faults == "scored"
    with pytest.raises(ValueError, match="task quadruped does not take SimConfig.faults"):
        devcomp.make_treatment("dc", 2).check_config(devcomp.SimConfig(faults="rank-last"))


def test_ranked_last_moves_the_faulted_below_every_sound_genome_in_every_column():
    values = np.array([[1.0, 5.0], [900.0, 800.0], [2.0, -3.0], [1e6, 4.0]])
    faulted = np.array([False, True, False, True])
    ranked = ranked_last(values, faulted)
    assert (ranked[faulted].max(axis=0) < ranked[~faulted].min(axis=0)).all()
    np.testing.assert_array_equal(ranked[~faulted], values[~faulted])
    assert ranked[3, 0] > ranked[1, 0] and ranked[1, 1] > ranked[3, 1]  # order among the faulted kept
    assert ranked_last(values, np.zeros(4, dtype=bool)) is values


def test_the_run_summary_and_the_report_name_the_champions_faults(geared, tmp_path, capsys):
    from types import SimpleNamespace

    from devcomp.cli import experiment
    from devcomp.report.markdown import faulted_champions_text
    from devcomp.study.model import Variant

    config = devcomp.SimConfig(**SETTINGS, faults="scored")
    result = evolution.run("control", 2, 1, 12, 1, config=config, task=GEARED, out=tmp_path / "run", threads=2)
    assert result.champion.faults.any()
    experiment._summarise(result, 1.0)
    out = capsys.readouterr().out
    assert "the run champion's faulted simulations: forward static" in out, out
    groups = {
        (Variant("dc"), 2): SimpleNamespace(seeds=[0, 1, 2], champion_faulted=[False, True, False]),
        (Variant("control"), 2): SimpleNamespace(seeds=[0, 1], champion_faulted=[False, False]),
    }
    text = faulted_champions_text(SimpleNamespace(groups=groups))
    assert text.startswith("\n\nRun champions with a faulted simulation (1): `dc` E=2 seed 1 (")
    groups[(Variant("dc"), 2)].champion_faulted[1] = False
    assert faulted_champions_text(SimpleNamespace(groups=groups)) == ""  # the committed reports keep their bytes
