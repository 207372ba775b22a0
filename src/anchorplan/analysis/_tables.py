"""Every comparison table of a run, grouped the way the figures, CSV files and the report show them.

One function per kind of figure; each returns the panels' data in drawing order, so the PNG
writer, the CSV/Markdown writer and the HTML report read the same numbers.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any, Sequence

import pandas as pd

from anchorplan.analysis._comparisons import cdf_map_data, comparison_map_data, fraction_table, mean_error_data
from anchorplan.analysis._variants import context_label, split_by, varying_columns


def other_varying(table: pd.DataFrame) -> list[str]:
    """The varying variant columns other than ``arrangement``: what a context is made of."""
    return [column for column in varying_columns(table) if column != "arrangement"]


def arrangement_pairs(table: pd.DataFrame) -> list[tuple[str, str]]:
    """(x, y) arrangement pairs of the comparison maps: y listed first in the scenario, x later."""
    arrangements = list(dict.fromkeys(table["arrangement"]))
    return [(second, first) for first, second in itertools.combinations(arrangements, 2)]


@dataclass(frozen=True)
class ComparisonPanel:
    """Figs. 13–15 for one context: a map per arrangement pair and the mean error by arrangement.

    Attributes
    ----------
    context : dict
        Values of the other varying columns (empty when none varies).
    maps : tuple of (x_name, y_name, DataFrame)
        :func:`~anchorplan.analysis.comparison_map_data` of each pair.
    mean : pandas.DataFrame
        :func:`~anchorplan.analysis.mean_error_data` by arrangement [m].
    """

    context: dict[str, Any]
    maps: tuple[tuple[str, str, pd.DataFrame], ...]
    mean: pd.DataFrame


def comparison_panels(table: pd.DataFrame) -> list[ComparisonPanel]:
    """One :class:`ComparisonPanel` per context of a combinations table."""
    pairs = arrangement_pairs(table)
    panels = []
    for context, part in split_by(table, other_varying(table)):
        maps = tuple((x, y, comparison_map_data(part[part["arrangement"] == x], part[part["arrangement"] == y]))
                     for x, y in pairs)
        panels.append(ComparisonPanel(context, maps, mean_error_data(part, "arrangement")))
    return panels


def mean_error_panels(table: pd.DataFrame) -> list[tuple[str, list[tuple[dict[str, Any], pd.DataFrame]]]]:
    """For each varying column ``by`` other than arrangement: (by, [(context, mean_error_data by ``by``)])."""
    varying = varying_columns(table)
    out = []
    for by in other_varying(table):
        rest = [column for column in varying if column != by]
        out.append((by, [(context, mean_error_data(part, by)) for context, part in split_by(table, rest)]))
    return out


@dataclass(frozen=True)
class CdfPanel:
    """One panel of the CDF maps (Figs. 16–17) and the rows behind it.

    Attributes
    ----------
    arrangement : str
    label : str
        The context's values (the device when nothing else varies).
    context : dict
    rows : pandas.DataFrame
        The combination rows, one per N.
    data : pandas.DataFrame
        :func:`~anchorplan.analysis.cdf_map_data`: F, F_low, F_up [-] per (N, threshold [m]).
    """

    arrangement: str
    label: str
    context: dict[str, Any]
    rows: pd.DataFrame
    data: pd.DataFrame


def cdf_panels(table: pd.DataFrame, thresholds: Sequence[float]) -> list[CdfPanel]:
    """Every CDF-map panel: arrangements slowest, then contexts."""
    others = other_varying(table)
    panels = []
    for arrangement in dict.fromkeys(table["arrangement"]):
        for context, rows in split_by(table[table["arrangement"] == arrangement], others):
            label = context_label(context) or str(rows["device"].iloc[0])
            panels.append(CdfPanel(arrangement, label, context, rows, cdf_map_data(rows, thresholds)))
    return panels


def fraction_tables(panels: Sequence[CdfPanel], threshold: float) -> list[tuple[str, list[str], pd.DataFrame]]:
    """Tables IV–V at ``threshold`` [m]: per arrangement, (arrangement, column labels, fraction_table [%])."""
    out = []
    for arrangement in dict.fromkeys(panel.arrangement for panel in panels):
        mine = [panel for panel in panels if panel.arrangement == arrangement]
        labels = [panel.label for panel in mine]
        out.append((arrangement, labels, fraction_table([(panel.label, panel.rows) for panel in mine], threshold)))
    return out
