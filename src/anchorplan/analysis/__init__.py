"""Analysis layer: pure functions, DataFrames in, DataFrames out, for every table behind a figure.

The PNG figures, the CSV and Markdown files and the HTML report all read their numbers from
here, so each number has one source: comparison maps and mean-error bars (paper Figs. 13–15),
CDF maps (Figs. 16–17), F tables (Tables IV–V, also beside the paper's), ECDF curves and
F(ε_th) against N; heat maps over the plan (per-location error, F and anchor counts); and the
scoring of a run against the paper's printed tables (cells within the limits, the four
findings: the reproduction study, docs/paper-reproduction.md).
"""

from anchorplan.analysis._comparisons import (
    NO_VERDICT,
    cdf_map_data,
    cdf_map_matrix,
    comparison_map_data,
    format_fraction,
    fraction_table,
    fraction_table_markdown,
    mean_error_data,
    verdict_grid,
    verdict_names,
)
from anchorplan.analysis._heatmaps import (
    HeatMap,
    heatmap_configurations,
    heatmap_grid,
    heatmap_quantities,
    heatmaps,
    location_table,
)
from anchorplan.analysis._curves import coverage_curves, ecdf_curves, variant_label
from anchorplan.analysis._paper import count_ranges, is_paper_case_study, paper_selection, paper_tables, same_count_verdicts
from anchorplan.analysis._paper_tables import FINDING_NAMES, cell_scores, findings_reproduced, our_tables, paper_score
from anchorplan.analysis._tables import (
    CdfPanel,
    ComparisonPanel,
    arrangement_pairs,
    cdf_panels,
    comparison_panels,
    fraction_tables,
    mean_error_panels,
    other_varying,
)
from anchorplan.analysis._variants import (
    VARIANT_COLUMNS,
    by_anchors,
    context_label,
    context_suffix,
    slug,
    split_by,
    value_text,
    varying_columns,
    with_context,
)
from anchorplan.pipeline._paper_configurations import PAPER_TABLE_THRESHOLD
from anchorplan.pipeline._score import COVERAGE_FACTOR, reported_thresholds, threshold_label

__all__ = [
    "COVERAGE_FACTOR", "FINDING_NAMES", "NO_VERDICT", "PAPER_TABLE_THRESHOLD", "VARIANT_COLUMNS", "CdfPanel", "ComparisonPanel", "arrangement_pairs",
    "by_anchors", "cdf_map_data", "cell_scores", "cdf_map_matrix", "cdf_panels", "comparison_map_data", "comparison_panels",
    "context_label", "context_suffix", "count_ranges", "coverage_curves", "ecdf_curves", "format_fraction",
    "findings_reproduced", "fraction_table", "HeatMap", "heatmap_configurations", "heatmap_grid",
    "heatmap_quantities", "heatmaps", "location_table", "fraction_table_markdown", "fraction_tables", "is_paper_case_study", "mean_error_data",
    "mean_error_panels", "other_varying", "our_tables", "paper_score", "paper_selection", "paper_tables", "reported_thresholds",
    "same_count_verdicts", "slug", "split_by", "threshold_label", "value_text", "variant_label", "varying_columns", "verdict_grid",
    "verdict_names", "with_context",
]
