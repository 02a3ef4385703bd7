"""Runs against tests/py/data/runs-v0.1, written by the code before selection and mutation were
plug-ins: the published truncation and mutation give those directories to the byte, and those
directories still resume and replay. And the published simulator's developing case (W0 -> We over
the 1000 steps), an outside reference for development, to the static golden cases' tolerances."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import devcomp
from devcomp import evolution, replay, runio

GOLDEN = Path(__file__).parent / "data" / "runs-v0.1"


@pytest.mark.parametrize("name", ["control", "dc", "random", "reverse-dc"])
def test_truncation_run_directories_equal_those_of_version_0_1(name, tmp_path):
    out = tmp_path / name
    evolution.run(
        name, 2, 3, 4, 12, config=devcomp.SimConfig(steps=60), out=out, selection="truncation", mutation="published"
    )
    golden = GOLDEN / f"{name}-E2-seed3"
    # every result file, and nothing else but the run's lock (runio.LOCK, an empty file) and its
    # provenance.json (when and where it ran), which the golden directories predate
    assert runio.read_provenance(out) and not (golden / runio.PROVENANCE).exists()
    made = sorted(p.name for p in out.iterdir() if p.name not in (runio.LOCK, runio.PROVENANCE))
    assert made == sorted(p.name for p in golden.iterdir())
    for path in golden.iterdir():
        ours = (out / path.name).read_bytes()
        if path.name == runio.CONFIG:  # the numpy version may differ on another machine
            strip = lambda b: {k: v for k, v in json.loads(b).items() if not k.endswith("_version")}
            assert strip(ours) == strip(path.read_bytes())
            assert list(json.loads(ours)) == list(json.loads(path.read_bytes()))
        else:
            assert ours == path.read_bytes(), path.name


def test_version_0_1_run_directories_still_resume_and_replay(tmp_path):
    run = tmp_path / "dc"
    shutil.copytree(GOLDEN / "dc-E2-seed3", run)
    config = runio.read_config(run)
    assert (config.selection, config.mutation) == ("truncation", "published")
    replay.replay_champion(replay.run_champion(run))
    extended = evolution.resume(run, generations=16)
    assert len(extended.table) == 8


DEVELOPING = json.loads((Path(__file__).parent / "data" / "golden.json").read_text())["developing_cases"]


@pytest.mark.parametrize("case", DEVELOPING, ids=lambda c: f"env{c['env']}")
def test_developing_case_of_the_published_simulator(case):
    """golden.json's `about_developing`: at step t every weight is ((T-1-t) W0 + t We) / (T-1)."""
    base, target = np.array(case["weights_start"]), np.array(case["weights_end"])
    assert not np.array_equal(base, target)
    result = devcomp.evaluate(base, target, env=case["env"], record=True)
    assert result.fault is None
    # the same tolerances as the static cases (test_sim.py)
    assert np.mean(np.round(result.light, 6)) == pytest.approx(case["fitness_exact_mean"], abs=1e-12)
    assert result.fitness == pytest.approx(case["fitness_exact_mean"], abs=1e-6)
    assert result.fitness == pytest.approx(case["fitness"], abs=2e-6)
    np.testing.assert_allclose(result.light[:5], case["light_first5"], atol=1e-6)
    np.testing.assert_allclose(result.light[-5:], case["light_last5"], atol=1e-6)
    np.testing.assert_allclose(result.position[-1], case["final_position"], atol=1e-6)
    np.testing.assert_array_equal((result.touch == 1).sum(axis=0), case["touch_counts"])
