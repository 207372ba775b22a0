"""How every figure is written as PNG: one resolution, one compression."""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: Resolution of every PNG figure [dots per inch].
DPI = 150

#: zlib level 3 instead of Pillow's default 6: the same pixels, files ≈ 10 % larger, encoding
#: ≈ 25 % faster (≈ 0.09 s of CPU for the case study's 9 PNGs; Pillow's per-row filter
#: choice, which no level changes, is most of what remains).
COMPRESS_LEVEL = 3


def save_png(fig: Any, path: str | Path, tight: bool = False) -> Path:
    """Write a matplotlib ``fig`` to ``path`` as PNG at :data:`DPI`; returns ``path``.

    ``tight`` crops to the drawn content (``bbox_inches="tight"``; it lays the figure out
    once more to measure it).
    """
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": COMPRESS_LEVEL},
                **({"bbox_inches": "tight"} if tight else {}))
    return Path(path)
