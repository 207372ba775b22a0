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

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from anchorplan.analysis import (  # noqa: E402
    coverage_curves,
    ecdf_curves,
    reported_thresholds,
    variant_label,
    varying_columns,
)
from anchorplan.frontends._inches import axes_row, figure_renderer, fit_width, place  # noqa: E402
from anchorplan.frontends._layout_figures import LayoutFigure, write_layout_figures  # noqa: E402
from anchorplan.frontends._png import DPI, TITLE_Y, save_png  # noqa: E402,F401  (DPI: its historical home)
from anchorplan.pipeline._result import DesignResult, threshold_label  # noqa: E402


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
    axes = [axes_row(fig, len(devices), left, bottom, width, height, gap, shared=True)]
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
    fig.set_size_inches(right + legend.get_window_extent(figure_renderer(fig)).width / DPI + 0.1, fig.get_figheight())
    for i, ax in enumerate(axes[0]):
        place(fig, ax, left + i * (width + gap), bottom, width, height)
    title = fig.suptitle(f"{result.scenario.name}: empirical CDF of the localization error",
                         y=1 - 0.12 / fig.get_figheight(), va="top")
    fit_width(fig, [title])
    return fig


def plot_coverage_vs_anchors(result: DesignResult, threshold: float | None = None) -> Figure:
    """F(ε_th) with its confidence limits against the number of anchors, a line per variant
    (numbers: :func:`anchorplan.analysis.coverage_curves`)."""
    threshold = result.scenario.target.error_thresholds[0] if threshold is None else threshold
    table = result.combinations
    curves = coverage_curves(table, threshold)
    fig = Figure(figsize=(6.5, 4.2), dpi=DPI)
    ax = fig.add_axes((0, 0, 1, 1))
    place(fig, ax, 0.75, 0.55, 6.5 - 0.75 - 0.15, 4.2 - 0.55 - 0.35)  # inches: tick and axis labels, title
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
    fit_width(fig, [title])
    return fig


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


def save_design_figures(result: DesignResult, folder: str | Path) -> list[Path]:
    """Write every design figure into ``folder`` as PNG; returns the paths.

    The layout figures are :func:`anchorplan.frontends._layout_figures.write_layout_figures`'s
    (drawn while the command simulates, where the warm writer could).
    """
    folder = Path(folder)
    written = []

    def save(fig: Figure, name: str) -> None:
        written.append(save_png(fig, folder / name))

    save(plot_ecdf_curves(result), "ecdf_curves.png")
    for threshold in result.scenario.target.error_thresholds:
        save(plot_coverage_vs_anchors(result, threshold), f"coverage_vs_anchors_{threshold_label(threshold)}m.png")
    written += write_layout_figures(result, folder)
    if result.placement_search is not None:
        save(plot_screen_against_simulation(result), "placement_screen.png")
    return written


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
    axes = [axes_row(fig, len(groups) + 1, 0.75, 0.5, 3.45, 2.6, 0.75)]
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
    fit_width(fig, [title])
    return fig
