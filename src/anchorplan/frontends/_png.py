"""How every figure is written as PNG: one resolution, one compression, one encoder."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np

#: Resolution of every PNG figure [dots per inch].
DPI = 150

#: zlib level of the image data: level 3 of an unfiltered stream is as small as Pillow's
#: level 3 with its per-row filter choice (flat colours and antialiased edges compress best
#: unfiltered) and takes half its time; level 6 would add ≈ 50 % for ≈ 15 % smaller files.
COMPRESS_LEVEL = 3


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
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    if fig.get_dpi() != DPI:
        fig.set_dpi(DPI)
    canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
    canvas.draw()
    return write_png(np.asarray(canvas.buffer_rgba()), path, DPI)


def _chunk(kind: bytes, data: bytes) -> bytes:
    """One PNG chunk: length, type, data, CRC-32 of type and data."""
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def write_png(rgba: np.ndarray, path: str | Path, dpi: float) -> Path:
    """Write 8-bit RGBA pixels (height, width, 4) as a PNG file; returns ``path``.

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
    Path(path).write_bytes(
        b"\x89PNG\r\n\x1a\n"
        + _chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0))  # 8 bits, RGBA, no interlace
        + _chunk(b"pHYs", struct.pack(">IIB", per_metre, per_metre, 1))
        + _chunk(b"tEXt", b"Software\x00" + software)
        + _chunk(b"IDAT", zlib.compress(rows.data, COMPRESS_LEVEL))
        + _chunk(b"IEND", b"")
    )
    return Path(path)
