"""Heat-map tables against hand computations on a tiny errors table."""

import numpy as np
import pandas as pd
import pytest

from anchorplan import analysis


def tiny_errors(with_counts=False):
    """Combination 7: two locations (x, y) = (1, 2) and (3, 2), three heights each; one failed
    (NaN), one lost (+inf) at (3, 2). Combination 8 at (1, 2) only, two heights, never localized."""
    errors = pd.DataFrame({
        "combination": [7, 7, 7, 7, 7, 7, 8, 8],
        "tag": [0, 1, 2, 3, 4, 5, 0, 1],
        "x": [1.0, 1.0, 1.0, 3.0, 3.0, 3.0, 1.0, 1.0],
        "y": [2.0] * 8,
        "z": [0.5, 1.0, 1.5, 0.5, 1.0, 1.5, 0.5, 1.0],
        "error": [0.1, 0.4, 0.2, np.nan, 0.25, np.inf, np.nan, np.nan],
    })
    if with_counts:
        errors["n_anchors_los"] = [4, 3, 5, 2, 6, 1, 0, 0]
        errors["n_anchors_in_range"] = [6, 6, 5, 4, 6, 3, 2, 1]
    return errors


def test_location_table_by_hand():
    table = analysis.location_table(tiny_errors(), [0.3])
    assert table[["combination", "x", "y", "n_heights"]].values.tolist() == [[7, 1, 2, 3], [7, 3, 2, 3], [8, 1, 2, 2]]
    # (1, 2): errors 0.1, 0.4, 0.2 → mean 0.7/3; p95 at rank 0.95·(3−1) = 1.9 of the sorted
    # 0.1, 0.2, 0.4: 0.2 + 0.9·(0.4 − 0.2) = 0.38; F(0.3) = 2/3 (0.1 and 0.2)
    first = table.iloc[0]
    assert first["mean_error"] == pytest.approx(0.7 / 3)
    assert first["p95_error"] == pytest.approx(0.38)
    assert first["F_0.3"] == pytest.approx(2 / 3)
    assert first["localized_fraction"] == 1.0
    # (3, 2): only 0.25 localized; the NaN and the +inf count against F and in n_heights
    second = table.iloc[1]
    assert second["mean_error"] == pytest.approx(0.25) and second["p95_error"] == pytest.approx(0.25)
    assert second["F_0.3"] == pytest.approx(1 / 3) and second["localized_fraction"] == pytest.approx(1 / 3)
    # combination 8: nothing localized → no mean or p95, F = 0
    third = table.iloc[2]
    assert np.isnan(third["mean_error"]) and np.isnan(third["p95_error"])
    assert third["F_0.3"] == 0.0 and third["localized_fraction"] == 0.0
    assert "n_anchors_los" not in table  # the box runs have no counts


def test_location_table_counts_are_the_worst_height():
    table = analysis.location_table(tiny_errors(with_counts=True), [0.3, 0.5])
    assert table["n_anchors_los"].tolist() == [3, 1, 0]
    assert table["n_anchors_in_range"].tolist() == [5, 3, 1]
    assert table["F_0.5"].tolist() == [1.0, pytest.approx(1 / 3), 0.0]
    names = [stem for _, stem, _ in analysis.heatmap_quantities(table, 0.3)]
    assert names == ["mean-error", "p95-error", "F-0.3m", "anchors-los", "anchors-in-range"]


def combinations():
    """Arrangements a, b, c at N = 4, 5 and two devices; c lacks N = 5."""
    rows = [(0, "a", 4, "d1"), (1, "a", 5, "d1"), (2, "b", 4, "d1"), (3, "b", 5, "d1"), (4, "a", 5, "d2"),
            (5, "b", 5, "d2"), (6, "c", 4, "d1")]
    return pd.DataFrame({"combination": [r[0] for r in rows], "arrangement": [r[1] for r in rows],
                         "n_anchors": [r[2] for r in rows], "device": [r[3] for r in rows], "repeats": 10,
                         "fusion": "mean-position", "solver": "lm"})


def test_configurations_are_the_recommended_then_one_per_arrangement_at_its_values():
    chosen = analysis.heatmap_configurations(combinations(), recommended=3)
    assert [(best, row["combination"]) for best, row in chosen] == [(True, 3), (False, 1), (False, 3)]  # no c at N = 5
    chosen = analysis.heatmap_configurations(combinations(), recommended=4)
    assert [row["combination"] for _, row in chosen] == [4, 4, 5]  # same device d2


def test_heatmaps_names_and_tables():
    errors = pd.concat([tiny_errors().assign(combination=c) for c in (1, 3)], ignore_index=True)
    errors.loc[errors.combination == 1, "error"] *= 2
    maps = analysis.heatmaps(errors, combinations(), 3, 0.3)
    assert [m.name for m in maps] == [
        "heatmap_mean-error", "heatmap_p95-error", "heatmap_F-0.3m",
        "heatmap_mean-error_a", "heatmap_p95-error_a", "heatmap_F-0.3m_a",
        "heatmap_mean-error_b", "heatmap_p95-error_b", "heatmap_F-0.3m_b"]
    assert [m.recommended for m in maps] == [True] * 3 + [False] * 6
    mean_a = maps[3].data
    assert mean_a.columns.tolist() == ["combination", "arrangement", "n_anchors", "device", "x", "y", "n_heights", "mean_error"]
    assert mean_a["combination"].tolist() == [1, 1] and mean_a["arrangement"].tolist() == ["a", "a"]
    np.testing.assert_allclose(mean_a["mean_error"], [2 * 0.7 / 3, 0.5])
    pd.testing.assert_frame_equal(maps[0].data, maps[6].data)  # the recommended one is b's


def test_heatmap_grid_leaves_missing_locations_empty():
    data = pd.DataFrame({"x": [0.0, 1.0, 0.0], "y": [0.0, 0.0, 2.0], "v": [1.0, 2.0, 3.0]})
    x, y, values = analysis.heatmap_grid(data, "v")
    assert x.tolist() == [0.0, 1.0] and y.tolist() == [0.0, 2.0]
    np.testing.assert_array_equal(values, [[1.0, 2.0], [3.0, np.nan]])
