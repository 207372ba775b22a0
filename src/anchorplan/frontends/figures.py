"""Figures of a design run (matplotlib, Agg): fit to paste into a report.

Each function takes a :class:`~anchorplan.DesignResult` and returns a ``matplotlib`` Figure;
:func:`save_design_figures` writes them all as PNG.

Every figure is laid out once, by hand: axes at fixed positions in inches, with margins sized
for their tick labels, axis labels and titles (as the comparison and heat-map figures are), so
the figure is drawn once when it is saved. ``tight_layout`` and a tight bounding box each laid
the text out once more (three passes in all, text being ≈ 40 % of the drawing).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from anchorplan.analysis import (  # noqa: E402
    coverage_curves,
    ecdf_curves,
    reported_thresholds,
    slug,
    variant_label,
    varying_columns,
)
from anchorplan.frontends._png import DPI, TITLE_Y, Backdrop, _canvas, encode_png, render, save_png  # noqa: E402,F401  (DPI: its historical home)
from anchorplan.pipeline._result import DesignResult, threshold_label  # noqa: E402


def _place(fig: Figure, ax: Any, left: float, bottom: float, width: float, height: float) -> None:
    """Put ``ax`` at (``left``, ``bottom``) with size (``width``, ``height``), all in inches from the
    figure's lower left corner (the figure keeps its size)."""
    inches_x, inches_y = fig.get_size_inches()
    ax.set_position((left / inches_x, bottom / inches_y, width / inches_x, height / inches_y))


def _axes_row(fig: Figure, n: int, left: float, bottom: float, width: float, height: float, gap: float,
              shared: bool = False) -> list[Any]:
    """``n`` axes side by side, each ``width`` × ``height`` inches, ``gap`` inches apart, the first at
    (``left``, ``bottom``) inches; ``shared``: every axes shares the first one's x and y axis."""
    axes: list[Any] = []
    for i in range(n):
        first = axes[0] if shared and axes else None
        ax = fig.add_axes((0, 0, 1, 1), sharex=first, sharey=first)
        _place(fig, ax, left + i * (width + gap), bottom, width, height)
        axes.append(ax)
    return axes


def _renderer(fig: Figure) -> Any:
    """The Agg renderer ``fig`` is drawn with at the PNG resolution (the one :func:`save_png` uses)."""
    return _canvas(fig).get_renderer()


def _fit_width(fig: Figure, texts: Sequence[Any], margin: float = 0.05) -> bool:
    """Widen ``fig`` so that each of ``texts`` (titles, centred on the figure or on an axes) lies
    ``margin`` inches inside it; everything moves right by half the added width, so what was
    centred stays centred. Each text is laid out once (a long scenario name, say). Returns
    whether the figure was widened."""
    renderer = _renderer(fig)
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
        _place(fig, ax, box.x0 * width + shift, box.y0 * height, box.width * width, box.height * height)
    for legend in fig.legends:  # anchored in inches (see plot_ecdf_curves)
        anchor = legend.get_bbox_to_anchor().transformed(fig.dpi_scale_trans.inverted())
        legend.set_bbox_to_anchor((anchor.x0 + shift, anchor.y0), transform=fig.dpi_scale_trans)
    return True


def cdf_thresholds(result: DesignResult) -> list[float]:
    """The thresholds [m] the run reported F at, ascending."""
    return reported_thresholds(result.scenario.target)


def plot_ecdf_curves(result: DesignResult) -> Figure:
    """Empirical CDF of the localization error of every combination, one panel per device
    (numbers: :func:`anchorplan.analysis.ecdf_curves`)."""
    table = result.combinations
    devices = list(dict.fromkeys(table["device"]))
    # inches: panels 5.0 × 3.0 with 0.25 between them (the inner y tick labels hidden), left the
    # y label and tick labels, below the x label, above a panel title and the figure title
    left, bottom, width, height, gap, top = 0.75, 0.55, 5.0, 3.0, 0.25, 0.85
    fig = Figure(figsize=(left + len(devices) * (width + gap), bottom + height + top), dpi=DPI)
    axes = [_axes_row(fig, len(devices), left, bottom, width, height, gap, shared=True)]
    for ax in axes[0][1:]:
        ax.tick_params(labelleft=False)
    others = varying_columns(table, ["arrangement", "solver", "repeats", "fusion"])
    labels = variant_label(table, others)
    counts = sorted(table["n_anchors"].unique())
    colours = matplotlib.colormaps["viridis"](np.linspace(0, 0.9, len(counts)))
    styles = ["-", "--", ":", "-."]
    variants = list(dict.fromkeys(labels))
    curves = ecdf_curves(result.errors)
    by_combination = dict(list(curves.groupby("combination", sort=False)))
    for ax, device in zip(axes[0], devices):
        for index, row in table[table["device"] == device].iterrows():
            curve = by_combination.get(row["combination"])
            if curve is None:
                continue
            ax.step(curve["error"], curve["F"], where="post",
                    color=colours[counts.index(row["n_anchors"])],
                    linestyle=styles[variants.index(labels[index]) % len(styles)], linewidth=1.2,
                    label=f"N={row['n_anchors']}" + (f" ({labels[index]})" if others else ""))
        for threshold in result.scenario.target.error_thresholds:
            ax.axvline(threshold, color="grey", linewidth=0.8, linestyle=":")
        ax.axhline(result.scenario.target.coverage, color="red", linewidth=0.8, linestyle=":")
        ax.set_xlabel("localization error ‖ε‖ [m]")
        ax.set_title(str(device), y=TITLE_Y)
        ax.grid(alpha=0.3)
        ax.set_xlim(left=0)
    axes[0][0].set_ylabel("F(ε) [-]")
    handles, names = axes[0][-1].get_legend_handles_labels()
    # the legend right of the panels, anchored in inches; the figure is widened to hold it
    right = left + len(devices) * (width + gap) - gap + 0.15
    legend = fig.legend(handles[: min(len(handles), 24)], names[:24], loc="center left", fontsize=7,
                        bbox_to_anchor=(right, bottom + height / 2), bbox_transform=fig.dpi_scale_trans)
    fig.set_size_inches(right + legend.get_window_extent(_renderer(fig)).width / DPI + 0.1, fig.get_figheight())
    for i, ax in enumerate(axes[0]):
        _place(fig, ax, left + i * (width + gap), bottom, width, height)
    title = fig.suptitle(f"{result.scenario.name}: empirical CDF of the localization error",
                         y=1 - 0.12 / fig.get_figheight(), va="top")
    _fit_width(fig, [title])
    return fig


