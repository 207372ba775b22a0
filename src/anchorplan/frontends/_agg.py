"""The Agg canvas every PNG figure is drawn on: each string laid out once per process.

A design run's writers draw ≈ 600 strings (tick labels, titles, legends) into ≈ 20 figures,
but only ≈ 200 different ones: the same tick labels in every panel, the same legend in every
context. matplotlib's Agg renderer shapes every string it draws again (FreeType and HarfBuzz
through ``FT2Font._layout``, ≈ 0.3 ms each), renders every glyph again (≈ 4,500 of them, half
of them a glyph already rendered at the same sub-pixel offset) and measures a string once per
renderer, so once per figure: ≈ 30 % of the figures' CPU. :class:`TextCachingRenderer` keeps,
per process, a string's glyphs and their offsets, a glyph's bitmap per sub-pixel offset, and a
string's width, height and descent, each keyed by everything it depends on (string, font
properties, resolution, hinting flags, font features and language; for a bitmap the font
file, glyph, rotation and the position modulo one pixel). Its fonts read their files from
memory (:func:`memory_font`): FreeType loads every glyph it lays out, measures or renders,
≈ 8 reads of the file each, and matplotlib's fonts read through a Python file object (25 µs
a glyph, 7 µs from memory). Nor do they share a file offset with a forked process's, so a
forked writer goes on with everything its parent laid out (matplotlib's own fonts cannot be
used across a fork). The pixels are those of matplotlib's own renderer
(tests/frontends/test_agg.py compares them; so do the byte comparisons of every bundled
scenario's PNGs in benchmarks/README.md).

Only for the matplotlib releases whose ``RendererAgg.draw_text`` this mirrors
(:data:`CACHES_TEXT`); elsewhere :func:`canvas` gives matplotlib's own canvas.
"""

from __future__ import annotations

import functools
import io
import math
import os
import threading
from typing import Any

import matplotlib
import matplotlib.ft2font
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg, get_hinting_flag
from matplotlib.cbook import _get_data_path
from matplotlib.font_manager import FontPath, fontManager
from matplotlib.ft2font import FT2Font, RenderMode

#: Whether this matplotlib lays text out as :meth:`TextCachingRenderer.draw_text` does
#: (3.11: ``FT2Font._layout``, ``RendererAgg._draw_text_glyphs_and_boxes`` and the renderer's
#: ``_get_font_height_metrics`` hook of ``Text._get_layout``).
CACHES_TEXT = (matplotlib.__version_info__[:2] == (3, 11)
               and hasattr(RendererAgg, "_draw_text_glyphs_and_boxes")
               and hasattr(matplotlib.ft2font.FT2Font, "_layout"))


def _font_key(prop: Any) -> int:
    # FontProperties compare equal when their hashes do (family, style, variant, weight,
    # stretch, size, file, math font family): what matplotlib's own metrics cache keys on
    return hash(prop)


#: a font file's path with every link resolved, as matplotlib keys its fonts (one lstat per
#: component: cached, as matplotlib's own is)
_real_path = functools.lru_cache(64)(os.path.realpath)


@functools.lru_cache(64)
def _file_bytes(path: str) -> bytes:
    with open(path, "rb") as file:
        return file.read()


def _memory_face(path: str, face_index: int, **options: Any) -> FT2Font:
    """An FT2Font reading its font file from memory: matplotlib's reads it through a Python
    file object, ≈ 8 reads (seek, read) per glyph FreeType loads, 25 µs a glyph instead of 7;
    and a forked process may go on using it (its reads share no file offset with the parent's)."""
    source = io.BytesIO(_file_bytes(path))
    source.name = path
    return FT2Font(source, face_index=face_index, **options)


