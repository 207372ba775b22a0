"""Scoring a run of the paper's case study against its Tables IV–V and the four findings of Sec. V-B.

A *cell* is one F(0.6 m) value of Table IV or V (2 tables × 9 N × 3 devices = 54 cells). A cell
is *within the limits* when our F lies in the paper's printed 95 % interval,
``F_low ≤ F_ours ≤ F_up`` (rounded to the table's 0.1 %). The deviation of a cell is
``F_ours − F_paper`` [percentage points].

The findings are tested on the mean errors m and their expanded uncertainties U = 2s/√n
(``mean_error_expanded_uncertainty``), with the verdicts of the comparison maps
(E_n = |m₁ − m₂| / √(U₁² + U₂²) ≤ 1: compatible). Reproduced means, for every device:

1. configuration 2 is better at every N the paper names (DecaWave 4–5, BeSpoon and Ubisense
   4–6), and no configuration is better at any N > 7;
2. configuration 1 never gets significantly worse from N − 1 to N, is significantly better at
   N = 12 than at N = 4, and with DecaWave first reaches a mean error ≤ 0.30 m at N = 6–8
   (the paper: "about 30 cm … seven anchors");
3. configuration 2 with 4 anchors is compatible with every N up to the paper's limit
   (10 DecaWave, 11 BeSpoon and Ubisense);
4. configuration 1: Ubisense significantly worse than both others at every N, DecaWave and
   BeSpoon compatible from N = 6 on; configuration 2: DecaWave and BeSpoon compatible at every
   N, Ubisense compatible with both at N = 4–9.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from anchorplan.analysis._comparisons import comparison_map_data
from anchorplan.analysis._paper import (
    PAPER_CONFIGURATION_2_WINS,
    PAPER_EXAMPLE_ANCHORS,
    PAPER_EXAMPLE_MEAN_ERROR,
    PAPER_FLAT_UP_TO,
    same_count_verdicts,
)
from anchorplan.pipeline._paper_configurations import (
    FEWEST_ANCHORS,
    MOST_ANCHORS,
    PAPER_DEVICES,
    PAPER_TABLE_THRESHOLD,
    PAPER_TABLES,
)
from anchorplan.pipeline._score import threshold_label

FINDING_NAMES: tuple[str, ...] = ("F1 c2 wins few", "F2 c1 monotone", "F3 c2 flat", "F4 Ubisense worst")
CONFIGURATIONS: tuple[str, ...] = ("configuration-1", "configuration-2")
ANCHOR_COUNTS = np.arange(FEWEST_ANCHORS, MOST_ANCHORS + 1)


def _counts(text: str) -> set[int]:
    """``"4–6"`` → {4, 5, 6}; ``"4–5"`` → {4, 5}."""
    low, _, high = text.partition("–")
    return set(range(int(low), int(high or low) + 1))


def our_tables(combinations: pd.DataFrame, solver: str | None = None) -> dict[str, dict[str, np.ndarray]]:
    """Our F(0.6 m) [%] in the paper's layout: ``{configuration: {paper device: (9,) array}}``.

    Parameters
    ----------
    combinations : pandas.DataFrame
        ``DesignResult.combinations`` with the arrangements ``configuration-1`` and
        ``configuration-2``, the three preset devices and N = 4 … 12.
    solver : str, optional
        Which solver's rows, when the run has several.
    """
    rows = combinations if solver is None else combinations[combinations["solver"] == solver]
    column = f"F_{threshold_label(PAPER_TABLE_THRESHOLD)}"
    tables: dict[str, dict[str, np.ndarray]] = {}
    for configuration in CONFIGURATIONS:
        tables[configuration] = {}
        for paper, device in PAPER_DEVICES.items():
            part = rows[(rows["arrangement"] == configuration) & (rows["device"] == device)].set_index("n_anchors")
            tables[configuration][paper] = 100.0 * part[column].reindex(ANCHOR_COUNTS).to_numpy(float)
    return tables


def cell_scores(ours: dict[str, dict[str, np.ndarray]],
                paper: dict[str, dict[str, tuple[tuple[float, float, float], ...]]] = PAPER_TABLES) -> pd.DataFrame:
    """Cells within the paper's limits and the largest deviation, per table and device.

    Parameters
    ----------
    ours : {configuration: {device: (n,) array}}
        Our F [%] per N, in the order of the paper's rows (NaN where missing: never within).
    paper : {configuration: {device: ((F, F_low, F_up), …)}}
        The printed tables [%].

    Returns
    -------
    pandas.DataFrame
        One row per (configuration, device): ``cells``, ``within`` (count of
        ``F_low ≤ round(F_ours, 1) ≤ F_up``), ``largest_deviation`` [percentage points, signed,
        the cell of largest |F_ours − F_paper|] and ``at_n`` (its N).
    """
    rows = []
    for configuration, devices in paper.items():
        for device, printed in devices.items():
            values = np.asarray(printed, float)
            mine = np.round(np.asarray(ours[configuration][device], float), 1)
            within = (mine >= values[:, 1]) & (mine <= values[:, 2])
            deviation = mine - values[:, 0]
            worst = int(np.nanargmax(np.abs(deviation))) if np.isfinite(deviation).any() else 0
            rows.append({"configuration": configuration, "device": device, "cells": len(values),
                         "within": int(np.sum(within)), "largest_deviation": float(deviation[worst]),
                         "at_n": int(FEWEST_ANCHORS + worst)})
    return pd.DataFrame(rows)


def _rows(combinations: pd.DataFrame, configuration: str, device: str) -> pd.DataFrame:
    part = combinations[(combinations["arrangement"] == configuration) & (combinations["device"] == PAPER_DEVICES[device])]
    return part.sort_values("n_anchors", kind="stable")


def findings_reproduced(combinations: pd.DataFrame) -> dict[str, bool]:
    """Whether each of the paper's four findings holds in a run (criteria: module docstring).

    Parameters
    ----------
    combinations : pandas.DataFrame
        One solver's rows of ``DesignResult.combinations`` (both configurations, three devices).

    Returns
    -------
    dict
        :data:`FINDING_NAMES` → bool.
    """
    c1, c2 = CONFIGURATIONS
    first = second = third = True
    for device in PAPER_DEVICES:
        verdicts = same_count_verdicts(_rows(combinations, c2, device), _rows(combinations, c1, device)).set_index("n_anchors")["verdict"]
        wins = _counts(PAPER_CONFIGURATION_2_WINS[device])
        first &= bool((verdicts.loc[sorted(wins)] == 1).all() and (verdicts[verdicts.index > 7] == 0).all())

        part = _rows(combinations, c1, device)
        steps = same_count_verdicts(part.iloc[1:].assign(n_anchors=part["n_anchors"].iloc[:-1].to_numpy()), part.iloc[:-1])
        ends = same_count_verdicts(part.iloc[[-1]].assign(n_anchors=0), part.iloc[[0]].assign(n_anchors=0))
        second &= bool((steps["verdict"] != -1).all() and ends["verdict"].iloc[0] == 1)
        if device == "DecaWave":
            reached = part.loc[part["mean_error"] <= PAPER_EXAMPLE_MEAN_ERROR, "n_anchors"]
            second &= bool(reached.size and abs(int(reached.iloc[0]) - PAPER_EXAMPLE_ANCHORS) <= 1)

        flat = _rows(combinations, c2, device)
        data = comparison_map_data(flat, flat.iloc[[0]])
        limit = PAPER_FLAT_UP_TO[device]
        third &= bool((data.loc[data["n_anchors_x"] <= limit, "verdict"] == 0).all())

    def compatible_at(configuration: str, a: str, b: str) -> pd.Series:
        verdicts = same_count_verdicts(_rows(combinations, configuration, a), _rows(combinations, configuration, b))
        return verdicts.set_index("n_anchors")["verdict"]

    c1_ubi = [compatible_at(c1, "Ubisense", other) for other in ("DecaWave", "BeSpoon")]
    c1_pair = compatible_at(c1, "DecaWave", "BeSpoon")
    c2_pair = compatible_at(c2, "DecaWave", "BeSpoon")
    c2_ubi = [compatible_at(c2, "Ubisense", other) for other in ("DecaWave", "BeSpoon")]
    # verdict +1: the x variant (the first argument, Ubisense) is better; −1: it is worse.
    fourth = (all(bool((v == -1).all()) for v in c1_ubi) and bool((c1_pair[c1_pair.index >= 6] == 0).all())
              and bool((c2_pair == 0).all()) and all(bool((v[(v.index >= 4) & (v.index <= 9)] == 0).all()) for v in c2_ubi))
    return dict(zip(FINDING_NAMES, (first, second, third, bool(fourth))))


def paper_score(combinations: pd.DataFrame) -> dict[str, object]:
    """One row of the variant table: cells within the limits per table and device, total, findings.

    Returns
    -------
    dict
        ``"IV DecaWave"`` … ``"V Ubisense"`` (cells within, of 9), ``"within"`` (of 54),
        ``"largest deviation"`` [percentage points, signed, with its table, device and N] and
        the four findings (bool).
    """
    scores = cell_scores(our_tables(combinations))
    row: dict[str, object] = {}
    for record in scores.itertuples():
        row[f"{'IV' if record.configuration == CONFIGURATIONS[0] else 'V'} {record.device}"] = record.within
    row["within"] = int(scores["within"].sum())
    worst = scores.iloc[int(np.argmax(np.abs(scores["largest_deviation"].to_numpy())))]
    table = "IV" if worst["configuration"] == CONFIGURATIONS[0] else "V"
    row["largest deviation"] = f"{worst['largest_deviation']:+.1f} ({table} {worst['device']} N={worst['at_n']})"
    row.update(findings_reproduced(combinations))
    return row
