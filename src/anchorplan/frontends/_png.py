"""How every figure is written as PNG: one resolution, one compression, one encoder."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Any, Sequence

import numpy as np

#: Resolution of every PNG figure [dots per inch].
DPI = 150

#: zlib level of the image data: level 3 of an unfiltered stream is as small as Pillow's
#: level 3 with its per-row filter choice (flat colours and antialiased edges compress best
#: unfiltered) and takes half its time; level 6 would add ≈ 50 % for ≈ 15 % smaller files.
COMPRESS_LEVEL = 3

#: Height of every axes title [axes fraction], given: matplotlib otherwise searches on every draw
#: for a place above any tick labels on top of the axes (a tight box of both axes' ticks each
#: time), and there are none there in these figures, so its search ends at 1 too.
TITLE_Y = 1.0


def _canvas(fig: Any) -> Any:
    """``fig``'s Agg canvas at :data:`DPI` (made once; the renderer it keeps is reused;
    :func:`anchorplan.frontends._agg.canvas`: strings laid out once per process)."""
    from anchorplan.frontends._agg import canvas

    if fig.get_dpi() != DPI:
        fig.set_dpi(DPI)
    return canvas(fig)


def save_png(fig: Any, path: str | Path, tight: bool = False) -> Path:
    """Write a matplotlib ``fig`` to ``path`` as PNG at :data:`DPI`; returns ``path``.

    The figure is drawn once by the Agg renderer at :data:`DPI` (it keeps that resolution,
    so a figure drawn again reuses its renderer and the renderer's text metrics) and its
    pixels are written by :func:`write_png`. ``tight`` crops to the drawn content instead
    (``bbox_inches="tight"``, through matplotlib's ``savefig``; it lays the figure out once
    more to measure it).
    """
    if tight:
        fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": COMPRESS_LEVEL}, bbox_inches="tight")
        return Path(path)
    return write_png(render(fig), path, DPI)


def render(fig: Any) -> np.ndarray:
    """``fig`` drawn by the Agg renderer at :data:`DPI`: its RGBA pixels (height, width, 4), the canvas's own buffer."""
    canvas = _canvas(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())


class Backdrop:
    """A figure saved several times with only some of its artists changing in between.

    The artists of the figure when the backdrop is made, less the ``changing`` ones, are the
    backdrop: the first :meth:`save` draws them alone and keeps the pixels. Every :meth:`save`
    copies those pixels into the canvas and draws over them the other artists only (the
    ``changing`` ones and any added since), with the backdrop's hidden for that draw. Ticks,
    labels and legends of axes that stay are so drawn once, not once per file.

    The pixels are those of a full draw when no artist drawn per save comes, in a full draw's
    order (z-order within each axes), before a backdrop artist that it overlaps: a mesh kept off
    the spines, say, or the spines listed as ``changing`` too (tests compare the two draws). The
    backdrop artists must stay as they were (a resized figure has its backdrop drawn again).

    Parameters
    ----------
    figure : matplotlib.figure.Figure
    changing : sequence of Artist
        Artists whose look changes between saves; an axes stands for everything in it.
    """

    def __init__(self, figure: Any, changing: Sequence[Any]) -> None:
        self.figure = figure
        # by id, holding the artists (an id is unique only while its artist lives)
        self._still: dict[int, Any] = {}  # artists drawn into the backdrop only (an axes: all in it)
        self._mixed: dict[int, Any] = {}  # axes, not listed as changing, looked into
        self._sort(figure, {id(artist) for artist in changing})
        self._pixels: np.ndarray | None = None

    def _sort(self, parent: Any, changing: set[int]) -> None:
        """File the artists under ``parent`` into still and mixed: every axes not listed as
        changing is looked into, so that an artist added to it later is drawn per save."""
        from matplotlib.axes import Axes

        for child in parent.get_children():
            if id(child) in changing:
                continue
            if isinstance(child, Axes):
                self._mixed[id(child)] = child
                self._sort(child, changing)
            else:
                self._still[id(child)] = child

    def _split(self, parent: Any, still: list[Any], moving: list[Any]) -> None:
        """The artists under ``parent`` now, into ``still`` and ``moving`` (changing or added since)."""
        for child in parent.get_children():
            if self._mixed.get(id(child)) is child:
                self._split(child, still, moving)
            else:
                (still if self._still.get(id(child)) is child else moving).append(child)

    def _draw(self, renderer: Any, hidden: list[Any]) -> None:
        """Draw the figure with ``hidden`` made invisible for the draw."""
        hidden = [artist for artist in hidden if artist.get_visible()]
        for artist in hidden:
            artist.set_visible(False)
        try:
            self.figure.draw(renderer)
        finally:
            for artist in hidden:
                artist.set_visible(True)

    def save(self, path: str | Path) -> Path:
        """Draw the changing artists over the backdrop and write the PNG; returns ``path``."""
        return write_png(self.render(), path, DPI)

    def render(self) -> np.ndarray:
        """Draw the changing artists over the backdrop; returns the canvas's RGBA pixels (height, width, 4)."""
        canvas = _canvas(self.figure)
        renderer = canvas.get_renderer()
        still: list[Any] = []
        moving: list[Any] = []
        self._split(self.figure, still, moving)
        pixels = np.asarray(renderer.buffer_rgba())
        if self._pixels is None or self._pixels.shape != pixels.shape:  # the first save, or a resized figure
            renderer.clear()
            self._draw(renderer, moving)
            self._pixels = pixels.copy()
        else:
            pixels[...] = self._pixels
        self._draw(renderer, still)
        return pixels


def _chunk(kind: bytes, data: bytes) -> bytes:
    """One PNG chunk: length, type, data, CRC-32 of type and data."""
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def write_png(rgba: np.ndarray, path: str | Path, dpi: float) -> Path:
    """Write 8-bit RGBA pixels (height, width, 4) as a PNG file (:func:`encode_png`); returns ``path``."""
    Path(path).write_bytes(encode_png(rgba, dpi))
    return Path(path)


def encode_png(rgba: np.ndarray, dpi: float) -> bytes:
    """8-bit RGBA pixels (height, width, 4) as the bytes of a PNG file.

    Every row is stored unfiltered (filter type 0) and the stream compressed at
    :data:`COMPRESS_LEVEL`; the ``pHYs`` chunk holds ``dpi`` (as pixels per metre) and a
    ``tEXt`` chunk names the software, as matplotlib's own writer does.
    """
    import matplotlib

    height, width, _ = rgba.shape
    rows = np.empty((height, 1 + 4 * width), np.uint8)
    rows[:, 0] = 0  # filter type of each row: none
    rows[:, 1:] = rgba.reshape(height, 4 * width)
    per_metre = round(dpi / 0.0254)
    software = f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/".encode("latin-1")
    return (
        b"\x89PNG\r\n\x1a\n"
        + _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))  # 8 bits, RGBA, no interlace
        + _chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1))
        + _chunk(b"tEXt", b"Software\x00" + software)
        + _chunk(b"IDAT", zlib.compress(rows.data, COMPRESS_LEVEL))
        + _chunk(b"IEND", b"")
    )