@functools.lru_cache(64)
def _memory_font(paths: tuple[tuple[str, int], ...], kerning_factor: int, last_resort: bool, thread: int) -> FT2Font:
    """The font (with its fallbacks) that matplotlib's ``font_manager._get_font`` makes for
    ``paths`` ((real path, face index) each), its files read from memory (:func:`_memory_face`)."""
    (first_path, first_index), *rest = paths
    fallbacks = [_memory_face(path, index, _kerning_factor=kerning_factor) for path, index in rest]
    last_resort_path = _real_path(str(_get_data_path("fonts", "ttf", "LastResortHE-Regular.ttf")))
    position = paths.index((last_resort_path, 0)) if (last_resort_path, 0) in paths else -1
    if position < 0 and last_resort:
        fallbacks.append(_memory_face(last_resort_path, 0, _kerning_factor=kerning_factor, _warn_if_used=True))
        position = len(fallbacks)
    font = _memory_face(first_path, first_index, _fallback_list=fallbacks, _kerning_factor=kerning_factor)
    # the Last Resort font's Unicode charmap is empty (FreeType picks it): its first one, as matplotlib does
    if position == 0:
        font.set_charmap(0)
    elif position > 0:
        fallbacks[position - 1].set_charmap(0)
    return font


def memory_font(prop: Any) -> FT2Font:
    """matplotlib's ``get_font`` of ``prop``'s font files, read from memory (:func:`_memory_font`)."""
    paths = tuple((_real_path(entry.path), entry.face_index) if isinstance(entry, FontPath) else (_real_path(entry), 0)
                  for entry in fontManager._find_fonts_by_props(prop))
    font = _memory_font(paths, matplotlib.rcParams["text.kerning_factor"], matplotlib.rcParams["font.enable_last_resort"],
                        threading.get_ident())
    font._set_transform([[0x10000, 0], [0, 0x10000]], [0, 0])
    return font


def _font_height_metrics(prop: Any, dpi: float) -> tuple[float | None, float | None, float | None]:
    """Ascent, descent and line gap [px] of ``prop``'s font at ``dpi``, computed as matplotlib's
    ``Text._get_layout`` does (OS/2 table, else hhea); (None, None, None) where neither is there."""
    font = memory_font(prop)
    for table_name, line_gap_key, ascent_key, descent_key in (("OS/2", "sTypoLineGap", "sTypoAscender", "sTypoDescender"),
                                                              ("hhea", "lineGap", "ascent", "descent")):
        table = font.get_sfnt_table(table_name)
        if table is None:
            continue
        scale = 1 / font.get_sfnt_table("head")["unitsPerEm"] * prop.get_size_in_points() * dpi / 72
        return table[ascent_key] * scale, -table[descent_key] * scale, table[line_gap_key] * scale
    return None, None, None


