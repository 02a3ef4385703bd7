"""devcomp.viz: recorded body poses are physically consistent; plots and animations have content."""

import numpy as np
import pytest
from PIL import Image, ImageSequence

import devcomp
from devcomp import SimConfig, evaluate, viz

SHORT = SimConfig(steps=60)
MOVING = SimConfig(steps=300)

# The hinges of the shared spec, section 3: (body 1, body 2, anchor at t = 0).
JOINTS = [
    (0, 3, (0, 0.05, 0.12)),
    (3, 7, (0, 0.15, 0.12)),
    (0, 4, (0, -0.05, 0.12)),
    (4, 8, (0, -0.15, 0.12)),
    (0, 1, (0.05, 0, 0.12)),
    (1, 5, (0.15, 0, 0.12)),
    (0, 2, (-0.05, 0, 0.12)),
    (2, 6, (-0.15, 0, 0.12)),
]


def genome(seed=0):
    return np.clip(np.random.default_rng(seed).normal(size=(5, 8)), -1, 1)


@pytest.fixture(scope="module")
def walk():
    """A genome that moves its legs a lot within 300 steps."""
    result = evaluate(genome(0), env=0, config=MOVING, record=True)
    assert result.fault is None
    assert np.ptp(result.joint_angles, axis=0).max() > 0.5  # radians: the joints really swing
    return result


def anchors_in_body_frames(evaluation, rotation=viz.rotation_matrices):
    """Per joint and step, the anchor carried along by each of the two bodies: (T, 8, 2, 3)."""
    R = rotation(evaluation.body_quaternions)
    c = evaluation.body_positions
    out = []
    for a, b, anchor in JOINTS:
        ends = []
        for body in (a, b):
            local = R[0, body].T @ (np.asarray(anchor) - c[0, body])  # fixed in the body
            ends.append(c[:, body] + np.einsum("tij,j->ti", R[:, body], local))
        out.append(np.stack(ends, axis=1))
    return np.stack(out, axis=1)


# ---------------------------------------------------------------- poses


def test_torso_pose_is_the_recorded_position_and_quaternions_are_unit(walk):
    np.testing.assert_array_equal(walk.body_positions[:, 0], walk.position)
    np.testing.assert_allclose(np.linalg.norm(walk.body_quaternions, axis=2), 1.0, atol=1e-9)
    R = viz.rotation_matrices(walk.body_quaternions)
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-9)


def test_each_hinge_anchor_sits_at_a_capsule_end(walk):
    # in the capsule's own frame the anchor is half a length along its z axis: the pose, read
    # from quaternion and centre, puts the capsule where the spec's geometry says
    R0, c0 = viz.rotation_matrices(walk.body_quaternions[0]), walk.body_positions[0]
    for a, b, anchor in JOINTS:
        for body in (a, b):
            if body == 0:
                continue
            local = R0[body].T @ (np.asarray(anchor) - c0[body])
            np.testing.assert_allclose(np.abs(local), [0, 0, devcomp.sim.CAPSULE_LENGTH / 2], atol=1e-12)


def test_hinged_bodies_keep_their_anchors_together_while_walking(walk):
    ends = anchors_in_body_frames(walk)
    gap = np.linalg.norm(ends[:, :, 0] - ends[:, :, 1], axis=-1)
    assert gap.max() < 2e-3  # ODE's joint error (ERP 0.2), far below the 10 cm capsules
    # and the capsules' cap centres stay one length apart
    caps = viz.capsule_ends(walk)
    np.testing.assert_allclose(
        np.linalg.norm(caps[:, :, 1] - caps[:, :, 0], axis=-1), devcomp.sim.CAPSULE_LENGTH, atol=1e-12
    )


