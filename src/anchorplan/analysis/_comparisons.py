"""The numbers behind the comparison figures and tables (paper Figs. 13–17, Tables IV–V).

Pure functions: combination rows in, one DataFrame per figure panel or table out. U is the
expanded uncertainty of a combination's mean error over its n tag points, U = k·s/√n with s the
sample standard deviation (ddof = 1) of the n errors and k = :data:`COVERAGE_FACTOR`; two mean
errors are compatible when E_n = |m₁ − m₂| / √(U₁² + U₂²) ≤ 1.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import pandas as pd

from anchorplan.analysis._variants import by_anchors
from anchorplan.pipeline._paper_configurations import comparison_verdicts
from anchorplan.pipeline._score import COVERAGE_FACTOR, threshold_label

#: Verdict code of a pairing whose E_n is undefined (a NaN mean error or U).
NO_VERDICT = 2


def comparison_map_data(x_rows: pd.DataFrame, y_rows: pd.DataFrame) -> pd.DataFrame:
    """The numbers behind one comparison map: every (N_y, N_x) pairing with E_n and the verdict.

    Parameters
    ----------
    x_rows, y_rows : pandas.DataFrame
        Combination rows of the x-axis and y-axis variants (one per N), with ``n_anchors``,
        ``mean_error`` [m] and ``mean_error_expanded_uncertainty`` [m].

    Returns
    -------
    pandas.DataFrame
        One row per pairing, N_y slowest: ``n_anchors_x``, ``n_anchors_y``, ``mean_error_x``,
        ``expanded_uncertainty_x``, ``mean_error_y``, ``expanded_uncertainty_y`` [m],
        ``normalized_error`` [-] and ``verdict`` (+1 x better, 0 compatible, −1 y better).
    """
    x, y = by_anchors(x_rows), by_anchors(y_rows)
    en, verdicts = comparison_verdicts(
        x["mean_error"].to_numpy(), x["mean_error_expanded_uncertainty"].to_numpy(),
        y["mean_error"].to_numpy(), y["mean_error_expanded_uncertainty"].to_numpy(),
    )

    def grid(rows_y: pd.Series, rows_x: pd.Series) -> tuple[np.ndarray, np.ndarray]:
        on_y, on_x = np.meshgrid(rows_y.to_numpy(), rows_x.to_numpy(), indexing="ij")
        return on_y.ravel(), on_x.ravel()

    n_y, n_x = grid(y["n_anchors"], x["n_anchors"])
    mean_y, mean_x = grid(y["mean_error"], x["mean_error"])
    u_y, u_x = grid(y["mean_error_expanded_uncertainty"], x["mean_error_expanded_uncertainty"])
    return pd.DataFrame({
        "n_anchors_x": n_x, "n_anchors_y": n_y,
        "mean_error_x": mean_x, "expanded_uncertainty_x": u_x,
        "mean_error_y": mean_y, "expanded_uncertainty_y": u_y,
        "normalized_error": en.ravel(), "verdict": verdicts.ravel(),
    })


def _pivot(data: pd.DataFrame, index: str, columns: str, values: Sequence[str]) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Sorted unique ``columns`` (n_c,) and ``index`` (n_i,) values and one (n_i, n_c) grid per ``values``
    (NaN where a pairing is missing): ``DataFrame.pivot`` without its index machinery."""
    cols, at_col = np.unique(data[columns].to_numpy(), return_inverse=True)
    rows, at_row = np.unique(data[index].to_numpy(), return_inverse=True)
    grids = []
    for name in values:
        grid = np.full((len(rows), len(cols)), np.nan)
        grid[at_row, at_col] = data[name].to_numpy(float)
        grids.append(grid)
    return cols, rows, grids


