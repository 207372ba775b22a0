"""Comparison figures and files of a design run: the paper's Figs. 13–17 and Tables IV–V, for any scenario.

The numbers come from :mod:`anchorplan.analysis` (a *context* is one combination of values of
the varying variant columns other than the one being compared); this module draws and writes
them (the drawing, matplotlib, lives in :mod:`anchorplan.frontends._comparison_figures` and is
imported only when figures are asked for). :func:`write_comparisons` puts everything into ``<results>/comparisons/``, a CSV beside
every PNG with the numbers behind it:

- ``comparison[_<context>]``: Figs. 13–15 — (a) for every pair of arrangements (y: the one
  listed first in the scenario, x: the other) the verdict of
  :func:`~anchorplan.pipeline._paper_configurations.comparison_verdicts` for each pairing of
  x's N with y's N, (b) mean error ± U against N, one line per arrangement.
- ``mean-error_by-<column>``: the same as (b) across devices, solvers, … , a panel per context.
- ``cdf-maps``: F against N (x) and threshold (y), a row per arrangement, a panel per context —
  Figs. 16–17.
- ``table_F-<ε_th>m_<arrangement>`` (``.csv`` and ``.md``): F (F_low, F_up) [%] per N, a column
  per context — Tables IV–V.

U = k·s/√n is the expanded uncertainty of a mean error over n tag points (k =
:data:`~anchorplan.analysis.COVERAGE_FACTOR`); two mean errors are compatible when
E_n = |m₁ − m₂| / √(U₁² + U₂²) ≤ 1.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pandas as pd

from anchorplan.analysis import (  # noqa: F401  (re-exported: the tables' historical home)
    COVERAGE_FACTOR,
    VARIANT_COLUMNS,
    NO_VERDICT,
    cdf_map_data,
    cdf_map_matrix,
    cdf_panels,
    comparison_map_data,
    comparison_panels,
    context_label,
    context_suffix,
    format_fraction,
    fraction_table,
    fraction_table_markdown,
    fraction_tables,
    mean_error_data,
    mean_error_panels,
    reported_thresholds,
    slug,
    split_by,
    value_text,
    varying_columns,
    verdict_grid,
    verdict_names,
    with_context,
)
from anchorplan.analysis import is_paper_case_study
# imported with this module, not when the paper's case study is written: in a warm writer
# (frontends._warm_writer) that is while the command simulates, not after (it imports the
# pipeline's design module, ≈ 0.13 s of CPU)
from anchorplan.frontends._paper_report import paper_comparison_markdown
from anchorplan.pipeline._result import DesignResult, threshold_label


def result_thresholds(result: DesignResult) -> list[float]:
    """Every threshold [m] the run reported F at, ascending."""
    return reported_thresholds(result.scenario.target)


# --- writing ----------------------------------------------------------------------------------


def write_comparisons(result: DesignResult, folder: str | Path, figures: bool = True) -> list[Path]:
    """Write the comparison figures, the CSV behind each and the F tables into ``folder/comparisons/``.

    Files (``<context>``: the values of the varying columns other than the one compared):

    - ``comparison[_<context>].png``: Figs. 13–15, a comparison map per pair of arrangements and
      the mean error by arrangement; ``comparison[_<context>]_map_<x>-vs-<y>.csv`` and
      ``comparison[_<context>]_mean-error.csv`` beside it.
    - ``mean-error_by-<column>.png`` / ``.csv`` for each other varying column (device, solver, …),
      a panel per context.
    - ``cdf-maps.png`` / ``.csv``: Figs. 16–17, a row of panels per arrangement, a panel per context.
    - ``table_F-<ε_th>m_<arrangement>.csv`` / ``.md``: Tables IV–V, a column per context.

    When the run is the paper's case study (:func:`~anchorplan.analysis.is_paper_case_study`), also
    ``folder/paper-comparison.md``. ``figures=False`` writes everything but the PNG files. The two
    halves, :func:`write_comparison_maps` and :func:`write_comparison_panels`, write separate files
    (a design run draws them side by side).

    Returns
    -------
    list of Path
        The files written.
    """
    return write_comparison_maps(result, folder, figures) + write_comparison_panels(result, folder, figures)


def _outputs(folder: str | Path) -> tuple[Path, Path, list[Path], Callable[[pd.DataFrame, str], None]]:
    """``folder``, its ``comparisons`` subfolder (made), the list of files written and
    ``write_csv(data, stem)``: ``comparisons/<stem>.csv`` without the index, added to the list."""
    folder = Path(folder)
    out = folder / "comparisons"
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def write_csv(data: pd.DataFrame, stem: str) -> None:
        path = out / f"{stem}.csv"
        data.to_csv(path, index=False)
        written.append(path)

    return folder, out, written, write_csv


def write_comparison_maps(result: DesignResult, folder: str | Path, figures: bool = True) -> list[Path]:
    """The first half of :func:`write_comparisons`: ``comparison[_<context>].png`` and the CSVs behind
    them, and ``paper-comparison.md`` for the paper's case study; returns the files written."""
    folder, out, written, write_csv = _outputs(folder)
    table = result.combinations
    n_anchors = sorted(int(n) for n in table["n_anchors"].unique())
    if figures:
        from anchorplan.frontends._comparison_figures import ComparisonFigure

    panels = comparison_panels(table)
    comparison = ComparisonFigure([(x, y) for x, y, _ in panels[0].maps], n_anchors) if figures else None
    for panel in panels:
        context = panel.context
        stem = f"comparison{context_suffix(context)}"
        for x_name, y_name, data in panel.maps:
            write_csv(with_context(data.assign(better=verdict_names(data, x_name, y_name), x_arrangement=x_name,
                                               y_arrangement=y_name), context),
                      f"{stem}_map_{slug(x_name)}-vs-{slug(y_name)}")
        write_csv(with_context(panel.mean, context), f"{stem}_mean-error")
        if comparison is not None:
            title = f"{result.scenario.name}: arrangements compared" + (f", {context_label(context)}" if context else "")
            written.append(comparison.save([data for _, _, data in panel.maps], panel.mean, title, out / f"{stem}.png"))

    if is_paper_case_study(result.scenario):
        path = folder / "paper-comparison.md"
        path.write_text(paper_comparison_markdown(result), encoding="utf-8")
        written.append(path)
    return written


