"""The numbers behind the curve figures: empirical CDF of every combination, F(ε_th) against N."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from anchorplan.analysis._variants import VARIANT_COLUMNS, value_text, varying_columns
from anchorplan.pipeline._score import threshold_label


def variant_label(table: pd.DataFrame, columns: Sequence[str]) -> pd.Series:
    """Each row's values of ``columns``, comma-separated (``"all"`` when ``columns`` is empty)."""
    if not columns:
        return pd.Series("all", index=table.index)
    parts = [table[column].map(lambda value, c=column: value_text(c, value)) for column in columns]
    label = parts[0]
    for part in parts[1:]:
        label = label + ", " + part
    return label


def ecdf_curves(errors: pd.DataFrame) -> pd.DataFrame:
    """The empirical CDF of every combination's errors as step points.

    F̂(ε_(i)) = i / n, with ε_(1) ≤ … ≤ ε_(m) the finite errors of the combination and n its
    number of tag points (a failed solve, NaN, counts in n but never below a threshold, as in
    :func:`anchorplan.ecdf`).

    Parameters
    ----------
    errors : pandas.DataFrame
        ``errors.parquet``: ``combination`` and ``error`` [m], one row per tag point.

    Returns
    -------
    pandas.DataFrame
        ``combination``, ``error`` [m] ascending within each combination, ``F`` [-].
    """
    n = errors.groupby("combination", sort=False)["error"].transform("size")
    finite = errors.assign(_n=n)[np.isfinite(errors["error"])]
    ordered = finite.sort_values(["combination", "error"], kind="stable")
    rank = ordered.groupby("combination", sort=False).cumcount().to_numpy() + 1
    return pd.DataFrame({
        "combination": ordered["combination"].to_numpy(),
        "error": ordered["error"].to_numpy(),
        "F": rank / ordered["_n"].to_numpy(),
    })


def coverage_curves(table: pd.DataFrame, threshold: float) -> pd.DataFrame:
    """F(ε_th) with its limits against N, one curve per combination of the varying variant columns.

    Returns
    -------
    pandas.DataFrame
        ``variant`` (the curve's label), ``n_anchors``, ``F``, ``F_low``, ``F_up`` [-], the
        curve's rows in order of first appearance, N ascending within each.
    """
    label = threshold_label(threshold)
    columns = varying_columns(table, VARIANT_COLUMNS)
    names = variant_label(table, columns)
    order = {name: i for i, name in enumerate(dict.fromkeys(names))}
    data = pd.DataFrame({
        "variant": names.to_numpy(),
        "n_anchors": table["n_anchors"].to_numpy(),
        "F": table[f"F_{label}"].to_numpy(),
        "F_low": table[f"F_low_{label}"].to_numpy(),
        "F_up": table[f"F_up_{label}"].to_numpy(),
        "_order": names.map(order).to_numpy(),
    })
    return data.sort_values(["_order", "n_anchors"], kind="stable", ignore_index=True).drop(columns="_order")
