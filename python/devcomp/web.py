"""A replay in the browser: one self-contained HTML page with the robot in 3-D, built on plotly.

One idea: a recorded walk as that page. The meshes, the figure (built by one small function
per part: the view, the scene, the sensor panels, the cursors, the playback controls) and
the HTML around it; the robot's look comes from devcomp.viz.

    page = web.write_html(devcomp.evaluate(w, env=0, record=True), "walk.html")
    python -m devcomp.replay runs/dc-E3-seed0 --html       # walk-ENV.html beside the other pictures

The page works offline (plotly.js is inlined: no CDN, no server). Left, a 3-D scene: the torso
box, the eight capsules and the light box at their recorded poses, a checkerboard ground of
10 cm tiles and the torso's path; drag to orbit the camera, scroll to zoom. Right, the light
sensor and the four feet (a bar while a foot touches), with a cursor at the shown step.
Play/pause and a slider move through the run, one frame every `every` steps. The URL hash
picks the step: `walk.html#t=500` opens on the frame nearest step 500 (the browser test
drives time this way). See docs/viz.md.
"""

from __future__ import annotations

import html
import json
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import runio
from .sim import CAPSULE_LENGTH, CAPSULE_RADIUS, TORSO_SIZE, Evaluation, Recording
from .viz import (
    LEG_COLOURS,
    LEGS,
    LIGHT_COLOUR,
    TORSO_COLOUR,
    TOUCH_NAMES,
    animation_frames,
    environment_of,
    rotation_matrices,
)

__all__ = ["figure", "to_html", "write_html", "write_replay_page", "frame_steps", "box_mesh", "capsule_mesh"]

GROUND_TILE = 0.1
_DEFAULT_LIGHT_SIZE = (0.2, 0.2, 0.2)


# ---------------------------------------------------------------- meshes, in each body's frame


def box_mesh(size) -> tuple:
    """(vertices (8, 3), triangles (12, 3)) of a box centred at the origin."""
    half = np.asarray(size, dtype=float) / 2
    vertices = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    # two triangles per face; corner index = 4 * (x > 0) + 2 * (y > 0) + (z > 0)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return vertices, np.array(triangles)


def capsule_mesh(segments: int = 10, rings: int = 3) -> tuple:
    """(vertices, triangles) of a capsule along body z: radius CAPSULE_RADIUS, cap centres at -/+ L/2."""
    r, half = CAPSULE_RADIUS, CAPSULE_LENGTH / 2
    around = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    # latitude rings from the top cap's pole down to the bottom cap's, poles excluded
    polar = np.concatenate([np.linspace(0, np.pi / 2, rings + 1)[1:], np.linspace(np.pi / 2, np.pi, rings + 1)[:-1]])
    shift = np.where(np.arange(len(polar)) < rings, half, -half)
    ring_vertices = np.stack(
        [
            (r * np.sin(polar)[:, None] * np.cos(around)[None]).ravel(),
            (r * np.sin(polar)[:, None] * np.sin(around)[None]).ravel(),
            np.repeat(r * np.cos(polar) + shift, segments),
        ],
        -1,
    )
    top, bottom = [0.0, 0.0, half + r], [0.0, 0.0, -half - r]
    vertices = np.vstack([[top], ring_vertices, [bottom]])
    n_rings, last = len(polar), 1 + len(polar) * segments

    def at(ring, j):
        return 1 + ring * segments + j % segments

    triangles = [(0, at(0, j), at(0, j + 1)) for j in range(segments)]
    for i in range(n_rings - 1):
        for j in range(segments):
            triangles += [(at(i, j), at(i + 1, j), at(i + 1, j + 1)), (at(i, j), at(i + 1, j + 1), at(i, j + 1))]
    triangles += [(last, at(n_rings - 1, j + 1), at(n_rings - 1, j)) for j in range(segments)]
    return vertices, np.array(triangles)


def frame_steps(steps: int, every: int) -> list:
    """The recorded steps the page has frames for: every `every`-th, and always the last one."""
    frames = list(animation_frames(steps, every))
    if frames and frames[-1] != steps - 1:
        frames.append(steps - 1)
    return frames


# ---------------------------------------------------------------- the figure