def write_comparison_panels(result: DesignResult, folder: str | Path, figures: bool = True) -> list[Path]:
    """The second half of :func:`write_comparisons`: ``mean-error_by-<column>``, the F tables and
    ``cdf-maps`` (PNG, CSV, Markdown); returns the files written."""
    folder, out, written, write_csv = _outputs(folder)
    table = result.combinations
    if figures:
        from anchorplan.frontends._comparison_figures import plot_cdf_maps, plot_mean_error_panels, save

    for by, groups in mean_error_panels(table):
        write_csv(pd.concat([with_context(data, context) for context, data in groups], ignore_index=True),
                  f"mean-error_by-{by}")
        if figures:
            named = [(context_label(context) or result.scenario.name, data) for context, data in groups]
            written.append(save(plot_mean_error_panels(named, by, f"{result.scenario.name}: mean error by {by}"),
                                 out / f"mean-error_by-{by}.png"))

    target = result.scenario.target
    cdf = cdf_panels(table, result_thresholds(result))
    tables = [fraction_tables(cdf, threshold) for threshold in target.error_thresholds]
    for per_arrangement in zip(*tables):  # files in the order arrangement, then threshold
        for threshold, (arrangement, labels, numbers) in zip(target.error_thresholds, per_arrangement):
            stem = f"table_F-{threshold_label(threshold)}m_{slug(arrangement)}"
            write_csv(numbers, stem)
            caption = (f"F (F_low, F_up) [%] at ε_th = {threshold:g} m, {arrangement} "
                       f"({100 * target.confidence:g} % limits, {target.confidence_limits})")
            path = out / f"{stem}.md"
            path.write_text(fraction_table_markdown(numbers, labels, caption), encoding="utf-8")
            written.append(path)
    write_csv(pd.concat([with_context(panel.data, panel.context).assign(arrangement=panel.arrangement) for panel in cdf],
                        ignore_index=True), "cdf-maps")
    if figures:
        grid = [(arrangement, [(panel.label, panel.data) for panel in cdf if panel.arrangement == arrangement])
                for arrangement in dict.fromkeys(panel.arrangement for panel in cdf)]
        written.append(save(plot_cdf_maps(grid, target.coverage, f"{result.scenario.name}: empirical CDF of the error"),
                             out / "cdf-maps.png"))
    return written


def __getattr__(name: str):
    # the figure classes' historical home; importing them here would load matplotlib for every run
    if name in {"ComparisonFigure", "plot_mean_error_panels", "plot_cdf_maps", "VERDICT_COLOURS", "DPI"}:
        from anchorplan.frontends import _comparison_figures

        return getattr(_comparison_figures, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
