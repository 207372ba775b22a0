"""The text-caching Agg canvas: matplotlib's own pixels, each string laid out once per process."""

import os

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from anchorplan.frontends import _agg
from anchorplan.frontends._png import DPI, render

pytestmark = pytest.mark.skipif(not _agg.CACHES_TEXT, reason="this matplotlib lays text out otherwise: its own canvas is used")


@pytest.fixture(autouse=True)
def empty_caches():
    for cache in (_agg.TextCachingRenderer._layouts, _agg.TextCachingRenderer._glyphs, _agg.TextCachingRenderer._metrics,
                  _agg.TextCachingRenderer._heights):
        cache.clear()


def text_figure(shift: float = 0.0) -> Figure:
    """Text of every kind the figures use: tick and axis labels (one rotated), a title, a legend,
    symbols outside Latin-1, mathtext, unantialiased text, the same string at several sub-pixel
    positions and sizes; ``shift`` [px] moves everything but the axes' own labels."""
    fig = Figure(figsize=(4.0, 3.0), dpi=DPI)
    ax = fig.add_axes((0.18, 0.18, 0.6, 0.62))
    ax.plot([0, 1, 2], [0.2, 0.9, 0.4], label="configuration-1")
    ax.plot([0, 1, 2], [0.5, 0.1, 0.7], label="N=4 (ε ≤ 0.6 m)")
    ax.set_xlabel("localization error ‖ε‖ [m]")
    ax.set_ylabel("F(ε_th) [%]")
    ax.set_title("a title, $\\sigma = 0.1$ m")
    ax.legend(fontsize=7)
    for i in range(6):
        x = (0.05 + 0.013 * i + shift / (4.0 * DPI))
        fig.text(x, 0.02 + 0.025 * i, "0.0 1.0 configuration-1", fontsize=6 + i, rotation=30 * (i % 2),
                 antialiased=i != 3)
    return fig


def plain_pixels(fig: Figure) -> np.ndarray:
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba()).copy()


@pytest.mark.parametrize("shift", [0.0, 0.37, 5.0])
def test_the_caching_canvas_draws_the_pixels_of_matplotlibs_own(shift):
    expected = plain_pixels(text_figure(shift))
    fig = text_figure(shift)
    assert isinstance(_agg.canvas(fig), _agg.TextCachingCanvas)
    assert np.array_equal(render(fig), expected)  # everything laid out and rendered afresh
    again = text_figure(shift)
    assert np.array_equal(render(again), expected)  # everything from the caches


def test_strings_are_laid_out_once_and_glyphs_rendered_once_per_sub_pixel_offset():
    render(text_figure())
    layouts, glyphs, metrics = (len(c) for c in (_agg.TextCachingRenderer._layouts, _agg.TextCachingRenderer._glyphs,
                                                 _agg.TextCachingRenderer._metrics))
    assert layouts > 10 and glyphs > 50 and metrics > 10
    # one font height per font size, not one per string drawn: the figure's texts 6-11 pt, the
    # legend 7, the tick and axis labels 10 (font.size), the title 12 (axes.titlesize: large)
    assert len(_agg.TextCachingRenderer._heights) == len({6, 7, 8, 9, 10, 11, 12})
    render(text_figure())  # the same strings at the same places: nothing new
    assert len(_agg.TextCachingRenderer._layouts) == layouts
    assert len(_agg.TextCachingRenderer._glyphs) == glyphs
    assert len(_agg.TextCachingRenderer._metrics) == metrics
    render(text_figure(shift=2.0))  # moved by whole pixels: the same bitmaps
    assert len(_agg.TextCachingRenderer._glyphs) == glyphs
    render(text_figure(shift=0.5))  # by half a pixel: new bitmaps, the same layouts
    assert len(_agg.TextCachingRenderer._glyphs) > glyphs
    assert len(_agg.TextCachingRenderer._layouts) == layouts


@pytest.mark.skipif(not hasattr(os, "fork"), reason="POSIX fork only")
def test_a_forked_process_goes_on_with_its_parents_layouts_and_fonts():
    # the fonts read their files from memory: parent and child load glyphs at the same time
    # without sharing a file offset (matplotlib's own fonts, read through one open file, gave
    # "invalid outline" errors or wrong glyphs here)
    expected = plain_pixels(text_figure())
    render(text_figure())
    layouts = dict(_agg.TextCachingRenderer._layouts)
    assert layouts
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: the parent's layouts, its glyphs rendered again, the same pixels
        ok = False
        try:  # whatever happens, it ends here (not in pytest's copy) and answers
            ok = _agg.TextCachingRenderer._layouts == layouts
            for _ in range(3):
                _agg.TextCachingRenderer._glyphs.clear()
                _agg.TextCachingRenderer._metrics.clear()
                ok = ok and np.array_equal(render(text_figure()), expected)
        finally:
            os.write(write, b"1" if ok else b"0")
            os._exit(0)
    os.close(write)
    for _ in range(3):  # meanwhile, the parent does the same
        _agg.TextCachingRenderer._glyphs.clear()
        _agg.TextCachingRenderer._metrics.clear()
        assert np.array_equal(render(text_figure()), expected)
    with os.fdopen(read, "rb") as pipe:
        answer = pipe.read(1)
    os.waitpid(pid, 0)
    assert answer == b"1"


def test_fonts_are_read_from_memory_once_per_file():
    from matplotlib.font_manager import FontProperties

    regular, bold = FontProperties(size=10), FontProperties(size=10, weight="bold")
    font = _agg.memory_font(regular)
    assert _agg.memory_font(FontProperties(size=7)) is font  # one font of any size (the renderer sets it)
    assert _agg.memory_font(bold) is not font
    assert font.family_name == "DejaVu Sans" and not isinstance(font.fname, str)  # a file object, not a path


def test_without_the_cache_the_canvas_is_matplotlibs_own(monkeypatch):
    monkeypatch.setattr(_agg, "CACHES_TEXT", False)
    fig = Figure(figsize=(1.0, 1.0))
    assert type(_agg.canvas(fig)) is FigureCanvasAgg