def plot_coverage_vs_anchors(result: DesignResult, threshold: float | None = None) -> Figure:
    """F(ε_th) with its confidence limits against the number of anchors, a line per variant
    (numbers: :func:`anchorplan.analysis.coverage_curves`)."""
    threshold = result.scenario.target.error_thresholds[0] if threshold is None else threshold
    table = result.combinations
    curves = coverage_curves(table, threshold)
    fig = Figure(figsize=(6.5, 4.2), dpi=DPI)
    ax = fig.add_axes((0, 0, 1, 1))
    _place(fig, ax, 0.75, 0.55, 6.5 - 0.75 - 0.15, 4.2 - 0.55 - 0.35)  # inches: tick and axis labels, title
    groups = list(curves.groupby("variant", sort=False))
    for i, (name, part) in enumerate(groups):
        offset = (i - 0.5 * (len(groups) - 1)) * 0.06
        f = 100 * part["F"]
        ax.errorbar(part["n_anchors"] + offset, f, yerr=[f - 100 * part["F_low"], 100 * part["F_up"] - f],
                    marker="o", capsize=3, linewidth=1.2, label=name)
    ax.axhline(100 * result.scenario.target.coverage, color="red", linestyle=":", linewidth=1, label="required coverage")
    best = result.best
    ax.plot([best.n_anchors], [100 * best.fraction], marker="*", markersize=16, color="gold",
            markeredgecolor="black", linestyle="none", label="recommended", zorder=5)
    ax.set_xlabel("number of anchors N [-]")
    ax.set_ylabel(f"F({threshold:g} m) [%]")
    title = ax.set_title(f"{result.scenario.name}: share of tag points within {threshold:g} m "
                         f"({100 * result.scenario.target.confidence:g} % limits)", y=TITLE_Y)
    ax.set_ylim(-2, 102)
    ax.set_xticks(sorted(table["n_anchors"].unique()))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    _fit_width(fig, [title])
    return fig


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


def plot_layouts(result: DesignResult, arrangement: str, layouts: dict[int, np.ndarray] | None = None) -> Figure:
    """The anchors of one arrangement for every N (like paper Figs. 11–12), in 2-D.

    Left: the four walls unrolled side by side (distance along the walls against height), one
    strip per N, anchors numbered in the order the strategy lists them. Right: top view of
    the largest N with the tag points. Anchors off the walls appear in the top view only.
    ``layouts`` ({N: anchors}) defaults to the fixed arrangement's layouts in ``result``.
    """
    if layouts is None:
        layouts = {n: a for (name, n), a in result.layouts.items() if name == arrangement}
    return LayoutFigure(result.scenario, result.tag_positions, sorted(layouts)).draw(arrangement, layouts)


