"""The report's figures keep their text off the data: the fitness and compression legends below
the panels, champions.png narrow enough to read, the arrows of a best run's paths named in the
legend rather than on the panel."""

import numpy as np
import pytest

from devcomp import analysis, replay, viz
from devcomp.report.figures import CHAMPIONS_WIDTH, Figures, pyplot


class _Kept(Figures):
    """Figures that keep each figure instead of writing it."""

    def save(self, fig, name):
        self.kept = getattr(self, "kept", {})
        self.kept[name] = fig


@pytest.fixture(scope="module")
def figures(tiny_study_every_treatment, tmp_path_factory):
    results = analysis.collect(tiny_study_every_treatment[1])
    kept = _Kept(results, tmp_path_factory.mktemp("figures"), np.random.default_rng(0), 100)
    kept.fitness(), kept.compression(), kept.champions()
    yield kept.kept
    for fig in kept.kept.values():
        pyplot().close(fig)


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


@pytest.mark.parametrize("name", ["fitness", "compression"])
def test_a_legend_covers_no_panel(figures, name):
    fig = figures[name]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    assert len(fig.legends) == 1 and not any(ax.get_legend() for ax in fig.axes), name
    legend = fig.legends[0].get_window_extent(renderer)
    for ax in fig.axes:
        assert not _overlaps(legend, ax.get_window_extent(renderer)), (name, ax.get_title())
    assert "standing still" in [t.get_text() for t in fig.legends[0].get_texts()] or name == "compression"


def test_champions_is_narrow_enough_to_read(figures, tiny_study_every_treatment):
    study = tiny_study_every_treatment[0]
    width = figures["champions"].get_figwidth()
    positions = sum(len(study.variants()) * (e + 1) for e in study.envs)  # a box per variant and environment
    assert width <= CHAMPIONS_WIDTH and (width - 1.0) / positions <= 0.4, width


def test_the_arrows_to_the_lights_are_named_in_the_legend_not_on_the_paths(tiny_study_every_treatment):
    run_dir = tiny_study_every_treatment[1] / "runs" / "dc-E2-seed0"
    replayed = replay.replay_champion(replay.run_champion(run_dir))
    fig = viz.trajectory_plot([r.evaluation for r in replayed], labels=[r.label for r in replayed])
    arena, zoom = fig.axes[:2]
    assert [t.get_text() for t in zoom.texts if t.get_text()] == []  # nothing written on the paths
    named = [t.get_text() for t in fig.legends[0].get_texts()]
    for light in ("front", "back"):
        assert f"dotted arrow (zoomed): toward light ({light})" in named
