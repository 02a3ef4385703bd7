"""devcomp.replay: a run's champion replays to the recorded fitness exactly, tampering is caught."""

import json
import shutil

import numpy as np
import pytest
from PIL import Image

from devcomp import SimConfig, evolution, replay, runio
from devcomp.cli import replay as replay_cli

SHORT = SimConfig(steps=60)


def tiny_run(root, treatment, envs=2):
    out = root / f"{treatment}-E{envs}"
    evolution.run(treatment, envs, seed=3, population=4, generations=6, config=SHORT, threads=1, out=out)
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return {t: tiny_run(root, t) for t in ("control", "dc", "reverse-dc")}


@pytest.fixture
def dc_copy(runs, tmp_path):
    """A copy of the DC run, free to tamper with."""
    return shutil.copytree(runs["dc"], tmp_path / "dc")


def rewrite_champion(run_dir, change):
    path = run_dir / runio.CHAMPION
    arrays = runio.read_npz(path, [])
    change(arrays)
    runio.atomic_write(path, runio.npz_bytes(arrays))


@pytest.mark.parametrize(
    "treatment, labels",
    [
        ("control", ["static W", "static W"]),
        ("dc", ["static W0", "developing W0 -> W_front", "static W0", "developing W0 -> W_back"]),
        ("reverse-dc", ["static T", "developing B_front -> T", "static T", "developing B_back -> T"]),
    ],
)
def test_replay_reproduces_the_recorded_fitness_exactly(runs, treatment, labels):
    champion = replay.run_champion(runs[treatment])
    replayed = replay.replay_champion(champion)
    assert [r.label for r in replayed] == labels
    assert [r.env for r in replayed] == sorted(r.env for r in replayed)
    saved = runio.read_champion(runs[treatment])
    t = champion.treatment
    for r in replayed:
        j = (t.developing_simulation if r.developmental else t.static_simulation)[r.env]
        assert r.evaluation.fitness == saved.fitness[j]  # to the last bit
        assert len(r.evaluation.light) == SHORT.steps


def test_a_tampered_genome_is_caught(dc_copy, capsys):
    def nudge_front_target(a):
        a["genome"][1, 4, 2] = -0.5 if a["genome"][1, 4, 2] > 0 else 0.5  # sheet 1 = W_front

    rewrite_champion(dc_copy, nudge_front_target)
    with pytest.raises(replay.ReplayMismatch) as caught:
        replay.replay_champion(replay.run_champion(dc_copy))
    message = str(caught.value)
    # only the one simulation that reads W_front differs, and the message says which
    assert "front, developing W0 -> W_front: replayed fitness" in message
    assert "static" not in message and "back" not in message
    assert str(dc_copy / runio.CHAMPION) in message
    # the command fails, says so, and draws nothing
    assert replay_cli.main([str(dc_copy), "--out", str(dc_copy / "pictures")]) == 1
    assert "does not reproduce" in capsys.readouterr().err
    assert not (dc_copy / "pictures").exists()


def test_a_tampered_recorded_fitness_is_caught(dc_copy):
    rewrite_champion(dc_copy, lambda a: a["fitness"].__setitem__(0, np.nextafter(a["fitness"][0], 1)))
    with pytest.raises(replay.ReplayMismatch, match="front, developing W0 -> W_front"):
        replay.replay_champion(replay.run_champion(dc_copy))


def test_a_changed_simulator_configuration_is_caught(dc_copy):
    path = dc_copy / runio.CONFIG
    config = json.loads(path.read_text())
    config["sim"]["steps"] = 61
    path.write_text(json.dumps(config))
    with pytest.raises(replay.ReplayMismatch):
        replay.replay_champion(replay.run_champion(dc_copy))


def test_the_command_writes_plots_series_and_an_animation(runs, tmp_path, capsys):
    out = tmp_path / "pictures"
    assert replay_cli.main([str(runs["dc"]), "--out", str(out), "--every", "20", "--animate", "1"]) == 0
    names = {p.name for p in out.iterdir()}
    series = {f"timeseries-{e}-{k}.png" for e in ("front", "back") for k in ("static", "developing")}
    assert {"trajectories.png", "walk-back.gif", replay_cli.SUMMARY} | series <= names
    for name in series | {"trajectories.png"}:
        with Image.open(out / name) as image:
            rgb = np.asarray(image.convert("RGB"))
        assert (rgb.min(axis=-1) < 200).mean() > 0.01, name  # drawn on, not a white page
    with Image.open(out / "walk-back.gif") as gif:
        assert gif.n_frames == 3  # steps 0, 20, 40 of 60
    summary = json.loads((out / replay_cli.SUMMARY).read_text())
    assert [s["fitness"] == s["recorded"] for s in summary["simulations"]] == [True] * 4
    assert "walk-back.gif" in summary["files"]
    assert "front  static W0" in capsys.readouterr().out


def test_env_selection_and_default_out(runs, tmp_path):
    run_dir = shutil.copytree(runs["control"], tmp_path / "control")
    assert replay_cli.main([str(run_dir), "--env", "1", "--no-animation"]) == 0
    names = {p.name for p in (run_dir / "replay").iterdir()}
    assert names == {"trajectories.png", "timeseries-back-static.png", replay_cli.SUMMARY}


