"""The 3-D replay page (devcomp.web, replay --html): its content, and the page in a real headless
Chromium (skipped, with the reason, where no Chromium is installed)."""

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

from devcomp import SimConfig, evaluate, evolution, replay, web
from devcomp.cli import replay as replay_cli
from devcomp.sim import CAPSULE_LENGTH, CAPSULE_RADIUS

SHORT = SimConfig(steps=50)
EVERY = 5
WIDTH, HEIGHT = 1200, 700


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("web") / "dc-E2"
    evolution.run("dc", 2, seed=3, population=4, generations=6, config=SHORT, threads=1, out=out)
    return out


@pytest.fixture(scope="module")
def page(run_dir):
    """replay --html of the tiny run: the page of its static simulation in the front environment."""
    assert replay_cli.main([str(run_dir), "--html", "--no-animation", "--every", str(EVERY), "--env", "0"]) == 0
    path = run_dir / "replay" / "walk-front.html"
    assert path.is_file()
    return path


def test_meshes_have_the_robots_dimensions():
    vertices, triangles = web.capsule_mesh()
    assert np.isclose(vertices[:, 2].max(), CAPSULE_LENGTH / 2 + CAPSULE_RADIUS)
    assert np.isclose(vertices[:, 2].min(), -CAPSULE_LENGTH / 2 - CAPSULE_RADIUS)
    assert np.allclose(np.hypot(vertices[:, 0], vertices[:, 1]).max(), CAPSULE_RADIUS)
    assert triangles.min() == 0 and triangles.max() == len(vertices) - 1
    # closed surface: every edge is shared by exactly two triangles
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    assert set(np.unique(edges, axis=0, return_counts=True)[1]) == {2}
    box, faces = web.box_mesh((0.1, 0.1, 0.04))
    assert np.allclose(np.ptp(box, axis=0), (0.1, 0.1, 0.04)) and len(faces) == 12
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    assert set(np.unique(edges, axis=0, return_counts=True)[1]) == {2}


def test_frames_follow_the_record(run_dir):
    champion = replay.run_champion(run_dir)
    e = evaluate(champion.genome[0], env=0, config=SHORT, record=True)
    fig = web.figure(e, every=EVERY)
    steps = [int(f.name) for f in fig.frames]
    assert steps == list(range(0, 50, EVERY)) + [49]
    # a frame's torso box is the recorded pose: its vertices' centre is the torso's position
    for frame in (fig.frames[0], fig.frames[-1]):
        t = int(frame.name)
        torso = frame.data[0]
        centre = np.mean([torso.x, torso.y, torso.z], axis=1)
        np.testing.assert_allclose(centre, e.body_positions[t, 0], atol=1e-6)
        light = frame.data[9]
        np.testing.assert_allclose(np.mean([light.x, light.y, light.z], axis=1), e.body_positions[t, 9], atol=1e-6)


def test_the_page_is_self_contained(page):
    text = page.read_text(encoding="utf-8")
    # no network: no script or stylesheet from anywhere
    assert not re.search(r"<script[^>]+src=", text) and not re.search(r"<link[^>]+href=", text)
    assert "cdn.plot.ly" not in text.split("</script>")[-1]  # the bundle's own strings aside
    assert text.count("Plotly.newPlot") >= 1 and "devcompShow" in text
    summary = json.loads((page.parent / "replay.json").read_text())
    assert "walk-front.html" in summary["files"]


def test_a_bad_environment_is_one_error_line(run_dir, capsys):
    assert (
        replay_cli.main([str(run_dir), "--html", "--no-animation", "--animate", "3", "--out", str(run_dir / "bad")])
        == 2
    )
    assert "environment 3" in capsys.readouterr().err


# ---------------------------------------------------------------- in a real browser

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="no Chromium: apt-get install chromium")


def chromium(tmp_path, url, *mode, budget=15000):
    """Headless Chromium on SwiftShader's WebGL, as in /work/shared/notes; returns its stderr (the
    page's console, through --enable-logging=stderr)."""
    profile = tmp_path / "profile"
    done = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--use-gl=swiftshader",
            "--enable-unsafe-swiftshader",
            "--disable-gpu-sandbox",
            "--no-first-run",
            "--disable-extensions",
            "--hide-scrollbars",
            f"--user-data-dir={profile}",
            f"--window-size={WIDTH},{HEIGHT}",
            f"--virtual-time-budget={budget}",
            "--enable-logging=stderr",
            "--v=0",
            *mode,
            url,
        ],
        capture_output=True,
        text=True,
        timeout=180,
        env={**os.environ, "HOME": str(tmp_path)},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout, done.stderr


def console_errors(stderr):
    """The page's console errors and uncaught exceptions in Chromium's log."""
    return [
        line
        for line in stderr.splitlines()
        if "CONSOLE" in line and ("Uncaught" in line or ":ERROR:" in line or "Error" in line)
    ]


