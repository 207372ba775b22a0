"""Figures saved over a backdrop: the same pixels as a full draw, the unchanged artists drawn once."""

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

import anchorplan as ap
from anchorplan.analysis import comparison_panels, heatmaps
from anchorplan.frontends import _layout_figures, figures
from anchorplan.frontends._comparison_figures import ComparisonFigure
from anchorplan.frontends._heatmap_figures import HeatmapFigure, configuration_title, scale_limits
from anchorplan.frontends._plan import plan_drawing
from anchorplan.frontends._png import Backdrop, save_png


@pytest.fixture(scope="module")
def run(two_arrangement_run):
    return two_arrangement_run


def pixels(path):
    with Image.open(path) as image:
        return np.asarray(image)


def counting_draws(artist):
    """Count the draws of a visible ``artist`` in the returned list (one entry each)."""
    calls = []
    draw = artist.draw

    def counted(renderer):
        if artist.get_visible():
            calls.append(1)
        return draw(renderer)

    artist.draw = counted
    return calls


def small_figure(values, title):
    """An axes with ticks and labels, a mesh kept inside it (off the spines) and a title."""
    fig = Figure(figsize=(3.0, 2.4))
    ax = fig.add_axes((0.2, 0.2, 0.7, 0.65))
    ax.set_xlim(-1.0, 4.0)
    ax.set_ylim(-1.0, 3.0)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    mesh = ax.pcolormesh(np.arange(4.0), np.arange(3.0), values, vmin=0.0, vmax=1.0)
    return fig, ax, mesh, fig.suptitle(title)


def test_a_backdrop_draw_has_the_pixels_of_a_full_draw_and_draws_the_axis_once(tmp_path):
    frames = [(np.array([[0.1, 0.5, 0.9], [0.3, 0.2, 0.8]]), "first"),
              (np.array([[0.9, 0.0, 0.4], [0.6, 1.0, 0.1]]), "second, longer")]
    fig, ax, mesh, title = small_figure(*frames[0])
    backdrop = Backdrop(fig, [mesh, title])
    axis_draws = counting_draws(ax.xaxis)
    for i, (values, text) in enumerate(frames):
        mesh.set_array(values.ravel())
        title.set_text(text)
        reused = pixels(backdrop.save(tmp_path / f"backdrop{i}.png"))
        full = pixels(save_png(small_figure(values, text)[0], tmp_path / f"full{i}.png"))
        np.testing.assert_array_equal(reused, full)
    assert len(axis_draws) == 1  # the ticks and the label: into the backdrop only
    # an artist added after the backdrop was made is drawn with the changing ones
    ax.text(0.0, 0.0, "added")
    full_fig, full_ax = small_figure(*frames[1])[:2]
    full_ax.text(0.0, 0.0, "added")
    np.testing.assert_array_equal(pixels(backdrop.save(tmp_path / "added.png")),
                                  pixels(save_png(full_fig, tmp_path / "added-full.png")))


def test_comparison_figures_over_a_backdrop_match_fresh_figures(run, tmp_path):
    panels = comparison_panels(run.combinations)
    assert len(panels) == 2  # one per device
    pairs = [(x, y) for x, y, _ in panels[0].maps]
    n_anchors = [4, 5]
    # against the same figure drawn whole for every context (panel (b) keeps its ticks between contexts)
    reused, whole = ComparisonFigure(pairs, n_anchors), ComparisonFigure(pairs, n_anchors)
    for i, panel in enumerate(panels):
        maps = [data for _, _, data in panel.maps]
        saved = pixels(reused.save(maps, panel.mean, f"context {i}", tmp_path / f"reused{i}.png"))
        drawn = whole.draw(maps, panel.mean, f"context {i}")
        np.testing.assert_array_equal(saved, pixels(save_png(drawn, tmp_path / f"whole{i}.png")))


def test_heat_maps_over_a_backdrop_match_fresh_figures(run, tmp_path):
    best = run.best
    maps = heatmaps(run.errors, run.combinations, best.combination, run.scenario.target.error_thresholds[0])
    limits = scale_limits(maps)
    plan = plan_drawing(run.scenario)
    reused = HeatmapFigure(plan, maps[0].data)
    for i, heatmap in enumerate(maps[:4]):  # every quantity, then one again: the colour bar changes back
        row = heatmap.configuration
        anchors = run.anchors_of(str(row["arrangement"]), int(row["n_anchors"]), str(row["device"]), int(row["repeats"]))
        title = configuration_title(run, heatmap, best.combination)
        saved = pixels(reused.save(heatmap, anchors, title, limits[heatmap.quantity], tmp_path / f"reused{i}.png"))
        fresh = HeatmapFigure(plan, maps[0].data).draw(heatmap, anchors, title, limits[heatmap.quantity])
        np.testing.assert_array_equal(saved, pixels(save_png(fresh, tmp_path / f"fresh{i}.png")))


def test_layout_figures_over_a_backdrop_match_fresh_figures(run, tmp_path):
    layouts = _layout_figures.arrangement_layouts(run)
    assert len(layouts) == 2
    reused = _layout_figures.LayoutFigure(run.scenario, run.tag_positions, sorted(layouts[0][1]))
    strips = counting_draws(reused.walls.xaxis)
    for i, (title, anchors) in enumerate(layouts):
        (tmp_path / f"reused{i}.png").write_bytes(reused.png(title, anchors))
        saved = pixels(tmp_path / f"reused{i}.png")
        fresh = figures.plot_layouts(run, title, anchors)
        np.testing.assert_array_equal(saved, pixels(save_png(fresh, tmp_path / f"fresh{i}.png")))
    assert not reused.widened and len(strips) == 1


def test_layout_figures_drawn_before_the_results_are_the_ones_written(run, tmp_path, monkeypatch):
    # prepared from the scenario alone (as the warm writer does while the command simulates), they
    # are written as drawn then; a prepared figure that no longer matches the run is not used
    _layout_figures._PREPARED_LAYOUTS.clear()
    for name in ("drawn-after", "prepared"):
        (tmp_path / name).mkdir()
    figures.save_design_figures(run, tmp_path / "drawn-after")
    _layout_figures.prepare_layout_figures(run.scenario)
    assert len(_layout_figures._PREPARED_LAYOUTS) == 2
    stale = next(iter(_layout_figures._PREPARED_LAYOUTS))
    _layout_figures._PREPARED_LAYOUTS[stale[:-1] + ((stale[-1][0][0], b"another layout"),) + stale[-1][1:]] = b"not a PNG"
    encode = _layout_figures.LayoutFigure.png
    drawn_now = []
    monkeypatch.setattr(_layout_figures.LayoutFigure, "png", lambda self, *a: drawn_now.append(a[0]) or encode(self, *a))
    figures.save_design_figures(run, tmp_path / "prepared")
    assert drawn_now == []  # both written as prepared
    assert list(_layout_figures._PREPARED_LAYOUTS.values()) == [b"not a PNG"]  # taken when written; the stale one left
    for name in ("layout_configuration-1.png", "layout_configuration-2.png"):
        assert (tmp_path / "prepared" / name).read_bytes() == (tmp_path / "drawn-after" / name).read_bytes()
    _layout_figures._PREPARED_LAYOUTS.clear()

