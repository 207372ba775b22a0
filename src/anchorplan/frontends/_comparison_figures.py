"""Drawing the comparison figures (matplotlib, Agg): paper Figs. 13–17 from :mod:`anchorplan.analysis` data."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from anchorplan.analysis import COVERAGE_FACTOR, cdf_map_matrix, value_text, verdict_grid  # noqa: E402
from anchorplan.frontends._png import DPI, TITLE_Y, Backdrop, save_png  # noqa: E402,F401  (DPI: its historical home)

#: Verdict colours as in the paper: red (y better), yellow (compatible), green (x better), grey (no verdict).
VERDICT_COLOURS = ("#d62728", "#f2d22e", "#2ca02c", "#bbbbbb")
_VERDICT_CMAP = ListedColormap(VERDICT_COLOURS)
_VERDICT_NORM = BoundaryNorm([-1.5, -0.5, 0.5, 1.5, 2.5], len(VERDICT_COLOURS))


# --- figures ---------------------------------------------------------------------------------
# Creating axes and their ticks is much of what a figure costs: the comparison figure, drawn once
# per context, is built once per run and only its data change; the others are one figure each.


def _index_ticks(ax: Any, axis: str, values: Sequence[Any], size: float) -> None:
    positions = np.arange(len(values))
    getattr(ax, f"set_{axis}ticks")(positions, [f"{v:g}" if isinstance(v, float) else str(v) for v in values], fontsize=size)


class ComparisonFigure:
    """Figs. 13–15 for one context: (a) a comparison map per pair of arrangements, (b) mean error ± U.

    Parameters
    ----------
    pairs : sequence of (x_name, y_name)
        Arrangement pairs, one map each: x's N across, y's N up; green x better, red y better,
        yellow compatible (E_n ≤ 1), grey no verdict.
    n_anchors : sequence of int
        The anchor counts of every arrangement.
    by : str
        Column whose values are the lines of panel (b).
    """

    def __init__(self, pairs: Sequence[tuple[str, str]], n_anchors: Sequence[int], by: str = "arrangement") -> None:
        self.by = by
        panels = len(pairs) + 1
        self.figure = Figure(figsize=(4.3 * len(pairs) + 5.6, 4.9))
        width = 1.0 / (len(pairs) + 1.3)
        self.meshes = []
        empty = np.zeros((len(n_anchors), len(n_anchors)))
        for i, (x_name, y_name) in enumerate(pairs):
            ax = self.figure.add_axes((0.06 / panels + i * width, 0.27, 0.78 * width, 0.6))
            mesh = ax.pcolormesh(np.arange(len(n_anchors) + 1) - 0.5, np.arange(len(n_anchors) + 1) - 0.5, empty,
                                 cmap=_VERDICT_CMAP, norm=_VERDICT_NORM, edgecolors="white", linewidth=0.8)
            self.meshes.append(mesh)
            _index_ticks(ax, "x", n_anchors, 8)
            _index_ticks(ax, "y", n_anchors, 8)
            ax.set_xlabel(f"number of anchors, {x_name} [-]", fontsize=8)
            ax.set_ylabel(f"number of anchors, {y_name} [-]", fontsize=8)
            ax.set_aspect("equal")
            ax.set_title(f"({chr(97 + i)}) {x_name} vs {y_name}", fontsize=9, y=TITLE_Y)
            ax.legend(handles=[Patch(color=VERDICT_COLOURS[2], label=f"{x_name} better"),
                               Patch(color=VERDICT_COLOURS[1], label="compatible (E_n ≤ 1, 95 %)"),
                               Patch(color=VERDICT_COLOURS[0], label=f"{y_name} better")],
                      loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1, fontsize=7, frameon=False)
        self.mean_axis = self.figure.add_axes((len(pairs) * width + 0.07 * width, 0.12, 1.2 * width, 0.75))
        self.mean_axis.set_xticks(list(n_anchors))
        self.mean_axis.set_xlabel("number of anchors N [-]", fontsize=8)
        self.mean_axis.set_ylabel("mean localization error ‖ε‖ [m]", fontsize=8)
        self.mean_axis.grid(alpha=0.3)
        self.mean_axis.tick_params(labelsize=8)
        self.mean_axis.set_title(f"({chr(97 + len(pairs))}) mean error; bars ± U = {COVERAGE_FACTOR:g}·s/√n, "
                                 f"bands ± {COVERAGE_FACTOR:g}·s", fontsize=9, y=TITLE_Y)
        self.title = self.figure.suptitle("", fontsize=10)
        self._drawn: list[Any] = []
        # per file only the verdict cells, the spines over them, panel (b) and the title change:
        # the maps' ticks, labels, titles and legends are drawn once
        spines = [spine for mesh in self.meshes for spine in mesh.axes.spines.values()]
        self.backdrop = Backdrop(self.figure, [*self.meshes, *spines, self.mean_axis, self.title])

    def draw(self, maps: Sequence[pd.DataFrame], mean: pd.DataFrame, title: str) -> Figure:
        """Show one context's map data (:func:`comparison_map_data`, one per pair) and mean data."""
        for mesh, data in zip(self.meshes, maps):
            mesh.set_array(verdict_grid(data)[2].ravel())
        _draw_mean_lines(self.mean_axis, mean, self.by, self._drawn)
        self.title.set_text(title)
        return self.figure

    def save(self, maps: Sequence[pd.DataFrame], mean: pd.DataFrame, title: str, path: Path) -> Path:
        """:meth:`draw` and write the PNG, drawing over the backdrop the parts that change; returns ``path``."""
        self.draw(maps, mean, title)
        return self.backdrop.save(path)