def robot_pixels(png):
    """(mask of the torso's red, mask of any robot colour) in the 3-D scene's part of the page."""
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    scene = rgb[:, : int(WIDTH * 0.6)]
    r, g, b = scene[..., 0], scene[..., 1], scene[..., 2]
    red = (r > 120) & (r - g > 60) & (r - b > 60)  # the torso, #d62728, shaded
    saturated = scene.max(axis=-1) - scene.min(axis=-1) > 60  # torso, legs and light box; not the grey ground
    return red, saturated, scene


@needs_chromium
def test_the_page_in_chromium_shows_the_robot_moving(page, tmp_path):
    url = page.resolve().as_uri()
    shots = {}
    for t in (0, 40):
        png = tmp_path / f"t{t}.png"
        _, log = chromium(tmp_path, f"{url}#t={t}", f"--screenshot={png}")
        assert not console_errors(log), console_errors(log)
        shots[t] = robot_pixels(png)
    for t, (red, saturated, scene) in shots.items():
        assert red.sum() > 100, f"t={t}: no torso in the scene (red pixels {red.sum()}); blank canvas?"
        assert saturated.sum() > 500, f"t={t}: too few robot pixels ({saturated.sum()})"
        assert scene.std() > 10, f"t={t}: a flat image"
    # the robot moved: its pixels differ between the two times
    (red0, sat0, scene0), (red1, sat1, scene1) = shots[0], shots[40]
    changed = np.abs(scene0 - scene1).max(axis=-1) > 40
    assert changed[sat0 | sat1].mean() > 0.05, "the robot looks the same at steps 0 and 40"
    assert (red0 != red1).sum() > 20


@needs_chromium
def test_the_page_reports_no_javascript_errors_and_reaches_the_frame(page, tmp_path):
    dom, log = chromium(tmp_path, f"{page.resolve().as_uri()}#t=23", "--dump-dom")
    body = re.search(r"<body[^>]*>", dom).group(0)
    assert 'data-state="ready"' in body and 'data-step="25"' in body, body  # the frame nearest step 23
    assert re.search(r'<pre id="errors"[^>]*></pre>', dom), "the page caught errors: " + dom[-2000:]
    assert 'class="no-webgl"' not in dom, "plotly found no WebGL"
    assert not console_errors(log), console_errors(log)


@needs_chromium
def test_the_error_checks_catch_a_broken_page(page, tmp_path):
    """The two checks above do see a JavaScript error: a copy of the page with one thrown late."""
    broken = tmp_path / "broken.html"
    text = page.read_text(encoding="utf-8")
    broken.write_text(
        text.replace(
            '<pre id="errors"', '<script>setTimeout(function () { notAFunction(); }, 10);</script><pre id="errors"'
        ),
        encoding="utf-8",
    )
    dom, log = chromium(tmp_path, broken.resolve().as_uri(), "--dump-dom", budget=5000)
    assert re.search(r'<pre id="errors"[^>]*>[^<]*notAFunction is not defined', dom)
    assert any("notAFunction" in line for line in console_errors(log)), log[-2000:]


def _framed(view, points, half_angle: float) -> bool:
    """Whether every world point lies within `half_angle` degrees of the page camera's axis."""
    mid, scale = (view.lo + view.hi) / 2, float((view.hi - view.lo).max())
    eye, centre = view.eye * scale + mid, view.centre * scale + mid  # plotly's normalised box to metres
    axis = (centre - eye) / np.linalg.norm(centre - eye)
    rays = np.asarray(points) - eye
    cosines = rays @ axis / np.linalg.norm(rays, axis=1)
    return bool(np.all(cosines >= np.cos(np.radians(half_angle))))


class _Walk:
    """A recording's torso path and bodies, for `web._view`: a straight walk of `metres`."""

    def __init__(self, metres: float, steps: int = 1000):
        self.position = np.zeros((steps, 3))
        self.position[:, 0] = np.linspace(0, metres, steps)
        self.position[:, 2] = 0.1
        self.body_positions = np.repeat(self.position[:, None, :], 10, axis=1)
        self.body_positions[:, 9] = [0.0, 5.0, 0.2]  # the light box


@pytest.mark.parametrize("metres", [0.0, 0.5, 3.0, 12.0])
def test_the_page_frames_the_robot_and_its_whole_path_at_load(metres):
    walk = _Walk(metres)
    view = web._view(walk)
    start = walk.position[0]
    reach = [start + web.ROBOT_REACH * np.array(c) for c in web._CORNERS]  # the robot at step 0
    # plotly's camera shows about 22 degrees either side; the page keeps everything within 20
    assert _framed(view, reach + list(walk.position), 20.0), metres


def test_the_replay_page_frames_the_recorded_run(run_dir):
    champion = replay.run_champion(run_dir)
    r = replay.replay_champion(champion, [0])[0].evaluation.recording()
    view = web._view(r)
    legs = r.body_positions[0, :9]  # torso and the eight leg segments at step 0
    assert _framed(view, list(legs) + list(r.position), 20.0)