class TextCachingRenderer(RendererAgg):
    """matplotlib's Agg renderer with each string's layout and metrics kept for the process."""

    #: (string, font key, dpi, hinting flags, features, language) → (size [pt], glyphs: (font, index, x, y))
    _layouts: dict[tuple[Any, ...], tuple[float, tuple[tuple[Any, int, float, float], ...]]] = {}
    #: (font file, face, size [pt], dpi, glyph, hinting flags, antialiased, angle [°], x and y
    #: modulo 1 px [1/64 px]) → (8-bit coverage, left and top [px] less the whole pixels of x and y)
    _glyphs: dict[tuple[Any, ...], tuple[np.ndarray, int, int]] = {}
    #: (font key, dpi) → (ascent, descent, line gap) [px]
    _heights: dict[tuple[Any, ...], tuple[float | None, float | None, float | None]] = {}
    #: (string, font key, dpi, hinting flags) → (width, height, descent) [px]
    _metrics: dict[tuple[Any, ...], tuple[float, float, float]] = {}

    def draw_text(self, gc: Any, x: float, y: float, s: str, prop: Any, angle: float,
                  ismath: Any = False, mtext: Any = None) -> None:
        if ismath:
            return super().draw_text(gc, x, y, s, prop, angle, ismath, mtext)
        flags = get_hinting_flag()
        features = mtext.get_fontfeatures() if mtext is not None else None
        language = mtext.get_language() if mtext is not None else None
        key = (s, _font_key(prop), self.dpi, flags, features, language)
        layout = self._layouts.get(key)
        if layout is None:
            font = self._prepare_font(prop)
            items = font._layout(s, flags=flags, features=features, language=language)
            layout = (prop.get_size_in_points(), tuple((item.ft_object, item.glyph_index, item.x, item.y) for item in items))
            self._layouts[key] = layout
        size, glyphs = layout
        self._draw_glyphs(gc, x, y, angle, size, flags, glyphs)
        return None

    def _draw_glyphs(self, gc: Any, x: float, y: float, angle: float, size: float, flags: Any,
                     glyphs: tuple[tuple[Any, int, float, float], ...]) -> None:
        """Draw laid-out glyphs as ``RendererAgg._draw_text_glyphs_and_boxes`` does (no boxes),
        each glyph's bitmap rendered once per sub-pixel offset.

        FreeType places a glyph at a position in 1/64 px; moved by whole pixels it gives the
        same bitmap, moved as far, so a bitmap is kept per (font file, size, resolution, glyph,
        hinting, rotation, position modulo one pixel) and drawn where each glyph falls.
        """
        cos, sin = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        matrix = None
        antialiased = gc.get_antialiased()
        height = int(self.height)
        for font, index, dx, dy in glyphs:  # dy is upwards, FreeType's y too
            x64 = round(0x40 * (x + dx * cos - dy * sin))
            y64 = round(0x40 * (self.height - y + dx * sin + dy * cos))
            key = (font.fname, font.face_index, size, self.dpi, index, flags, antialiased, angle, x64 & 63, y64 & 63)
            glyph = self._glyphs.get(key)
            if glyph is None:
                if matrix is None:
                    matrix = (0x10000 * np.array([[cos, -sin], [sin, cos]])).round().astype(int)
                font.set_size(size, self.dpi)
                font._set_transform(matrix, [x64, y64])
                bitmap = font._render_glyph(index, flags, RenderMode.NORMAL if antialiased else RenderMode.MONO)
                buffer = np.array(bitmap.buffer)  # a copy: the font reuses its own
                if not antialiased:
                    buffer *= 0xFF
                glyph = self._glyphs[key] = (buffer, bitmap.left - (x64 >> 6), bitmap.top - (y64 >> 6))
            buffer, left, top = glyph
            # draw_text_image's y is downwards, at the bitmap's bottom side
            self._renderer.draw_text_image(buffer, left + (x64 >> 6), height - (top + (y64 >> 6)) + buffer.shape[0], 0, gc)

    def _prepare_font(self, font_prop: Any) -> FT2Font:
        """:meth:`RendererAgg._prepare_font` with the font read from memory (:func:`memory_font`)."""
        font = memory_font(font_prop)
        font.clear()
        font.set_size(font_prop.get_size_in_points(), self.dpi)
        return font

    def _get_font_height_metrics(self, prop: Any) -> tuple[float | None, float | None, float | None]:
        """Ascent, descent and line gap [px] of the font of ``prop``, once per (font, dpi): what
        ``Text._get_layout`` otherwise reads from the font's OS/2 or hhea table on every draw
        (its hook for renderers with font metrics of their own); (None, None, None) to let it
        measure the font itself."""
        key = (_font_key(prop), self.dpi)
        metrics = self._heights.get(key)
        if metrics is None:
            metrics = self._heights[key] = _font_height_metrics(prop, self.dpi)
        return metrics

    def get_text_width_height_descent(self, s: str, prop: Any, ismath: Any) -> tuple[float, float, float]:
        if ismath:
            return super().get_text_width_height_descent(s, prop, ismath)
        key = (s, _font_key(prop), self.dpi, get_hinting_flag())
        metrics = self._metrics.get(key)
        if metrics is None:
            metrics = self._metrics[key] = super().get_text_width_height_descent(s, prop, ismath)
        return metrics


class TextCachingCanvas(FigureCanvasAgg):
    """An Agg canvas drawing with a :class:`TextCachingRenderer`."""

    def get_renderer(self) -> Any:
        width, height = self.get_width_height(physical=True)
        key = width, height, self.figure.dpi
        if self._lastKey != key:
            self.renderer = TextCachingRenderer(width, height, self.figure.dpi)
            self._lastKey = key
        return self.renderer


def canvas(fig: Any) -> Any:
    """``fig``'s Agg canvas (made once: the renderer it keeps is reused): a
    :class:`TextCachingCanvas` where :data:`CACHES_TEXT`, else matplotlib's own."""
    if isinstance(fig.canvas, FigureCanvasAgg):
        return fig.canvas
    return TextCachingCanvas(fig) if CACHES_TEXT else FigureCanvasAgg(fig)