def test_a_generation_champion_comes_from_the_run_directory_and_is_checked(runs, monkeypatch):
    # nothing may be evolved again: the genome is read, the replay checks it against the table
    monkeypatch.setattr(evolution, "run", lambda *a, **k: pytest.fail("re-evolved the run"))
    table = runio.read_table(runs["dc"])
    champion = replay.run_champion(runs["dc"], generation=1)
    np.testing.assert_array_equal(champion.genome, runio.read_champions(runs["dc"])[1])
    replayed = replay.replay_champion(champion)
    row = table[1]
    assert [r.evaluation.fitness for r in replayed] == [
        row["fitness_front"],
        row["dev_fitness_front"],
        row["fitness_back"],
        row["dev_fitness_back"],
    ]
    # the last generation's champion is the run champion
    last = replay.run_champion(runs["dc"], generation=len(table) - 1)
    np.testing.assert_array_equal(last.genome, runio.read_champion(runs["dc"]).genome)


def test_a_generation_row_that_does_not_reproduce_is_caught(dc_copy):
    path = dc_copy / runio.TABLE
    table = runio.read_table(dc_copy)
    table["fitness_back"][1] += 1e-3
    path.write_bytes(runio.csv_bytes(table))
    champion = replay.run_champion(dc_copy, generation=1)
    with pytest.raises(replay.ReplayMismatch, match="does not reproduce"):
        replay.replay_champion(champion)


def test_a_champions_file_that_does_not_match_the_table_is_an_error(dc_copy):
    genomes = runio.read_champions(dc_copy)
    (dc_copy / runio.CHAMPIONS).write_bytes(runio.npz_bytes({"genomes": genomes[:-1]}))
    with pytest.raises(runio.RunDirError, match="champions.npz"):
        replay.run_champion(dc_copy, generation=0)


@pytest.mark.parametrize(
    "argv, message",
    [(["--env", "2"], "environment 2 is not in this run"), (["--generation", "99"], "generation 99 is not recorded")],
)
def test_bad_arguments_are_errors_that_say_why(runs, argv, message, capsys):
    assert replay_cli.main([str(runs["dc"]), *argv]) == 2
    assert message in capsys.readouterr().err


def test_a_missing_run_is_an_error(tmp_path, capsys):
    assert replay_cli.main([str(tmp_path / "nothing")]) == 2
    assert "no such file" in capsys.readouterr().err


@pytest.fixture
def no_simulation(monkeypatch):
    """Fails the test if anything is simulated: bad input must be refused before that."""
    monkeypatch.setattr(replay.champion, "evaluate", lambda *a, **k: pytest.fail("simulated before refusing"))


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--fps", "0"], "argument --fps: must be an integer from 1 to 100, got 0"),
        (["--fps", "-3"], "argument --fps: must be an integer from 1 to 100, got -3"),
        (["--fps", "1e9"], "argument --fps: expected an integer, got '1e9'"),
        (["--every", "0"], "argument --every: must be an integer at least 1, got 0"),
        (["--env", "0", "--env", "0"], "argument --env: 0 given more than once"),
        (["--generation", "-1"], "argument --generation: must be an integer at least 0, got -1"),
        (["--out", ""], "argument --out: must not be empty"),
    ],
)
def test_bad_arguments_are_refused_before_simulating(runs, no_simulation, capsys, argv, message):
    with pytest.raises(SystemExit) as exit_:
        replay_cli.main([str(runs["dc"]), *argv])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and message in err.strip().splitlines()[-1]


def test_bad_places_and_environments_are_refused_before_simulating(runs, no_simulation, tmp_path, capsys):
    (tmp_path / "file").write_text("mine")
    cases = [
        (["--out", str(tmp_path / "file")], f"{tmp_path / 'file'}: exists and is not a directory"),
        (
            ["--out", str(tmp_path / "file" / "pictures")],
            f"cannot create {tmp_path / 'file' / 'pictures'}: Not a directory",
        ),
        (["--out", "/proc/devcomp-pictures"], "cannot create /proc/devcomp-pictures: No such file or directory"),
        # the run's task bounds --env and --animate, not the quadruped's four environments
        (["--env", "7"], "environment 7 is not in this run, which uses 0 to 1 (front, back)"),
        (["--animate", "4"], "--animate 4: environment 4 is not replayed"),
        (["--env", "0", "--animate", "1", "--out", str(tmp_path / "p")], "--animate 1: environment 1 is not replayed"),
        (["--generation", "99", "--out", str(tmp_path / "p")], "generation 99 is not recorded"),
    ]
    for argv, message in cases:
        assert replay_cli.main([str(runs["dc"]), *argv]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], (argv, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # no trace
    assert (tmp_path / "file").read_text() == "mine"


def test_the_frame_stride_gives_a_short_episode_its_frames():
    from devcomp.replay.pictures import MIN_FRAMES, animation_note, frame_stride

    assert frame_stride(1000) == 10  # 100 frames, the default of a whole episode
    assert frame_stride(8) == 1 and frame_stride(60) == 2 and frame_stride(200) == 6
    for steps in range(1, 1200, 7):
        assert len(range(0, steps, frame_stride(steps))) >= min(MIN_FRAMES, steps), steps
    assert frame_stride(8, every=10) == 10  # given, it is kept
    assert animation_note(8, 1) == "8 frames of the episode's 8 steps (every step)"


def test_a_short_episode_is_animated_with_its_frames_and_says_so(runs, tmp_path, capsys):
    out = tmp_path / "pictures"
    assert replay_cli.main([str(runs["dc"]), "--out", str(out), "--animate", "1"]) == 0
    with Image.open(out / "walk-back.gif") as gif:
        assert gif.n_frames == 30  # every 2nd step of 60: at least 30 frames, not the 6 of every 10th
    assert "walk-back.gif: 30 frames of the episode's 60 steps (every 2nd step)" in capsys.readouterr().out
