"""Figures laid out by hand, in inches: axes at fixed positions with margins sized for their
tick labels, axis labels and titles, so that a figure is drawn once when it is saved
(``tight_layout`` and a tight bounding box each laid the text out once more)."""

from __future__ import annotations

from typing import Any, Sequence

from matplotlib.figure import Figure

from anchorplan.frontends._png import DPI, _canvas


def place(fig: Figure, ax: Any, left: float, bottom: float, width: float, height: float) -> None:
    """Put ``ax`` at (``left``, ``bottom``) with size (``width``, ``height``), all in inches from the
    figure's lower left corner (the figure keeps its size)."""
    inches_x, inches_y = fig.get_size_inches()
    ax.set_position((left / inches_x, bottom / inches_y, width / inches_x, height / inches_y))


def axes_row(fig: Figure, n: int, left: float, bottom: float, width: float, height: float, gap: float,
              shared: bool = False) -> list[Any]:
    """``n`` axes side by side, each ``width`` × ``height`` inches, ``gap`` inches apart, the first at
    (``left``, ``bottom``) inches; ``shared``: every axes shares the first one's x and y axis."""
    axes: list[Any] = []
    for i in range(n):
        first = axes[0] if shared and axes else None
        ax = fig.add_axes((0, 0, 1, 1), sharex=first, sharey=first)
        place(fig, ax, left + i * (width + gap), bottom, width, height)
        axes.append(ax)
    return axes


def figure_renderer(fig: Figure) -> Any:
    """The Agg renderer ``fig`` is drawn with at the PNG resolution (the one ``_png.save_png`` uses)."""
    return _canvas(fig).get_renderer()


def fit_width(fig: Figure, texts: Sequence[Any], margin: float = 0.05) -> bool:
    """Widen ``fig`` so that each of ``texts`` (titles, centred on the figure or on an axes) lies
    ``margin`` inches inside it; everything moves right by half the added width, so what was
    centred stays centred. Each text is laid out once (a long scenario name, say). Returns
    whether the figure was widened."""
    renderer = figure_renderer(fig)
    width, height = fig.get_size_inches()
    over = 0.0
    for text in texts:
        box = text.get_window_extent(renderer)
        over = max(over, margin - box.x0 / DPI, box.x1 / DPI - (width - margin))
    if over <= 0:
        return False
    shift = over  # the same on both sides
    placed = [(ax, ax.get_position(original=True)) for ax in fig.axes]
    fig.set_size_inches(width + 2 * shift, height)
    for ax, box in placed:
        place(fig, ax, box.x0 * width + shift, box.y0 * height, box.width * width, box.height * height)
    for legend in fig.legends:  # anchored in inches (see plot_ecdf_curves)
        anchor = legend.get_bbox_to_anchor().transformed(fig.dpi_scale_trans.inverted())
        legend.set_bbox_to_anchor((anchor.x0 + shift, anchor.y0), transform=fig.dpi_scale_trans)
    return True