def test_rotation_matrices_turn_body_axes_as_odes_quaternions_say():
    # (w, x, y, z), scalar first: a quarter turn about z takes x to y and y to -x (not the
    # transpose, which a conjugated quaternion or a (x, y, z, w) reading would give)
    h = np.sqrt(0.5)
    about_z, about_x = viz.rotation_matrices([[h, 0, 0, h], [h, h, 0, 0]])
    np.testing.assert_allclose(about_z @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(about_z @ [0, 1, 0], [-1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(about_x @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    # half a turn about the diagonal (1, 1, 0)/sqrt(2) swaps x and y and flips z
    np.testing.assert_allclose(viz.rotation_matrices([0, h, h, 0]), [[0, 1, 0], [1, 0, 0], [0, 0, -1]], atol=1e-15)
    np.testing.assert_array_equal(viz.rotation_matrices([1.0, 0, 0, 0]), np.eye(3))


def hand_written_rotation_matrices(quaternions):
    """The unit quaternion (w, x, y, z) to its rotation matrix, written out by hand."""
    w, x, y, z = np.moveaxis(np.asarray(quaternions, dtype=float), -1, 0)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(row, -1) for row in rows], -2)


def test_scipys_rotation_matrices_equal_the_hand_written_ones_on_a_recording(walk):
    quaternions = walk.recording().body_quaternions  # (300, 10, 4)
    matrices = viz.rotation_matrices(quaternions)
    assert matrices.shape == (*quaternions.shape[:-1], 3, 3)
    np.testing.assert_allclose(matrices, hand_written_rotation_matrices(quaternions), rtol=0, atol=1e-12)
    assert viz.rotation_matrices(quaternions[0, 0]).shape == (3, 3)


@pytest.mark.parametrize("env", range(len(devcomp.ENVIRONMENTS)))
def test_environment_is_read_from_the_light_box(env):
    result = evaluate(genome(1), env=env, config=SimConfig(steps=2), record=True)
    assert viz.environment_of(result) == devcomp.ENVIRONMENTS[env]


# ---------------------------------------------------------------- pixels


def pixels(path):
    with Image.open(path) as image:
        return np.asarray(image.convert("RGB")).astype(int)


def gif_frames(path):
    with Image.open(path) as image:
        return [np.asarray(f.convert("RGB")).astype(int) for f in ImageSequence.Iterator(image)]


def share_not_background(image):
    packed = image[..., 0] * 65536 + image[..., 1] * 256 + image[..., 2]  # one int per colour
    background = np.bincount(packed.ravel()).argmax()
    return float(np.mean(packed != background))


def near(image, colour, tolerance=40):
    from matplotlib.colors import to_rgb

    target = np.array(to_rgb(colour)) * 255
    return int(np.sum(np.abs(image - target).max(axis=-1) < tolerance))


def test_trajectory_plot_draws_each_environment_with_its_fitness(tmp_path):
    runs = viz.record(genome(2), env=[0, 1], config=MOVING)
    fig = viz.trajectory_plot(runs)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    for run, name in zip(runs, ("front", "back")):
        assert f"{name}: fitness {run.fitness:.6f}" in legend
    zoom = fig.axes[1]
    for k, run in enumerate(runs):
        np.testing.assert_array_equal(zoom.get_lines()[3 * k].get_xydata(), run.position[:, :2])
    fig.savefig(tmp_path / "paths.png")
    image = pixels(tmp_path / "paths.png")
    assert share_not_background(image) > 0.02
    assert near(image, viz.LIGHT_COLOUR) > 100  # the two light boxes
    # inside the zoomed panel each path is a long line, far more than its two markers
    box = zoom.get_window_extent()
    inside = image[image.shape[0] - int(box.y1) : image.shape[0] - int(box.y0), int(box.x0) : int(box.x1)]
    assert near(inside, viz.ENV_COLOURS[0]) > 400 and near(inside, viz.ENV_COLOURS[1]) > 400


def test_trajectory_plot_accepts_a_genome_or_labelled_evaluations():
    fig = viz.trajectory_plot(genome(3), env=[0, 1, 2], config=SHORT)
    assert len(fig.axes[1].get_lines()) == 3 * 3  # per env: path, start, end
    e = evaluate(genome(3), env=0, config=SHORT, record=True)
    fig = viz.trajectory_plot({"mine": e})
    assert any(t.get_text().startswith("mine: fitness") for t in fig.legends[0].get_texts())
    with pytest.raises(ValueError, match="record=True"):
        viz.trajectory_plot(evaluate(genome(3), env=0, config=SHORT))
    with pytest.raises(ValueError, match="2 labels for 1"):
        viz.trajectory_plot(e, labels=["a", "b"])


def test_touch_runs_become_gait_bars():
    assert viz.walks._touch_runs(np.array([1, 1, 0, 1, 0, 0, 1.0])) == [(0, 2), (3, 1), (6, 1)]
    assert viz.walks._touch_runs(np.array([-1, -1.0])) == []  # signed touch: -1 is not touching


def test_timeseries_plot_has_light_gait_joints_and_motors(tmp_path):
    e = evaluate(genome(4), env=1, config=SHORT, record=True)
    fig = viz.timeseries_plot(e)
    light, gait, angles, motors = fig.axes
    np.testing.assert_array_equal(light.get_lines()[0].get_ydata(), e.light)
    assert len(gait.collections) == 4
    assert len(angles.get_lines()) == 8 and len(motors.get_lines()) == 8
    np.testing.assert_allclose(motors.get_lines()[5].get_ydata(), e.motors[:, 5])
    fig.savefig(tmp_path / "series.png")
    assert share_not_background(pixels(tmp_path / "series.png")) > 0.03


# ---------------------------------------------------------------- animation


def test_animation_has_one_frame_per_shown_step_and_draws_the_robot(tmp_path):
    e = evaluate(genome(0), env=0, config=SHORT, record=True)
    path = viz.animate(e, tmp_path / "walk.gif", every=20)
    frames = gif_frames(path)
    assert len(frames) == len(viz.animation_frames(60, 20)) == 3
    for frame in frames:
        assert share_not_background(frame) > 0.1  # ground and robot, not a blank canvas
        red = (frame[..., 0] > 80) & (frame[..., 0] > 2.5 * frame[..., 1]) & (frame[..., 0] > 2.5 * frame[..., 2])
        assert red.sum() > 100  # the torso
        assert near(frame, viz.LEG_COLOURS[0], 60) > 50  # a leg
    # the step counter at least changes between frames
    assert not np.array_equal(frames[0], frames[1])


def test_pose_plot_of_a_genome():
    fig = viz.pose_plot(genome(0), step=10, env=2, config=SHORT)
    assert "step   10/60" in fig.texts[1].get_text()


def test_animation_output_formats(tmp_path, monkeypatch):
    e = evaluate(genome(0), env=0, config=SimConfig(steps=3), record=True)
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        viz.animate(e, tmp_path / "walk.avi")
    monkeypatch.setattr(viz.scene, "can_write_mp4", lambda: False)  # animate asks its own module
    with pytest.raises(RuntimeError, match="no ffmpeg"):
        viz.animate(e, tmp_path / "walk.mp4")
    with pytest.raises(ValueError, match="every"):
        viz.animate(e, tmp_path / "walk.gif", every=0)


@pytest.mark.skipif(not viz.can_write_mp4(), reason="no ffmpeg executable")
def test_mp4_is_written_where_ffmpeg_exists(tmp_path):
    e = evaluate(genome(0), env=0, config=SHORT, record=True)
    path = viz.animate(e, tmp_path / "walk.mp4", every=20)
    assert path.stat().st_size > 1000
