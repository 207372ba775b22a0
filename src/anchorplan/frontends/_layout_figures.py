"""The layout figures of a design run: the anchors of one arrangement for every N (like paper
Figs. 11–12), one figure per fixed arrangement and per (device, repeats) of a searched one.

The fixed arrangements' figures depend on the scenario only: the warm writer draws them while
the command simulates (:func:`prepare_layout_figures`) and :func:`write_layout_figures` writes
them as drawn then, when they show the same.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from anchorplan.analysis import slug
from anchorplan.frontends._inches import fit_width, place
from anchorplan.frontends._png import DPI, TITLE_Y, Backdrop, encode_png, render
from anchorplan.pipeline._result import DesignResult


def _perimeter_coordinate(points: np.ndarray, low: np.ndarray, high: np.ndarray, tolerance: float = 1e-6) -> np.ndarray:
    """Distance [m] along the unrolled walls y-min → x-max → y-max → x-min; NaN off the walls."""
    length_x, length_y = high[0] - low[0], high[1] - low[1]
    x, y = points[:, 0] - low[0], points[:, 1] - low[1]
    s = np.full(len(points), np.nan)
    on = [np.abs(y) <= tolerance, np.abs(x - length_x) <= tolerance, np.abs(y - length_y) <= tolerance, np.abs(x) <= tolerance]
    values = [x, length_x + y, length_x + length_y + (length_x - x), 2 * length_x + length_y + (length_y - y)]
    for mask, value in zip(reversed(on), reversed(values)):  # a corner counts on the earlier wall
        s = np.where(mask, value, s)
    return s


def arrangement_layouts(result: DesignResult) -> list[tuple[str, dict[int, np.ndarray]]]:
    """(title, {N: anchors (N, 3) [m]}) for every layout figure: one per fixed arrangement,
    one per (device, repeats) of a searched arrangement."""
    return layout_figures(result.layouts, result.searched_layouts, len(result.scenario.simulation.repeats) > 1)


def layout_figures(layouts: dict[tuple[str, int], np.ndarray], searched_layouts: dict[tuple[str, int, str, int], np.ndarray],
                   several_repeats: bool) -> list[tuple[str, dict[int, np.ndarray]]]:
    """(title, {N: anchors (N, 3) [m]}) for every layout figure of the fixed arrangements' ``layouts``
    ({(arrangement, N): anchors}) and the ``searched_layouts`` ({(arrangement, N, device, repeats):
    anchors}); ``several_repeats``: the run has more than one number of repeats (named in the titles)."""
    figures: list[tuple[str, dict[int, np.ndarray]]] = []
    for arrangement in dict.fromkeys(name for name, _ in layouts):
        figures.append((arrangement, {n: a for (name, n), a in layouts.items() if name == arrangement}))
    searched: dict[tuple[str, str, int], dict[int, np.ndarray]] = {}
    for (name, n, device, repeats), anchors in searched_layouts.items():
        searched.setdefault((name, device, repeats), {})[n] = anchors
    for (name, device, repeats), per_n in searched.items():
        figures.append((f"{name}_{device}" + (f"_{repeats}-repeats" if several_repeats else ""), per_n))
    return figures


class LayoutFigure:
    """The layout figure (:func:`anchorplan.frontends.figures.plot_layouts`) of one room and one
    list of N, drawn for one arrangement after another: the strips, their labels, the walls'
    names, the tag points and the axes are made once, and drawn once
    (:class:`~anchorplan.frontends._png.Backdrop`); each :meth:`draw` adds the anchors, their
    numbers and the titles.

    Parameters
    ----------
    scenario : Scenario
        Its name and its environment's bounds.
    tag_positions : (n_tags, 3) array [m]
    counts : sequence of int
        The N of every strip, ascending.
    """

    def __init__(self, scenario: Any, tag_positions: np.ndarray, counts: Sequence[int]) -> None:
        self.scenario, self.counts = scenario, list(counts)
        self.low, self.high = scenario.environment.bounds
        height = self.high[2] - self.low[2]
        length_x, length_y = self.high[0] - self.low[0], self.high[1] - self.low[1]
        self.perimeter = 2 * (length_x + length_y)
        # inches: left of the strips their "N = n" labels, right of them "+k off walls", then the
        # top view's y label and tick labels; below the x labels, above the titles
        inches = (12.0, 1.0 + 0.55 * len(counts) * max(1.0, height / 3.0))
        fig = Figure(figsize=inches, dpi=DPI)
        walls, top = fig.add_axes((0, 0, 1, 1)), fig.add_axes((0, 0, 1, 1))
        place(fig, walls, 0.65, 0.55, 7.5, inches[1] - 1.05)
        place(fig, top, 9.6, 0.55, 2.25, inches[1] - 1.05)
        gap = 0.35 * height
        self.bases = [(len(counts) - 1 - row) * (height + gap) for row in range(len(counts))]
        for n, base in zip(counts, self.bases):
            walls.add_patch(Rectangle((0, base), self.perimeter, height, facecolor="0.95", edgecolor="0.6", linewidth=0.6))
            walls.text(-0.01 * self.perimeter, base + height / 2, f"N = {n}", ha="right", va="center", fontsize=8)
        for edge in np.cumsum([length_x, length_y, length_x]):
            walls.axvline(edge, color="0.4", linewidth=0.8, linestyle="--")
        top_of_strips = (len(counts) - 1) * (height + gap) + height
        # the walls' names sit where the top strip's anchor numbers may reach: they are written
        # after the anchors, as they always were, so that they stay on top of them
        self.names = [(centre, top_of_strips + 0.15 * height, name) for centre, name in zip(
            [length_x / 2, length_x + length_y / 2, 1.5 * length_x + length_y, 2 * length_x + 1.5 * length_y],
            ["wall y = min", "wall x = max", "wall y = max", "wall x = min"])]
        walls.set_xlim(0, self.perimeter)
        walls.set_ylim(-0.1 * height, top_of_strips + 0.5 * height)
        walls.set_yticks([])
        walls.set_xlabel("distance along the walls [m] (unrolled; height within each strip 0 … %g m)" % height)
        top.add_patch(Rectangle((self.low[0], self.low[1]), length_x, length_y, fill=False, edgecolor="0.4"))
        top.scatter(tag_positions[:, 0], tag_positions[:, 1], s=3, color="tab:blue", alpha=0.3, label="tag points")
        top.set_aspect("equal")
        top.set_xlabel("x [m]")
        top.set_ylabel("y [m]")
        top.set_title(f"top view, N = {counts[-1]}", fontsize=9, y=TITLE_Y)
        self.title = fig.suptitle("", y=1 - 0.1 / inches[1], va="top")
        self.figure, self.walls, self.top = fig, walls, top
        self.widened = False
        # the top view's title is drawn after the anchor numbers, which may reach it
        self.backdrop = Backdrop(fig, [self.title, top.title])
        self._drawn: list[Any] = []

    def draw(self, arrangement: str, layouts: dict[int, np.ndarray]) -> Figure:
        """Show the anchors of ``layouts`` ({N: anchors (N, 3) [m]}, N as in ``counts``); returns the figure."""
        for artist in self._drawn:
            artist.remove()
        walls, top, low = self.walls, self.top, self.low
        height = self.high[2] - low[2]
        drawn = []
        for n, base in zip(self.counts, self.bases):
            anchors = layouts[n]
            s = _perimeter_coordinate(anchors, low, self.high)
            on_wall = np.isfinite(s)
            drawn.append(walls.scatter(s[on_wall], base + anchors[on_wall, 2] - low[2], s=22, color="tab:red", zorder=3))
            drawn += [walls.annotate(f"A{k + 1}", (s[k], base + anchors[k, 2] - low[2]), fontsize=6, xytext=(2, 2),
                                     textcoords="offset points") for k in np.flatnonzero(on_wall)]
            if (~on_wall).any():
                drawn.append(walls.text(self.perimeter * 1.01, base + height / 2, f"+{int((~on_wall).sum())} off walls",
                                        fontsize=6, va="center"))
        drawn += [walls.text(x, y, name, ha="center", fontsize=8) for x, y, name in self.names]
        largest = layouts[self.counts[-1]]
        drawn.append(top.scatter(largest[:, 0], largest[:, 1], s=22, color="tab:red", label="anchors", zorder=3))
        drawn += [top.annotate(f"A{k + 1}", (p[0], p[1]), fontsize=6, xytext=(2, 2), textcoords="offset points")
                  for k, p in enumerate(largest)]
        self._drawn = drawn
        self.title.set_text(f"{self.scenario.name}: arrangement '{arrangement}'")
        self.widened = fit_width(self.figure, [self.title]) or self.widened
        return self.figure

    def png(self, arrangement: str, layouts: dict[int, np.ndarray]) -> bytes:
        """:meth:`draw` and encode the PNG, over the backdrop unless a long title widened the figure."""
        self.draw(arrangement, layouts)
        return encode_png(render(self.figure) if self.widened else self.backdrop.render(), DPI)


def _reusable(layout: LayoutFigure | None, scenario: Any, tag_positions: np.ndarray,
              layouts: dict[int, np.ndarray]) -> LayoutFigure:
    """``layout`` if it can draw ``layouts`` next (the same N, not widened by a long title), else a new one."""
    if layout is None or layout.counts != sorted(layouts) or layout.widened:
        return LayoutFigure(scenario, tag_positions, sorted(layouts))
    return layout


def write_layout_figures(result: DesignResult, folder: Path) -> list[Path]:
    """Write every layout figure of ``result`` into ``folder`` as PNG; returns the paths.

    A figure drawn before the results existed (:func:`prepare_layout_figures`) is written as
    drawn then, when it shows the same.
    """
    written = []
    layout: LayoutFigure | None = None
    for title, layouts in arrangement_layouts(result):
        path = folder / f"layout_{slug(title)}.png"
        drawn = _PREPARED_LAYOUTS.pop(_layout_key(result.scenario, result.tag_positions, title, layouts), None)
        if drawn is None:
            layout = _reusable(layout, result.scenario, result.tag_positions, layouts)
            drawn = layout.png(title, layouts)
        path.write_bytes(drawn)
        written.append(path)
    return written


#: Layout PNGs drawn before a run's results exist (:func:`prepare_layout_figures`): the file's
#: bytes by :func:`_layout_key`, every input of the drawing; taken (and forgotten) when written.
_PREPARED_LAYOUTS: dict[tuple, bytes] = {}


def _layout_key(scenario: Any, tag_positions: np.ndarray, title: str, layouts: dict[int, np.ndarray]) -> tuple:
    """Everything a layout figure shows: equal keys draw equal pixels (the drawing is deterministic)."""
    low, high = (np.asarray(bound, float) for bound in scenario.environment.bounds)
    anchors = tuple((n, np.asarray(layouts[n], float).tobytes()) for n in sorted(layouts))
    return (scenario.name, low.tobytes(), high.tobytes(), np.asarray(tag_positions, float).tobytes(), title, anchors)


def prepare_layout_figures(scenario: Any) -> None:
    """Draw the fixed arrangements' layout figures of ``scenario`` now, before its run has results.

    Their anchors and tag points depend on the scenario only, so the warm writer
    (:mod:`anchorplan.frontends._warm_writer`) draws them on the core the command leaves idle
    while it loads the kernels, instead of after the simulation, when every core draws;
    :func:`write_layout_figures` then writes them as drawn. Each is drawn as
    :func:`write_layout_figures` would draw it and kept by every input of the drawing, so a
    run whose layouts or tag points came out otherwise (a seeded strategy, another seed)
    finds none of them and draws its own.
    """
    from anchorplan.pipeline._layouts import anchor_layouts, tag_positions

    tags = tag_positions(scenario)
    layout: LayoutFigure | None = None
    for title, layouts in layout_figures(anchor_layouts(scenario), {}, len(scenario.simulation.repeats) > 1):
        layout = _reusable(layout, scenario, tags, layouts)
        _PREPARED_LAYOUTS[_layout_key(scenario, tags, title, layouts)] = layout.png(title, layouts)