def _bodies(evaluation: Evaluation):
    """Per body 0..9 (torso, capsules 1-8, light box): (local vertices, triangles, colour, name)."""
    env = environment_of(evaluation)
    light_size = env.light_size if env is not None else _DEFAULT_LIGHT_SIZE
    capsule = capsule_mesh()
    leg_colour = {body: LEG_COLOURS[k] for k, (_, upper, lower) in enumerate(LEGS) for body in (upper, lower)}
    leg_name = {
        body: f"leg {name} {'upper' if body == upper else 'lower'}"
        for name, upper, lower in LEGS
        for body in (upper, lower)
    }
    return (
        [(*box_mesh(TORSO_SIZE), TORSO_COLOUR, "torso")]
        + [(*capsule, leg_colour[b], leg_name[b]) for b in range(1, 9)]
        + [(*box_mesh(light_size), LIGHT_COLOUR, "light")]
    )


def _posed(record: Recording, bodies, t: int) -> list:
    """World vertices of every body at step t, float32 (plotly ships them base64-encoded)."""
    rotation = rotation_matrices(record.body_quaternions[t])
    return [
        (record.body_positions[t, b] + local @ rotation[b].T).astype(np.float32)
        for b, (local, _, _, _) in enumerate(bodies)
    ]


def _ground(x_range, y_range):
    """A checkerboard of GROUND_TILE tiles over the shown area, one mesh with a colour per triangle."""
    ix = np.arange(np.floor(x_range[0] / GROUND_TILE), np.ceil(x_range[1] / GROUND_TILE) + 1)
    iy = np.arange(np.floor(y_range[0] / GROUND_TILE), np.ceil(y_range[1] / GROUND_TILE) + 1)
    gx, gy = np.meshgrid(ix, iy, indexing="ij")
    nx, ny = len(ix), len(iy)
    vertex = np.arange(nx * ny).reshape(nx, ny)
    a, b = vertex[:-1, :-1].ravel(), vertex[1:, :-1].ravel()
    c, d = vertex[1:, 1:].ravel(), vertex[:-1, 1:].ravel()
    dark = ((gx[:-1, :-1] + gy[:-1, :-1]).astype(int) % 2 == 0).ravel()
    colours = np.repeat(np.where(dark, "#b8b8b3", "#dcdcd6"), 2)
    i = np.column_stack([a, a]).ravel()
    j = np.column_stack([b, c]).ravel()
    k = np.column_stack([c, d]).ravel()
    return dict(
        x=(gx * GROUND_TILE).ravel(),
        y=(gy * GROUND_TILE).ravel(),
        z=np.zeros(nx * ny),
        i=i,
        j=j,
        k=k,
        facecolor=colours,
    )


class _View(NamedTuple):
    """The scene's box (lo, hi per axis) and plotly's camera in its normalised coordinates."""

    lo: np.ndarray
    hi: np.ndarray
    aspect: np.ndarray
    centre: np.ndarray
    eye: np.ndarray


#: the camera's half-angle (degrees) the page frames the robot and its path within: plotly's
#: perspective camera shows about 22 degrees either side of its axis on the scene's height
FRAMED_HALF_ANGLE = 16.0
#: metres around the torso a view holds (the robot's legs, about 0.3 m each way)
ROBOT_REACH = 0.35


def _view(r: Recording) -> _View:
    """A box holding the whole path and the light box at true scale, and a camera behind the robot
    that frames, at load, the robot at step 0 and its whole path (within FRAMED_HALF_ANGLE)."""
    path, light = r.position, r.body_positions[:, 9]
    lo = np.minimum(path.min(axis=0), light.min(axis=0)) - 0.3
    hi = np.maximum(path.max(axis=0), light.max(axis=0)) + 0.3
    lo[2], hi[2] = 0.0, max(0.35, float(light[:, 2].max()) + 0.2)
    extent = hi - lo
    scale = float(extent.max())
    # plotly's camera lives in the scene's normalised box: (x - mid) * aspect / extent per axis
    aspect = extent / scale
    mid = (lo + hi) / 2
    focus = (path.min(axis=0) + path.max(axis=0)) / 2
    focus[2] = 0.05
    towards = light[0] - focus
    towards[2] = 0
    towards /= max(float(np.linalg.norm(towards)), 1e-12)
    side = np.array([-towards[1], towards[0], 0.0])
    # look at the middle of the path from behind it (away from the light), to one side and above,
    # as far back as it takes for the path and the robot at either end of it to stand in the view
    direction = -0.95 * towards + 0.4 * side + np.array([0, 0, 0.35])
    direction /= float(np.linalg.norm(direction))
    distance = 1.1  # metres: a robot that does not move fills the view
    points = _framed_points(path)
    while not _all_framed(points, focus, focus + distance * direction) and distance < 100:
        distance *= 1.1
    centre = (focus - mid) / scale
    eye = centre + distance * direction / scale
    return _View(lo, hi, aspect, centre, eye)


