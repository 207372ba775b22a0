"""The numbers behind the heat maps over the plan: per-location error, F and anchor counts.

A *location* is a point (x, y) of the plan; the tag points above it (one per tag height) are
pooled: the maps answer "is this spot of the floor served at every height the tags are at".
Pooling rather than one map per height keeps one map per quantity however many heights a
scenario has, and a height that fails shows as a lower F and a higher p95 at that spot. Per
location, over its n_h tag points of which m are localized (finite error):

- ``mean_error`` = (1/m) Σ ε_i over the localized points [m] (NaN when m = 0),
- ``p95_error``: the 95th percentile of those m errors, linearly interpolated (as
  ``p95_error`` of ``combinations.csv``) [m],
- ``F_<ε_th>`` = #{ε_i ≤ ε_th} / n_h [-]: a failed localization (NaN or +inf error) counts
  against F, as in :func:`anchorplan.ecdf`,
- ``localized_fraction`` = m / n_h [-],
- ``n_anchors_los``, ``n_anchors_in_range`` [-], where ``errors.parquet`` has them (site
  scenarios): the fewest over the location's heights, the height that sees the least decides
  whether a tag there gets the 4 ranges a 3-D fix needs.

Maps are drawn for the recommended combination (first error threshold) and, per arrangement,
for the combination that shares all its other variant values (N, device, repeats, fusion,
solver): :func:`heatmap_configurations`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import pandas as pd

from anchorplan.analysis._variants import VARIANT_COLUMNS, slug
from anchorplan.pipeline._score import threshold_label

#: Per-tag anchor counts that ``errors.parquet`` carries for site scenarios, and their map names.
COUNT_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("n_anchors_los", "anchors-los", "anchors in line of sight [-]"),
    ("n_anchors_in_range", "anchors-in-range", "anchors in range [-]"),
)

#: Columns identifying a location in :func:`location_table`.
LOCATION_COLUMNS: tuple[str, ...] = ("combination", "x", "y")


def location_table(errors: pd.DataFrame, thresholds: Sequence[float]) -> pd.DataFrame:
    """Per-location statistics of every combination, tag heights pooled (see the module notes).

    Parameters
    ----------
    errors : pandas.DataFrame
        ``errors.parquet``: ``combination``, ``x``, ``y`` [m] and ``error`` [m] (NaN or +inf: a
        failed localization), one row per (combination, tag point); optionally
        ``n_anchors_los`` and ``n_anchors_in_range`` [-].
    thresholds : sequence of float
        ε_th [m] to report F at.

    Returns
    -------
    pandas.DataFrame
        One row per (combination, x, y), sorted by combination, then x, then y: ``n_heights``
        [-], ``mean_error``, ``p95_error`` [m], ``F_<ε_th>`` [-] per threshold,
        ``localized_fraction`` [-] and the count columns present (minimum over heights).
    """
    error = errors["error"].to_numpy(float)
    localized = np.isfinite(error)
    frame = pd.DataFrame({column: errors[column].to_numpy() for column in LOCATION_COLUMNS})
    frame["_error"] = np.where(localized, error, np.nan)
    frame["_localized"] = localized.astype(float)
    for t in thresholds:
        frame[f"F_{threshold_label(t)}"] = (localized & (error <= t)).astype(float)
    counts = [column for column, _, _ in COUNT_COLUMNS if column in errors.columns]
    for column in counts:
        frame[column] = errors[column].to_numpy()
    groups = frame.groupby(list(LOCATION_COLUMNS), sort=True)
    out = groups.size().rename("n_heights").to_frame()
    out["mean_error"] = groups["_error"].mean()
    out["p95_error"] = groups["_error"].quantile(0.95, interpolation="linear")
    for t in thresholds:
        label = f"F_{threshold_label(t)}"
        out[label] = groups[label].mean()
    out["localized_fraction"] = groups["_localized"].mean()
    for column in counts:
        out[column] = groups[column].min()
    return out.reset_index()


@dataclass(frozen=True)
class HeatMap:
    """One heat map: a quantity over the plan for one combination.

    Attributes
    ----------
    name : str
        File stem, ``heatmap_<quantity>`` for the recommended combination and
        ``heatmap_<quantity>_<arrangement>`` per arrangement.
    quantity : str
        Column of :func:`location_table` shown.
    label : str
        Colour-bar label, with its unit.
    configuration : dict
        The combination's row of ``combinations.csv``: ``combination``, ``arrangement``,
        ``n_anchors`` and the other variant columns.
    recommended : bool
        Whether this is the recommended combination's map.
    data : pandas.DataFrame
        ``combination``, ``arrangement``, ``n_anchors``, ``device``, ``x``, ``y`` [m], ``n_heights``
        and the quantity: the table the figure draws and the CSV beside it holds.
    """

    name: str
    quantity: str
    label: str
    configuration: dict[str, Any]
    recommended: bool
    data: pd.DataFrame


def heatmap_quantities(locations: pd.DataFrame, threshold: float) -> list[tuple[str, str, str]]:
    """(column, file name part, label) of every mapped quantity a location table holds."""
    label = threshold_label(threshold)
    quantities = [("mean_error", "mean-error", "mean error [m]"), ("p95_error", "p95-error", "95th-percentile error [m]"),
                  (f"F_{label}", f"F-{label}m", f"F({threshold:g} m) [-]")]
    return quantities + [entry for entry in COUNT_COLUMNS if entry[0] in locations.columns]


def heatmap_configurations(combinations: pd.DataFrame, recommended: int) -> list[tuple[bool, dict[str, Any]]]:
    """The combinations mapped: (is the recommended one, its row), the recommended first.

    Then one per arrangement, in order of first appearance: the row with the recommended
    combination's N and other variant values; an arrangement without such a row is left out.
    """
    table = combinations.set_index("combination", drop=False)
    best = table.loc[recommended]
    chosen = [(True, best.to_dict())]
    same = [column for column in ("n_anchors", *VARIANT_COLUMNS) if column != "arrangement" and column in table.columns]
    match = np.logical_and.reduce([table[column].to_numpy() == best[column] for column in same])
    for arrangement in dict.fromkeys(table["arrangement"]):
        rows = table[match & (table["arrangement"].to_numpy() == arrangement)]
        if len(rows):
            chosen.append((False, rows.iloc[0].to_dict()))
    return chosen


def heatmaps(errors: pd.DataFrame, combinations: pd.DataFrame, recommended: int, threshold: float) -> list[HeatMap]:
    """Every heat map of a run: each quantity for the recommended combination, then per arrangement.

    Parameters
    ----------
    errors : pandas.DataFrame
        ``errors.parquet`` (see :func:`location_table`).
    combinations : pandas.DataFrame
        ``combinations.csv``.
    recommended : int
        The recommended combination (first error threshold).
    threshold : float
        ε_th [m] of the F map: the first error threshold.
    """
    configurations = heatmap_configurations(combinations, recommended)
    wanted = [int(row["combination"]) for _, row in configurations]
    locations = location_table(errors[errors["combination"].isin(wanted)], [threshold])
    by_combination = dict(list(locations.groupby("combination", sort=False)))
    out = []
    for is_best, row in configurations:
        part = by_combination[int(row["combination"])]
        for column, stem, label in heatmap_quantities(locations, threshold):
            data = part[["combination", "x", "y", "n_heights", column]].assign(
                arrangement=row["arrangement"], n_anchors=row["n_anchors"], device=row["device"])
            data = data[["combination", "arrangement", "n_anchors", "device", "x", "y", "n_heights", column]]
            name = f"heatmap_{stem}" + ("" if is_best else f"_{slug(str(row['arrangement']))}")
            out.append(HeatMap(name, column, label, row, is_best, data.reset_index(drop=True)))
    return out


def heatmap_grid(data: pd.DataFrame, column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A heat map's table as a grid: the distinct x and y [m], ascending, and the values.

    Returns
    -------
    x : (n_x,) array [m]
    y : (n_y,) array [m]
    values : (n_y, n_x) array
        ``column`` at (y, x); NaN where no location (a plan that is not a rectangle, a room
        left out of the tag region).
    """
    x, column_index = np.unique(data["x"].to_numpy(float), return_inverse=True)
    y, row_index = np.unique(data["y"].to_numpy(float), return_inverse=True)
    values = np.full((len(y), len(x)), np.nan)
    values[row_index, column_index] = data[column].to_numpy(float)
    return x, y, values
