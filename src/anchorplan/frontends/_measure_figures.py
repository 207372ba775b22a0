"""Figures of ``anchorplan calibrate`` and ``anchorplan validate`` (matplotlib, Agg, 150 dpi).

Colours follow the paper: measured in blue, simulated in red.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from anchorplan.calibration import CalibrationResult, SampleSizeStudy  # noqa: E402
from anchorplan.frontends._png import DPI, save_png  # noqa: E402,F401  (DPI: its historical home)
from anchorplan.validation import ValidationResult  # noqa: E402

MEASURED = "tab:blue"
SIMULATED = "tab:red"
TRUTH = "0.3"
MAX_SCATTER = 20000
"""Most single ranges drawn per panel; beyond, an even subsample (the fit uses them all)."""


def _save(figure: plt.Figure, path: str | Path) -> Path:
    path = save_png(figure, path, tight=True)
    plt.close(figure)
    return path


def _even_subsample(n: int) -> np.ndarray:
    return np.arange(n) if n <= MAX_SCATTER else np.linspace(0, n - 1, MAX_SCATTER).astype(int)


def calibration_figure(result: CalibrationResult, path: str | Path) -> Path:
    """Range error against true distance, fitted bias line (with band), ±σ and ±A, per condition."""
    conditions = list(result.fits)
    figure, axes = plt.subplots(1, len(conditions), figsize=(6.4 * len(conditions), 4.6), squeeze=False, sharey=True)
    data = result.measurements
    for ax, condition in zip(axes[0], conditions):
        fit = result.fits[condition]
        mask = data.condition == condition
        distance, error = data.true_distance[mask], data.error[mask]
        keep = fit.outliers.keep
        shown = _even_subsample(int(keep.sum()))
        ax.scatter(distance[keep][shown], error[keep][shown], s=3, alpha=0.15, color=MEASURED, lw=0, rasterized=True,
                   label=f"measured ranges ({fit.n_ranges})")
        if (~keep).any():
            ax.scatter(distance[~keep], error[~keep], s=14, marker="x", color="k", lw=0.8,
                       label=f"outliers dropped ({fit.outliers.n_dropped})")
        groups = result.groups[mask][keep]
        _, compact = np.unique(groups, return_inverse=True)
        counts = np.bincount(compact.ravel())
        means = np.bincount(compact.ravel(), weights=error[keep]) / counts
        where = np.bincount(compact.ravel(), weights=distance[keep]) / counts
        ax.plot(where, means, "o", ms=3, color="navy", label=f"point means ({fit.n_points})")
        grid = np.linspace(0.0, max(fit.distance_span[1], fit.bin_edges[-1]), 300)
        line, band = fit.bias_at(grid), fit.bias_band(grid)
        ax.plot(grid, line, color=SIMULATED, lw=1.6,
                label=f"bias {fit.bias_offset.value * 100:+.1f} cm {fit.bias_scale.value * 100:+.2f} cm/m × d")
        ax.fill_between(grid, line - band, line + band, color=SIMULATED, alpha=0.25, lw=0,
                        label=f"{fit.confidence:.0%} band of the bias line")
        sigma = np.array([b.sigma.value for b in fit.sigma_bins])
        index = np.clip(np.searchsorted(np.asarray(fit.bin_edges), grid, side="right") - 1, 0, sigma.size - 1)
        ax.plot(grid, line + sigma[index], color="darkorange", lw=1.0, drawstyle="steps-post", label="bias ± σ (per bin)")
        ax.plot(grid, line - sigma[index], color="darkorange", lw=1.0, drawstyle="steps-post")
        ax.plot(grid, line + fit.accuracy.value, "--", color="purple", lw=0.9, label=f"bias ± A (A = {fit.accuracy.value * 100:.1f} cm)")
        ax.plot(grid, line - fit.accuracy.value, "--", color="purple", lw=0.9)
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.set_xlabel("true distance d [m]")
        ax.set_title(f"{result.device_name(condition)}" + (f" — {condition}" if result.has_conditions else ""))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        low, high = np.percentile(error[keep], [0.5, 99.5])
        pad = 0.3 * (high - low)
        ax.set_ylim(low - pad, high + pad)
    axes[0, 0].set_ylabel("range error, measured − true [m]")
    figure.suptitle("Calibration: measured range error against distance")
    return _save(figure, path)


def sample_size_figure(study: SampleSizeStudy, path: str | Path) -> Path:
    """Fitted σ and A (median, 5–95 %) and the share of subsets within tolerance, against N."""
    conditions = list(study.reference.fits)
    figure, axes = plt.subplots(len(conditions), 3, figsize=(14, 3.6 * len(conditions)), squeeze=False)
    for row, condition in zip(axes, conditions):
        rows = sorted((r for r in study.rows if r.condition == condition), key=lambda r: r.n_ranges)
        sizes = np.array([r.n_ranges for r in rows])
        reference = study.reference.fits[condition]
        pooled = np.sqrt(np.sum([b.dof * b.sigma.value**2 for b in reference.sigma_bins]) / np.sum([b.dof for b in reference.sigma_bins]))
        for ax, name, ref, label in (
            (row[0], "sigma", pooled, "σ, pooled over bins [m]"),
            (row[1], "accuracy", reference.accuracy.value, "accuracy A [m]"),
        ):
            median = np.array([r.spreads[name].median for r in rows])
            low = np.array([r.spreads[name].low for r in rows])
            high = np.array([r.spreads[name].high for r in rows])
            ax.fill_between(sizes, low, high, color=MEASURED, alpha=0.25, lw=0, label="5–95 % of subsets")
            ax.plot(sizes, median, "o-", color=MEASURED, ms=3, label="median of subsets")
            ax.axhline(ref, color="k", lw=1.0, label="full-data fit")
            ax.axhspan(ref * (1 - study.tolerance), ref * (1 + study.tolerance), color="0.85", zorder=0,
                       label=f"±{study.tolerance:.0%}")
            ax.set_xscale("log")
            ax.set_xlabel("ranges per subset N [-]")
            ax.set_ylabel(label)
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
            ax.set_title(f"{condition}: {label.split(' [')[0]}" if study.reference.has_conditions else label.split(" [")[0])
        ax = row[2]
        for criterion, colour in (("sigma", "tab:green"), ("sigma_pooled", "olive"), ("accuracy", "purple"), ("bias", SIMULATED)):
            ax.plot(sizes, [100 * r.within[criterion] for r in rows], "o-", ms=3, color=colour,
                    label={"sigma": "σ, every bin", "sigma_pooled": "σ, pooled", "accuracy": "A", "bias": "bias line"}[criterion])
        ax.axhline(100 * study.coverage, color="k", ls="--", lw=0.9, label=f"{study.coverage:.0%} required")
        ax.set_xscale("log")
        ax.set_ylim(-3, 103)
        ax.set_xlabel("ranges per subset N [-]")
        ax.set_ylabel("subsets within tolerance [%]")
        ax.set_title("σ ±%d %%, A ±%d %%, bias ±%.0f cm" % (100 * study.tolerance, 100 * study.tolerance, 100 * study.bias_tolerance))
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    figure.suptitle(f"How few measurements are enough ({study.n_subsets} random subsets per N, "
                    f"{study.repeats_per_point} consecutive ranges per point)")
    figure.tight_layout()
    return _save(figure, path)


def _error_bars(ax: plt.Axes, comparisons, k: float) -> None:
    names = [c.name for c in comparisons]
    x = np.arange(len(names))
    measured = [c.measured for c in comparisons]
    if any(m is not None for m in measured):
        ax.errorbar(x - 0.12, [m.mean for m in measured], yerr=[m.uncertainty for m in measured], fmt="o",
                    color=MEASURED, capsize=4, label=f"measured: mean ± {k:g}·s/√n")
    ax.errorbar(x + 0.12, [c.simulated.mean for c in comparisons], yerr=[c.simulated.uncertainty for c in comparisons],
                fmt="s", color=SIMULATED, capsize=4, label=f"simulated: mean ± {k:g}·spread of experiment means")
    for xi, c in zip(x, comparisons):
        if c.compatible is False:
            ax.annotate("✗", (xi, 0), xycoords=("data", "axes fraction"), xytext=(0, 4), textcoords="offset points",
                        ha="center", color="k")
    ax.set_xticks(x, names)
    ax.set_ylabel("mean localization error [m]")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    ax.set_ylim(bottom=0)


def static_figure(result: ValidationResult, path: str | Path) -> Path:
    """Fig. 6: mean error per tag point, measured and simulated, with expanded uncertainties."""
    assert result.static is not None
    k = result.experiment.comparison.coverage_factor
    figure, ax = plt.subplots(figsize=(8, 4.5))
    _error_bars(ax, result.static.points, k)
    ax.set_xlabel("tag point")
    verdict = "" if result.is_prediction else " (✗: incompatible, E_n > 1)"
    ax.set_title(f"{result.experiment.name}: static localization error per point{verdict}")
    return _save(figure, path)


def waypoints_figure(result: ValidationResult, path: str | Path) -> Path:
    """Fig. 9: mean error per waypoint, measured and simulated."""
    assert result.dynamic is not None
    k = result.experiment.comparison.coverage_factor
    figure, ax = plt.subplots(figsize=(max(5.0, 1.3 * len(result.dynamic.waypoints) + 2), 4.5))
    _error_bars(ax, result.dynamic.waypoints, k)
    ax.set_xlabel("waypoint")
    ax.set_title(f"{result.experiment.name}: localization error at the waypoints")
    return _save(figure, path)


def paths_figure(result: ValidationResult, path: str | Path) -> Path:
    """Fig. 8: cross-track against along-track per path, line fits with confidence bands.

    The bands are ``LineFit.band``: widened by the AR(1) effective sample size of each fit's residuals.
    """
    assert result.dynamic is not None
    dynamic = result.dynamic
    n = len(dynamic.paths)
    columns = min(4, n)
    rows = math.ceil(n / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4.2 * columns, 3.3 * rows), squeeze=False)
    points = dynamic.path_points
    level = result.experiment.comparison.path_confidence
    for ax, comparison in zip(axes.ravel(), dynamic.paths):
        mine = points[points["path"] == comparison.name]
        grid = np.linspace(0.0, comparison.length, 200)
        for source, colour, fit in (("measured", MEASURED, comparison.measured), ("simulated", SIMULATED, comparison.simulated)):
            chosen = mine[mine["source"] == source]
            if chosen.empty or fit is None:
                continue
            ax.plot(chosen["along_track"], chosen["cross_track"], ".", ms=2, color=colour, alpha=0.35)
            span = grid[(grid >= fit.s_min) & (grid <= fit.s_max)]
            line, band = fit.predict(span), fit.band(span)
            ax.plot(span, line, color=colour, lw=1.4, label=f"{source} fit")
            ax.fill_between(span, line - band, line + band, color=colour, alpha=0.3, lw=0)
        truth = mine[mine["source"] == "truth"]
        if not truth.empty:
            ax.plot(truth["along_track"], truth["cross_track"], "-", color=TRUTH, lw=0.8, label="true path")
        verdict = "" if comparison.compatible is None else (
            f" — {'compatible' if comparison.compatible else 'incompatible'} (max E_n {comparison.max_normalized_error:.2f})"
        )
        ax.set_title(f"{comparison.name}{verdict}", fontsize=9)
        ax.set_xlabel("along-track s [m]")
        ax.set_ylabel("cross-track c [m]")
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    axes[0, 0].legend(fontsize=7)
    figure.suptitle(f"{result.experiment.name}: path line fits with {level:.0%} bands (widened for AR(1) residuals)")
    figure.tight_layout()
    return _save(figure, path)


def errors_time_figure(result: ValidationResult, path: str | Path) -> Path:
    """Localization error of every epoch against time, measured and simulated."""
    assert result.dynamic is not None
    epochs = result.dynamic.epochs
    figure, ax = plt.subplots(figsize=(10, 3.8))
    if "measured_error" in epochs:
        ax.plot(epochs["time"], epochs["measured_error"], ".", ms=2, color=MEASURED,
                label=f"measured (mean {result.dynamic.measured.mean:.2f} m)")
    ax.plot(epochs["time"], epochs["simulated_error"], ".", ms=2, color=SIMULATED,
            label=f"simulated (mean {result.dynamic.simulated.mean:.2f} m)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(("horizontal " if result.experiment.planar else "") + "localization error [m]")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, markerscale=4)
    ax.set_title(f"{result.experiment.name}: localization error along the run")
    return _save(figure, path)


def trajectory_figure(result: ValidationResult, path: str | Path) -> Path:
    """Plan view: anchors, true route, measured and simulated positions, waypoints."""
    assert result.dynamic is not None
    epochs = result.dynamic.epochs
    figure, ax = plt.subplots(figsize=(8, 6))
    if "measured_x" in epochs:
        ax.plot(epochs["measured_x"], epochs["measured_y"], ".", ms=2, color=MEASURED, alpha=0.5, label="measured")
    ax.plot(epochs["simulated_x"], epochs["simulated_y"], ".", ms=2, color=SIMULATED, alpha=0.5, label="simulated")
    ax.plot(epochs["true_x"], epochs["true_y"], "-", color=TRUTH, lw=0.8, label="true")
    anchors = np.array(list(result.experiment.anchors.values()))
    ax.plot(anchors[:, 0], anchors[:, 1], "^", color="k", ms=7, label="anchors")
    for name, waypoint in (result.experiment.dynamic.waypoints.items() if result.experiment.dynamic else []):
        ax.annotate(name, (waypoint.x, waypoint.y), fontsize=8, xytext=(3, 3), textcoords="offset points")
        ax.plot(waypoint.x, waypoint.y, "o", mfc="none", color="k", ms=8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, markerscale=3)
    ax.set_title(f"{result.experiment.name}: plan view")
    return _save(figure, path)


def validation_figures(result: ValidationResult, folder: str | Path) -> list[Path]:
    """Every figure of a validation, written into ``folder``."""
    folder = Path(folder)
    written = []
    if result.static is not None:
        written.append(static_figure(result, folder / "static_errors.png"))
    if result.dynamic is not None:
        if result.dynamic.paths:
            written.append(paths_figure(result, folder / "paths.png"))
        if result.dynamic.waypoints:
            written.append(waypoints_figure(result, folder / "waypoints.png"))
        written.append(errors_time_figure(result, folder / "errors_vs_time.png"))
        written.append(trajectory_figure(result, folder / "trajectory.png"))
    return written