#: the corners of a box around the torso, as directions (x, y, z)
_CORNERS = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-0.5, 1)]


def _framed_points(path: np.ndarray) -> list:
    """The points a view must hold: the robot's reach around the torso at the start and the end
    of its path, and the path itself (thinned)."""
    points = [p + ROBOT_REACH * np.array(d) for p in (path[0], path[-1]) for d in _CORNERS]
    return points + list(path[:: max(1, len(path) // 50)])


def _all_framed(points, centre: np.ndarray, eye: np.ndarray) -> bool:
    """Whether every point is within FRAMED_HALF_ANGLE of the line from `eye` to `centre`."""
    axis = (centre - eye) / float(np.linalg.norm(centre - eye))
    limit = np.cos(np.radians(FRAMED_HALF_ANGLE))
    for p in points:
        ray = p - eye
        if float(ray @ axis) < limit * float(np.linalg.norm(ray)):
            return False
    return True


def _add_scene(fig, r: Recording, bodies, view: _View, first: int) -> list:
    """The 3-D panel: ground, torso path and every body posed at step `first`; the bodies' trace indices."""
    import plotly.graph_objects as go

    fig.add_trace(
        go.Mesh3d(
            **_ground((view.lo[0], view.hi[0]), (view.lo[1], view.hi[1])),
            flatshading=True,
            hoverinfo="skip",
            lighting=dict(ambient=0.9, diffuse=0.1, specular=0.0),
            name="ground",
            showlegend=False,
        ),
        row=1,
        col=1,
    )
    fig.add_trace(
        go.Scatter3d(
            x=r.position[:, 0],
            y=r.position[:, 1],
            z=np.full(len(r.light), 0.002),
            mode="lines",
            line=dict(color="#555555", width=3),
            name="torso path",
            hoverinfo="skip",
            showlegend=False,
        ),
        row=1,
        col=1,
    )
    moved = []
    for (_, triangles, colour, name), vertices in zip(bodies, _posed(r, bodies, first)):
        moved.append(len(fig.data))
        fig.add_trace(
            go.Mesh3d(
                x=vertices[:, 0],
                y=vertices[:, 1],
                z=vertices[:, 2],
                i=triangles[:, 0],
                j=triangles[:, 1],
                k=triangles[:, 2],
                color=colour,
                flatshading=True,
                lighting=dict(ambient=0.45, diffuse=0.75, specular=0.15, roughness=0.6),
                lightposition=dict(x=1000, y=-2000, z=4000),
                name=name,
                hoverinfo="name",
                showlegend=False,
            ),
            row=1,
            col=1,
        )
    return moved


def _add_sensors(fig, r: Recording) -> None:
    """The right-hand panels: the light sensor's trace, and a bar per foot while it touches."""
    import plotly.graph_objects as go

    x = np.arange(len(r.light))
    fig.add_trace(
        go.Scatter(x=x, y=r.light, mode="lines", line=dict(color="black", width=1), name="light", showlegend=False),
        row=1,
        col=2,
    )
    for k, name in enumerate(TOUCH_NAMES):
        touching = np.where(r.touch[:, k] > 0, k, np.nan)
        fig.add_trace(
            go.Scatter(
                x=x,
                y=touching,
                mode="lines",
                line=dict(color=LEG_COLOURS[k], width=9),
                name=name,
                showlegend=False,
                connectgaps=False,
            ),
            row=2,
            col=2,
        )


def _light_range(r: Recording) -> tuple[list, float]:
    """The light panel's y range, with room above for the cursor's caption, and its padding."""
    light_range = [float(np.min(r.light)), float(np.max(r.light))]
    pad = 0.05 * max(light_range[1] - light_range[0], 1e-6)
    return [light_range[0] - pad, light_range[1] + 3 * pad], pad


def _cursors(r: Recording, t: int, light_range: list, pad: float) -> list:
    """The two cursors at step t: a line with a caption on the light panel, a line on the feet panel."""
    import plotly.graph_objects as go

    caption = f"step {t}: light {r.light[t]:.4f}"
    # the caption on the cursor's side away from the panel's nearer edge
    where = "top right" if t < len(r.light) / 2 else "top left"
    return [
        go.Scatter(
            x=[t, t],
            y=light_range[:1] + [light_range[1] - pad],
            mode="lines+text",
            text=["", caption],
            textposition=where,
            textfont=dict(size=11),
            line=dict(color="#d62728", width=1.5),
            hoverinfo="skip",
            showlegend=False,
        ),
        go.Scatter(
            x=[t, t],
            y=[-0.6, len(TOUCH_NAMES) - 0.4],
            mode="lines",
            line=dict(color="#d62728", width=1.5),
            hoverinfo="skip",
            showlegend=False,
        ),
    ]


def _playback(frames: list) -> dict:
    """The play/pause buttons and the step slider, as layout entries."""
    animate = dict(mode="immediate", frame=dict(duration=0, redraw=True), transition=dict(duration=0))
    play = dict(frame=dict(duration=100, redraw=True), fromcurrent=True, transition=dict(duration=0), mode="immediate")
    return dict(
        updatemenus=[
            dict(
                type="buttons",
                direction="left",
                x=0.0,
                y=0.0,
                xanchor="left",
                yanchor="top",
                pad=dict(t=10, r=10),
                showactive=False,
                buttons=[
                    dict(label="play", method="animate", args=[None, play]),
                    dict(label="pause", method="animate", args=[[None], animate]),
                ],
            )
        ],
        sliders=[
            dict(
                active=0,
                x=0.12,
                y=0.0,
                len=0.5,
                xanchor="left",
                yanchor="top",
                pad=dict(t=10),
                currentvalue=dict(prefix="step ", font=dict(size=12)),
                steps=[dict(label=str(t), method="animate", args=[[str(t)], animate]) for t in frames],
            )
        ],
    )


def _scene_layout(view: _View) -> dict:
    """The 3-D scene's axes at true scale and its camera."""
    lo, hi, aspect = view.lo, view.hi, view.aspect
    return dict(
        xaxis=dict(range=[lo[0], hi[0]], title="x (m)"),
        yaxis=dict(range=[lo[1], hi[1]], title="y (m)"),
        zaxis=dict(range=[lo[2], hi[2]], title="", showticklabels=False),
        aspectmode="manual",
        aspectratio=dict(x=aspect[0], y=aspect[1], z=aspect[2]),
        dragmode="orbit",
        camera=dict(
            center=dict(zip("xyz", view.centre.tolist())),
            eye=dict(zip("xyz", view.eye.tolist())),
            up=dict(x=0, y=0, z=1),
        ),
    )


def _sensor_axes(fig, steps: int, light_range: list) -> None:
    """The right-hand panels' axes: the run's steps across, the light's range, the feet by name."""
    fig.update_xaxes(range=[0, steps - 1], row=1, col=2)
    fig.update_xaxes(range=[0, steps - 1], title_text="step", row=2, col=2)
    fig.update_yaxes(range=light_range, row=1, col=2)
    fig.update_yaxes(
        range=[len(TOUCH_NAMES) - 0.5, -0.5],
        tickvals=list(range(len(TOUCH_NAMES))),
        ticktext=list(TOUCH_NAMES),
        row=2,
        col=2,
    )


def figure(evaluation: Evaluation, every: int = 10, title: str = "", height: int = 640):
    """A plotly Figure of one recorded evaluation, with animation frames every `every` steps."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    r = evaluation.recording()
    steps = len(r.light)
    frames = frame_steps(steps, every)
    if not frames:
        raise ValueError("nothing to show: the evaluation recorded no steps")
    bodies = _bodies(evaluation)
    view = _view(r)
    light_range, pad = _light_range(r)

    fig = make_subplots(
        rows=2,
        cols=2,
        column_widths=[0.62, 0.38],
        row_heights=[0.5, 0.5],
        specs=[[{"type": "scene", "rowspan": 2}, {"type": "xy"}], [None, {"type": "xy"}]],
        horizontal_spacing=0.06,
        vertical_spacing=0.12,
        subplot_titles=("", "light sensor 1/d²", "feet touching"),
    )
    # the traces each frame replaces: the bodies, then the two cursors
    animated = _add_scene(fig, r, bodies, view, frames[0])
    _add_sensors(fig, r)
    for cursor, panel in zip(_cursors(r, frames[0], light_range, pad), (1, 2)):
        animated.append(len(fig.data))
        fig.add_trace(cursor, row=panel, col=2)

    fig.frames = [
        go.Frame(
            name=str(t),
            traces=animated,
            data=[go.Mesh3d(x=v[:, 0], y=v[:, 1], z=v[:, 2]) for v in _posed(r, bodies, t)]
            + _cursors(r, t, light_range, pad),
        )
        for t in frames
    ]
    fig.update_layout(
        title=dict(text=html.escape(title) or "replay", x=0.01, font=dict(size=14)),
        height=height,
        margin=dict(l=10, r=20, t=50, b=10),
        paper_bgcolor="white",
        uirevision="replay",
        scene=_scene_layout(view),
        **_playback(frames),
    )
    _sensor_axes(fig, steps, light_range)
    return fig


# ---------------------------------------------------------------- the page

# Runs before plotly.js: any error on the page lands in #errors and the title, where a
# headless browser's --dump-dom sees it.
_ERRORS = """<script>
window.devcompErrors = [];
function devcompError(text) {
  window.devcompErrors.push(String(text));
  document.title = "ERROR: " + text;
  var pre = document.getElementById("errors");
  if (pre) { pre.textContent = window.devcompErrors.join("\\n"); }
}
window.addEventListener("error", function (e) { devcompError(e.message + " at " + e.filename + ":" + e.lineno); });
window.addEventListener("unhandledrejection", function (e) { devcompError("unhandled rejection: " + e.reason); });
(function (original) {
  console.error = function () {
    devcompError("console.error: " + Array.prototype.join.call(arguments, " "));
    return original.apply(console, arguments);
  };
})(console.error);
</script>"""

# Runs after the plot exists. #t=STEP in the URL shows the frame nearest that step; the body
# then carries data-state="ready" and data-step (what a test reads back).
_AFTER = """
var gd = document.getElementById("{plot_id}");
var steps = %s;
function devcompShow() {
  var m = /(?:^#|&)t=(\\d+)/.exec(window.location.hash);
  var done = function (step) {
    document.body.setAttribute("data-step", String(step));
    document.body.setAttribute("data-state", "ready");
  };
  if (!m) { done(steps[0]); return; }
  var want = Number(m[1]), best = steps[0];
  steps.forEach(function (s) { if (Math.abs(s - want) < Math.abs(best - want)) { best = s; } });
  Plotly.animate(gd, [String(best)], {mode: "immediate", frame: {duration: 0, redraw: true},
                                      transition: {duration: 0}})
    .then(function () { done(best); }, function (e) { devcompError("animate: " + e); });
}
window.addEventListener("hashchange", devcompShow);
devcompShow();
"""


def to_html(evaluation: Evaluation, every: int = 10, title: str = "") -> str:
    """The whole page as a string: plotly.js inlined, so it needs no network and no server."""
    fig = figure(evaluation, every=every, title=title)
    steps = frame_steps(len(evaluation.recording().light), every)
    body = fig.to_html(
        full_html=False,
        include_plotlyjs=True,
        auto_play=False,
        post_script=_AFTER % json.dumps(steps),
        config=dict(displaylogo=False, scrollZoom=True, responsive=True),
    )
    return (
        '<!DOCTYPE html>\n<html>\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title or 'devcomp replay')}</title>\n{_ERRORS}\n</head>\n"
        '<body data-state="loading" style="margin:0;font-family:sans-serif">\n'
        f'{body}\n<pre id="errors" style="color:#b00"></pre>\n</body>\n</html>\n'
    )


def write_html(evaluation: Evaluation, path, every: int = 10, title: str = "") -> Path:
    """Write the page (see the module docstring) to `path` and return it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    runio.atomic_write(path, to_html(evaluation, every=every, title=title).encode("utf-8"))
    return path


def write_replay_page(replayed: Sequence, out, env: int | None = None, every: int = 10, title: str = "") -> Path:
    """replay's --html: walk-ENV.html of the static simulation in `env` (default: the first replayed)."""
    env = replayed[0].env if env is None else env
    shown = [r for r in replayed if r.env == env and not r.developmental]
    if not shown:
        raise ValueError(f"environment {env} was not replayed; pick one of {sorted({r.env for r in replayed})}")
    r = shown[0]
    label = (
        f"{title}: {r.env_name}, {r.label}, fitness {r.evaluation.fitness:.6f}"
        if title
        else f"{r.env_name}, {r.label}: fitness {r.evaluation.fitness:.6f}"
    )
    return write_html(r.evaluation, Path(out) / f"walk-{r.env_name}.html", every=every, title=label)
