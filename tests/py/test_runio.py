"""The files of a run directory (devcomp.runio): what a run writes loads back whole, every damage to a
checkpoint or config is a clear error that touches nothing, and the bytes depend only on the run.

Runs here use a cheap fake evaluator (no simulator): only the files matter.
"""

import json
import zipfile

import numpy as np
import pytest

import devcomp
from devcomp import evolution, runio
from devcomp.evolution import resume

_COEF = np.cos(np.arange(40.0)).reshape(5, 8)


def fake_evaluator(bases, targets, envs, config=None, threads=None):
    """A deterministic fitness of each simulation's weights and environment; a few simulations fault."""
    x = np.einsum("nio,io->n", bases, _COEF) + 0.5 * np.einsum("nio,io->n", targets, _COEF) + envs
    faults = np.sin(17.0 * x) > 0.97
    return np.where(faults, 0.0, 0.1 + 0.01 * np.sin(5.0 * x)), faults


def fast(**kwargs):
    return evolution.run(evaluator=fake_evaluator, **kwargs)


def test_written_files_load_back(tmp_path):
    result = fast(treatment="reverse-dc", envs=3, seed=2, population=6, generations=10, out=tmp_path)
    # the results, the empty lock the writer held (hidden, not a result) and the provenance
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(runio.RESULT_FILES + (runio.LOCK, runio.PROVENANCE))
    assert (tmp_path / runio.LOCK).read_bytes() == b""
    c = runio.read_champion(tmp_path)
    for field in ("genome", "fitness", "faults", "env_fitness", "dev_fitness", "simulations"):
        np.testing.assert_array_equal(getattr(c, field), getattr(result.champion, field))
    assert (c.treatment, c.envs, c.sheet_names, c.score, c.generation) == (
        "reverse-dc",
        3,
        ("B_front", "B_back", "B_right", "T"),
        result.champion.score,
        result.champion.generation,
    )
    table = runio.read_table(tmp_path)
    assert table.dtype == result.table.dtype
    for field in table.dtype.names:
        np.testing.assert_array_equal(table[field], result.table[field])
    config = json.loads((tmp_path / "config.json").read_text())
    assert config == result.config
    assert (
        config["treatment"],
        config["envs"],
        config["population"],
        config["generations"],
        config["budget_generations"],
    ) == ("reverse-dc", 3, 6, 5, 10)
    assert config["sim"]["steps"] == 1000 and "devcomp_version" in config
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    np.testing.assert_array_equal(runio.read_population(tmp_path), result.genomes)
    np.testing.assert_array_equal(runio.read_champions(tmp_path)[-1], result.champion.genome)
    # one public name each: the package's face holds no second name for runio's readers
    assert devcomp.runio is runio and not {"load_table", "load_champion"} & set(dir(devcomp))


def test_a_checkpoint_reads_back_to_a_state_that_writes_the_same_bytes(tmp_path):
    fast(treatment="dc", envs=2, seed=1, population=6, generations=20, stop_after=3, out=tmp_path)
    evo = evolution.Evolution(devcomp.make_treatment("dc", 2), 6, seed=1, evaluator=fake_evaluator)
    path = tmp_path / runio.CHECKPOINT
    state = runio.read_checkpoint(path, evo.identity(), evo.treatment, 6, evo.dtype, evo.trait_names)
    assert (state.generation, len(state.table), len(state.champions)) == (2, 3, 3)
    assert runio.checkpoint_bytes(evo.identity(), state) == path.read_bytes()


def _damage_truncate(path):
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])


def _damage_flip(path):
    data = bytearray(path.read_bytes())
    # inside the genomes array's data, so only the CRC can tell
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("genomes.npy")
    data[info.header_offset + 200] ^= 0x10
    path.write_bytes(bytes(data))


def _damage_garbage(path):
    path.write_bytes(b"not a checkpoint at all")


def _damage_drop_member(path):
    arrays = dict(np.load(path, allow_pickle=False))
    del arrays["rng_state"]
    path.write_bytes(runio.npz_bytes(arrays))


def _damage_other_run(path):
    arrays = dict(np.load(path, allow_pickle=False))
    identity = json.loads(str(arrays["identity"]))
    identity["population"] = 7
    arrays["identity"] = np.array(json.dumps(identity, sort_keys=True))
    path.write_bytes(runio.npz_bytes(arrays))


def _damage_shape(path):
    arrays = dict(np.load(path, allow_pickle=False))
    arrays["genomes"] = arrays["genomes"][:-1]
    path.write_bytes(runio.npz_bytes(arrays))


@pytest.mark.parametrize(
    "damage,message",
    [
        (_damage_truncate, "corrupt or truncated"),
        (_damage_flip, "corrupt or truncated"),
        (_damage_garbage, "corrupt or truncated"),
        (_damage_drop_member, "corrupt or not a devcomp file: missing rng_state"),
        (_damage_other_run, r"made by a different run \(population: 7 in the checkpoint, 6 in this run"),
        (_damage_shape, "genomes has shape"),
    ],
)
def test_a_damaged_checkpoint_is_a_clear_error_and_touches_nothing(tmp_path, damage, message, tree):
    fast(treatment="dc", envs=2, seed=1, population=6, generations=20, stop_after=3, out=tmp_path)
    damage(tmp_path / "checkpoint.npz")
    before = tree(tmp_path)
    with pytest.raises(runio.RunDirError, match=f"checkpoint.npz: {message}"):
        resume(tmp_path, evaluator=fake_evaluator)
    assert tree(tmp_path) == before


def test_a_checkpoint_from_another_run_is_refused(tmp_path):
    fast(treatment="dc", envs=2, seed=1, population=6, generations=20, stop_after=3, out=tmp_path / "a")
    fast(treatment="dc", envs=2, seed=2, population=6, generations=20, stop_after=3, out=tmp_path / "b")
    (tmp_path / "a" / "checkpoint.npz").write_bytes((tmp_path / "b" / "checkpoint.npz").read_bytes())
    with pytest.raises(runio.RunDirError, match="seed: 2 in the checkpoint, 1 in this run"):
        resume(tmp_path / "a", evaluator=fake_evaluator)


def test_a_corrupt_config_is_a_clear_error(tmp_path):
    fast(treatment="dc", envs=2, population=4, generations=8, stop_after=2, out=tmp_path)
    (tmp_path / "config.json").write_text('{"treatment": "dc", ')
    with pytest.raises(runio.RunDirError, match="config.json: corrupt or truncated"):
        resume(tmp_path, evaluator=fake_evaluator)
    with pytest.raises(runio.RunDirError, match="config.json: no such file"):
        resume(tmp_path / "nothing-here", evaluator=fake_evaluator)


def test_npz_bytes_do_not_depend_on_the_clock(monkeypatch):
    arrays = {"a": np.arange(3.0), "s": np.array("text")}
    first = runio.npz_bytes(arrays)
    monkeypatch.setattr("time.time", lambda: 2e9)
    assert runio.npz_bytes(arrays) == first
