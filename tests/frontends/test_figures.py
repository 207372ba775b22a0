"""Design figures: laid out once at fixed positions, nothing cut off; the PNG writer keeps every pixel."""

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

import anchorplan as ap
from anchorplan.frontends import _layout_figures, figures
from anchorplan.frontends._png import DPI, save_png, write_png


@pytest.fixture(scope="module")
def result():
    data = {
        "name": "a-room-with-a-long-name-for-its-titles",
        "domain": {"size": [12.0, 7.0, 3.0]},
        "tag_region": {"counts": [4, 3, 2]},
        "arrangements": [{"strategy": "configuration-1"}, {"strategy": "configuration-2"}],
        "anchors": {"minimum": 4, "maximum": 7},
        "target": {"error_thresholds": [0.3, 0.6], "coverage": 0.9},
        "devices": ["decawave-trek1000", "bespoon", "ubisense"],
        "simulation": {"repeats": [10], "solvers": ["levenberg-marquardt"]},
        "seed": 5,
    }
    return ap.design(ap.Scenario.model_validate(data))


def design_figures(result):
    yield "ecdf", figures.plot_ecdf_curves(result)
    for threshold in result.scenario.target.error_thresholds:
        yield f"coverage {threshold}", figures.plot_coverage_vs_anchors(result, threshold)
    for title, layouts in _layout_figures.arrangement_layouts(result):
        yield f"layout {title}", figures.plot_layouts(result, title, layouts)


def test_every_design_figure_fits_its_canvas_and_its_axes_do_not_overlap(result):
    for name, fig in design_figures(result):
        renderer = FigureCanvasAgg(fig).get_renderer()
        drawn = fig.get_tightbbox(renderer)  # every artist, text included [in]
        width, height = fig.get_size_inches()
        # the fixed margins hold every label, title and legend (a tight bounding box used to crop to them)
        assert drawn.x0 >= -1e-9 and drawn.y0 >= -1e-9, name
        assert drawn.x1 <= width + 1e-9 and drawn.y1 <= height + 1e-9, name
        boxes = [ax.get_tightbbox(renderer) for ax in fig.axes]
        for i, a in enumerate(boxes):
            for b in boxes[i + 1:]:
                overlap = min(a.x1, b.x1) - max(a.x0, b.x0), min(a.y1, b.y1) - max(a.y0, b.y0)
                assert min(overlap) <= 0, name


def test_the_ecdf_legend_lies_right_of_the_panels(result):
    fig = figures.plot_ecdf_curves(result)
    renderer = FigureCanvasAgg(fig).get_renderer()
    legend = fig.legends[0].get_window_extent(renderer)
    assert legend.x0 > max(ax.get_window_extent(renderer).x1 for ax in fig.axes)
    assert legend.x1 <= fig.bbox.x1
    assert len(fig.legends[0].get_texts()) == len(result.combinations) // 3  # every N and arrangement, per device


def test_png_holds_the_drawn_pixels_and_the_resolution(result, tmp_path):
    fig = figures.plot_coverage_vs_anchors(result)
    path = save_png(fig, tmp_path / "coverage.png")
    drawn = np.asarray(fig.canvas.buffer_rgba())
    with Image.open(path) as image:
        assert image.mode == "RGBA" and image.size == (drawn.shape[1], drawn.shape[0])
        np.testing.assert_array_equal(np.asarray(image), drawn)
        assert np.allclose(image.info["dpi"], DPI, atol=0.02)  # stored as whole pixels per metre: 5906
    # the same pixels as matplotlib's own writer at the same resolution
    fig.savefig(tmp_path / "matplotlib.png", dpi=DPI)
    with Image.open(tmp_path / "matplotlib.png") as image:
        np.testing.assert_array_equal(np.asarray(image), drawn)


def test_write_png_of_a_hand_made_image(tmp_path):
    rgba = np.zeros((3, 2, 4), np.uint8)
    rgba[..., 3] = 255
    rgba[0, 0, :3] = (255, 0, 0)
    rgba[2, 1, :3] = (1, 2, 3)
    rgba[1, 0, 3] = 7
    with Image.open(write_png(rgba, tmp_path / "tiny.png", 72.0)) as image:
        np.testing.assert_array_equal(np.asarray(image), rgba)
        assert np.allclose(image.info["dpi"], 72.0, atol=0.02)