def verdict_grid(data: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """N_x (n_x,), N_y (n_y,), verdict codes (n_y, n_x) and E_n (n_y, n_x) [-] of a :func:`comparison_map_data`.

    Codes: +1 x better, 0 compatible, −1 y better, :data:`NO_VERDICT` where E_n is NaN.
    """
    n_x, n_y, (verdict, en) = _pivot(data, "n_anchors_y", "n_anchors_x", ["verdict", "normalized_error"])
    return n_x, n_y, np.where(np.isnan(en), NO_VERDICT, verdict), en


def verdict_names(data: pd.DataFrame, x_name: str, y_name: str) -> np.ndarray:
    """Who is better at each pairing of a :func:`comparison_map_data`, in words."""
    return np.select([data["normalized_error"].isna(), data["verdict"] == 1, data["verdict"] == -1],
                     ["no verdict", x_name, y_name], "compatible")


def mean_error_data(rows: pd.DataFrame, by: str) -> pd.DataFrame:
    """The numbers behind a mean-error plot: per value of ``by`` and N, the mean error and its bars.

    Returns
    -------
    pandas.DataFrame
        ``by``, ``n_anchors``, ``mean_error``, ``std_error`` [m], ``n_points`` [-],
        ``expanded_uncertainty`` = k·s/√n [m] (the bars; what E_n uses) and ``expanded_spread``
        = k·s [m] (the band: how widely single tag points scatter), k = :data:`COVERAGE_FACTOR`.
    """
    order = {value: i for i, value in enumerate(dict.fromkeys(rows[by]))}
    data = rows.assign(_order=rows[by].map(order)).sort_values(["_order", "n_anchors"], kind="stable")
    return pd.DataFrame({
        by: data[by].to_numpy(),
        "n_anchors": data["n_anchors"].to_numpy(),
        "mean_error": data["mean_error"].to_numpy(),
        "std_error": data["std_error"].to_numpy(),
        "n_points": data["n_points"].to_numpy(),
        "expanded_uncertainty": data["mean_error_expanded_uncertainty"].to_numpy(),
        "expanded_spread": COVERAGE_FACTOR * data["std_error"].to_numpy(),
    })


def cdf_map_data(rows: pd.DataFrame, thresholds: Sequence[float]) -> pd.DataFrame:
    """The numbers behind one CDF-map panel: F, F_low, F_up [-] per (N, threshold [m]), N slowest, threshold fastest."""
    ordered = by_anchors(rows)
    ts = sorted(float(t) for t in thresholds)
    n = ordered["n_anchors"].to_numpy()

    def grid(key: str) -> np.ndarray:  # (n_N, n_t), flattened N-major
        return np.column_stack([ordered[f"{key}_{threshold_label(t)}"].to_numpy(float) for t in ts]).ravel()

    return pd.DataFrame({"n_anchors": np.repeat(n, len(ts)), "threshold": np.tile(np.asarray(ts, float), len(n)),
                         "F": grid("F"), "F_low": grid("F_low"), "F_up": grid("F_up")})


def cdf_map_matrix(data: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Anchor counts (n_N,), thresholds (n_t,) [m] and F (n_t, n_N) [-] of a CDF-map panel."""
    n_anchors, thresholds, (fraction,) = _pivot(data, "threshold", "n_anchors", ["F"])
    return n_anchors, thresholds, fraction


def fraction_table(variants: Sequence[tuple[str, pd.DataFrame]], threshold: float) -> pd.DataFrame:
    """F, F_low and F_up [%] at ``threshold`` [m] per N (rows) for each labelled variant (columns).

    Parameters
    ----------
    variants : sequence of (label, rows)
        Combination rows of each variant, one per N; every variant must have the same N.
    """
    label = threshold_label(threshold)
    columns: dict[str, Any] = {}
    for name, rows in variants:
        ordered = by_anchors(rows)
        if "n_anchors" not in columns:
            columns["n_anchors"] = ordered["n_anchors"].to_numpy()
        for key in ("F", "F_low", "F_up"):
            columns[f"{name} {key} [%]"] = 100.0 * ordered[f"{key}_{label}"].to_numpy()
    return pd.DataFrame(columns)


def format_fraction(fraction: float, low: float, up: float) -> str:
    """``"F (F_low, F_up)"`` in percent, one decimal, as the paper's tables print them."""
    return f"{fraction:.1f} ({low:.1f}, {up:.1f})"


def fraction_table_markdown(table: pd.DataFrame, labels: Sequence[str], caption: str) -> str:
    """A :func:`fraction_table` as a Markdown table, cells ``F (F_low, F_up)`` [%]."""
    lines = [caption, "", "| No. anchors | " + " | ".join(labels) + " |", "| ---: |" + " ---: |" * len(labels)]
    for _, row in table.iterrows():
        cells = [format_fraction(row[f"{n} F [%]"], row[f"{n} F_low [%]"], row[f"{n} F_up [%]"]) for n in labels]
        lines.append(f"| {int(row['n_anchors'])} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