def _draw_mean_lines(ax: Any, data: pd.DataFrame, by: str, drawn: list[Any]) -> None:
    """Replace the lines of a mean-error axis: mean ± U bars and ± k·s bands, one colour per value of ``by``."""
    for artist in drawn:
        artist.remove()
    drawn.clear()
    groups = list(dict.fromkeys(data[by]))
    colours = matplotlib.colormaps["tab10"].colors
    for i, value in enumerate(groups):
        part = data[data[by] == value]
        colour = colours[i % len(colours)]
        n, mean = part["n_anchors"].to_numpy(float), part["mean_error"].to_numpy()
        spread = part["expanded_spread"].to_numpy()
        drawn.append(ax.fill_between(n, np.maximum(mean - spread, 0.0), mean + spread, color=colour, alpha=0.12, linewidth=0))
        offset = (i - 0.5 * (len(groups) - 1)) * 0.08
        drawn.append(ax.errorbar(n + offset, mean, yerr=part["expanded_uncertainty"].to_numpy(), color=colour, marker="o",
                                 markersize=4, capsize=3, linewidth=1.2, label=value_text(by, value)))
    ax.relim()
    ax.autoscale_view()
    ax.set_ylim(bottom=0)
    drawn.append(ax.legend(fontsize=7, loc="upper right"))


def plot_mean_error_panels(panels: Sequence[tuple[str, pd.DataFrame]], by: str, title: str) -> Figure:
    """Mean error ± U against N, a line per value of ``by``, a panel per context (shared y axis)."""
    fig = Figure(figsize=(4.6 * len(panels) + 0.6, 4.2))
    width = 0.9 / len(panels)
    first = None
    for i, (name, data) in enumerate(panels):
        ax = fig.add_axes((0.08 + i * width, 0.13, 0.84 * width, 0.7), sharey=first)
        first = first or ax
        ax.set_xticks(sorted(data["n_anchors"].unique()))
        ax.set_xlabel("number of anchors N [-]", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=8)
        ax.set_title(name, fontsize=9, y=TITLE_Y)
        _draw_mean_lines(ax, data, by, [])
    first.set_ylabel("mean localization error ‖ε‖ [m]", fontsize=8)
    fig.suptitle(f"{title}\nbars: ± U = {COVERAGE_FACTOR:g}·s/√n (mean over the tag points); "
                 f"bands: ± {COVERAGE_FACTOR:g}·s (single tag points)", fontsize=9)
    return fig


def plot_cdf_maps(grid: Sequence[tuple[str, Sequence[tuple[str, pd.DataFrame]]]], coverage: float, title: str) -> Figure:
    """CDF maps (Figs. 16–17): N across, threshold up, colour F [%]; a white line where F = coverage.

    Parameters
    ----------
    grid : sequence of (row title, sequence of (panel title, :func:`cdf_map_data`))
        One row of panels per arrangement, one panel per context; every panel has the same N
        and thresholds, so only the outer panels carry tick labels.
    coverage : float
        Required F [-], outlined by the white line.
    title : str
    """
    n_rows, n_columns = len(grid), max(len(panels) for _, panels in grid)
    inches = (3.0 * n_columns + 2.0, 2.6 * n_rows + 0.8)
    fig = Figure(figsize=inches)
    # margins in inches: tick labels and row titles left, the colour bar and its label right
    left, right, bottom, top = 1.0 / inches[0], 1.0 - 1.0 / inches[0], 0.5 / inches[1], 1.0 - 0.45 / inches[1]
    width, height = (right - left) / n_columns, (top - bottom) / n_rows
    mesh = None
    for row, (row_title, panels) in enumerate(grid):
        for column, (name, data) in enumerate(panels):
            n_anchors, thresholds, fraction = cdf_map_matrix(data)
            ax = fig.add_axes((left + column * width, bottom + (n_rows - 1 - row) * height, 0.9 * width, 0.8 * height))
            mesh = ax.pcolormesh(np.arange(len(n_anchors) + 1) - 0.5, np.arange(len(thresholds) + 1) - 0.5,
                                 100.0 * fraction, cmap="viridis", vmin=0.0, vmax=100.0)
            if min(fraction.shape) >= 2 and np.nanmin(fraction) < coverage <= np.nanmax(fraction):
                ax.contour(np.arange(len(n_anchors)), np.arange(len(thresholds)), fraction, levels=[coverage],
                           colors="white", linewidths=1.2)
            ax.set_xticks(np.arange(len(n_anchors)), [str(n) for n in n_anchors] if row == n_rows - 1 else [], fontsize=7)
            ax.set_yticks(np.arange(len(thresholds)), [f"{t:g}" for t in thresholds] if column == 0 else [], fontsize=7)
            if row == n_rows - 1:
                ax.set_xlabel("number of anchors N [-]", fontsize=8)
            if column == 0:
                ax.set_ylabel(f"{row_title}\nε_th [m]", fontsize=8)
            ax.set_title(f"{row_title}, {name}" if n_rows > 1 else name, fontsize=8, y=TITLE_Y)
    if mesh is not None:
        bar = fig.colorbar(mesh, cax=fig.add_axes((right + 0.15 / inches[0], 0.2, 0.15 / inches[0], 0.6)))
        bar.set_label("F(ε_th) [%]", fontsize=8)
    fig.suptitle(f"{title} (white line: F = {100 * coverage:g} %)", fontsize=10)
    return fig


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG at :data:`DPI`; returns ``path``."""
    return save_png(fig, path)  # fixed axes positions: no tight bounding box, which would draw twice