class LayoutFigure:
    """The layout figure (:func:`plot_layouts`) of one room and one list of N, drawn for one
    arrangement after another: the strips, their labels, the walls' names, the tag points and
    the axes are made once, and drawn once (:class:`~anchorplan.frontends._png.Backdrop`);
    each :meth:`draw` adds the anchors, their numbers and the titles.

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
        _place(fig, walls, 0.65, 0.55, 7.5, inches[1] - 1.05)
        _place(fig, top, 9.6, 0.55, 2.25, inches[1] - 1.05)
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
        self.widened = _fit_width(self.figure, [self.title]) or self.widened
        return self.figure

    def png(self, arrangement: str, layouts: dict[int, np.ndarray]) -> bytes:
        """:meth:`draw` and encode the PNG, over the backdrop unless a long title widened the figure."""
        self.draw(arrangement, layouts)
        return encode_png(render(self.figure) if self.widened else self.backdrop.render(), DPI)


def save_design_figures(result: DesignResult, folder: str | Path) -> list[Path]:
    """Write every design figure into ``folder`` as PNG; returns the paths.

    A layout figure drawn before the results existed (:func:`prepare_layout_figures`, in the
    warm writer while the command simulates) is written as drawn then, when it shows the same.
    """
    folder = Path(folder)
    written = []

    def save(fig: Figure, name: str) -> None:
        written.append(save_png(fig, folder / name))

    save(plot_ecdf_curves(result), "ecdf_curves.png")
    for threshold in result.scenario.target.error_thresholds:
        save(plot_coverage_vs_anchors(result, threshold), f"coverage_vs_anchors_{threshold_label(threshold)}m.png")
    layout: LayoutFigure | None = None
    for title, layouts in arrangement_layouts(result):
        path = folder / f"layout_{slug(title)}.png"
        drawn = _PREPARED_LAYOUTS.pop(_layout_key(result.scenario, result.tag_positions, title, layouts), None)
        if drawn is None:
            if layout is None or layout.counts != sorted(layouts) or layout.widened:
                layout = LayoutFigure(result.scenario, result.tag_positions, sorted(layouts))
            drawn = layout.png(title, layouts)
        path.write_bytes(drawn)
        written.append(path)
    if result.placement_search is not None:
        save(plot_screen_against_simulation(result), "placement_screen.png")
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
    :func:`save_design_figures` then writes them as drawn. Each is drawn as
    :func:`save_design_figures` would draw it and kept by every input of the drawing, so a
    run whose layouts or tag points came out otherwise (a seeded strategy, another seed)
    finds none of them and draws its own.
    """
    from anchorplan.pipeline._layouts import anchor_layouts, tag_positions

    tags = tag_positions(scenario)
    layout: LayoutFigure | None = None
    for title, layouts in layout_figures(anchor_layouts(scenario), {}, len(scenario.simulation.repeats) > 1):
        if layout is None or layout.counts != sorted(layouts) or layout.widened:
            layout = LayoutFigure(scenario, tags, sorted(layouts))
        _PREPARED_LAYOUTS[_layout_key(scenario, tags, title, layouts)] = layout.png(title, layouts)


def plot_screen_against_simulation(result: DesignResult) -> Figure:
    """Screened (predicted) against simulated F(ε_th) of every confirmed finalist, per N.

    One panel per device (and repeats); each N a column of finalists, the kept one ringed.
    Points on the diagonal of the right panel mean the analytic screen predicted the
    Monte-Carlo F exactly.
    """
    table = result.placement_search
    threshold = result.scenario.target.error_thresholds[0]
    label = threshold_label(threshold)
    groups = list(table.groupby(["device", "repeats"], sort=False))
    # inches: each panel 3.45 × 2.6 with its own y label and tick labels left of it, titles above
    fig = Figure(figsize=(4.2 * (len(groups) + 1) + 0.15, 3.6), dpi=DPI)
    axes = [_axes_row(fig, len(groups) + 1, 0.75, 0.5, 3.45, 2.6, 0.75)]
    for ax, ((device, repeats), part) in zip(axes[0], groups):
        for column, marker, name in ((f"predicted_F_{label}", "o", "screen"), (f"F_{label}", "s", "Monte-Carlo")):
            ax.scatter(part["n_anchors"] + (0.12 if marker == "s" else -0.12), 100 * part[column], s=14,
                       marker=marker, alpha=0.7, label=name)
        kept = part[part["kept"]]
        ax.scatter(kept["n_anchors"] + 0.12, 100 * kept[f"F_{label}"], s=60, facecolors="none", edgecolors="k",
                   label="kept")
        ax.axhline(100 * result.scenario.target.coverage, color="0.5", linestyle="--", linewidth=0.8)
        ax.set_xlabel("number of anchors N")
        ax.set_ylabel(f"F({threshold:g} m) [%]")
        ax.set_title(f"{device}, {repeats} repeats", fontsize=9, y=TITLE_Y)
        ax.legend(fontsize=7)
    ax = axes[0][-1]
    ax.scatter(100 * table[f"predicted_F_{label}"], 100 * table[f"F_{label}"], s=10, alpha=0.6)
    ax.plot([0, 100], [0, 100], color="0.5", linewidth=0.8)
    agreement = result.screen_agreement()
    rho = agreement.get("spearman_mean_error", float("nan"))
    ax.set_xlabel(f"screened F({threshold:g} m) [%]")
    ax.set_ylabel(f"simulated F({threshold:g} m) [%]")
    ax.set_title(f"all finalists; Spearman ρ of mean error {rho:.2f}", fontsize=9, y=TITLE_Y)
    title = fig.suptitle(f"{result.scenario.name}: placement search, screen against Monte-Carlo", y=1 - 0.08 / 3.6,
                         va="top")
    _fit_width(fig, [title])
    return fig
