"""The analysis layer against hand computations: curves, grids and CDF-map data."""

import numpy as np
import pandas as pd

from anchorplan import analysis


def combination_rows():
    """Two arrangements × N = 4, 5 at one device, F at 0.3 and 0.6 m, listed out of N order."""
    return pd.DataFrame({
        "arrangement": ["a", "a", "b", "b"], "device": ["d"] * 4, "solver": ["s"] * 4, "repeats": [1] * 4,
        "fusion": ["f"] * 4, "n_anchors": [5, 4, 4, 5],
        "F_0.3": [0.9, 0.5, 0.6, 0.8], "F_low_0.3": [0.8, 0.4, 0.5, 0.7], "F_up_0.3": [1.0, 0.6, 0.7, 0.9],
        "F_0.6": [1.0, 0.7, 0.9, 0.95], "F_low_0.6": [0.9, 0.6, 0.8, 0.9], "F_up_0.6": [1.0, 0.8, 1.0, 1.0],
        "mean_error": [0.10, 0.20, 0.17, 0.12], "std_error": [0.05, 0.08, 0.06, 0.05], "n_points": [16] * 4,
        "mean_error_expanded_uncertainty": [0.025, 0.04, 0.03, 0.025],
    })


def test_analysis_coverage_curves_hand_example():
    table = pd.DataFrame({
        "arrangement": ["a", "a", "b", "b"], "device": ["d"] * 4, "solver": ["s"] * 4, "repeats": [1] * 4,
        "fusion": ["f"] * 4, "n_anchors": [5, 4, 4, 5],
        "F_0.3": [0.9, 0.5, 0.6, 0.8], "F_low_0.3": [0.8, 0.4, 0.5, 0.7], "F_up_0.3": [1.0, 0.6, 0.7, 0.9],
    })
    curves = analysis.coverage_curves(table, 0.3)
    assert curves["variant"].tolist() == ["a", "a", "b", "b"]
    assert curves["n_anchors"].tolist() == [4, 5, 4, 5]
    assert curves["F"].tolist() == [0.5, 0.9, 0.6, 0.8]


def test_analysis_ecdf_counts_failed_solves_in_n():
    errors = pd.DataFrame({"combination": [0, 0, 0, 0], "error": [0.3, np.nan, 0.1, 0.2]})
    curves = analysis.ecdf_curves(errors)
    assert curves["error"].tolist() == [0.1, 0.2, 0.3]
    assert curves["F"].tolist() == [0.25, 0.5, 0.75]  # n = 4: the NaN never counts as within a threshold


def test_cdf_map_data_and_matrix_by_hand():
    rows = combination_rows()[lambda t: t.arrangement == "a"]
    data = analysis.cdf_map_data(rows, [0.6, 0.3])
    assert data[["n_anchors", "threshold"]].values.tolist() == [[4, 0.3], [4, 0.6], [5, 0.3], [5, 0.6]]
    assert data["F"].tolist() == [0.5, 0.7, 0.9, 1.0]
    n, thresholds, fraction = analysis.cdf_map_matrix(data)
    assert n.tolist() == [4, 5] and thresholds.tolist() == [0.3, 0.6]
    np.testing.assert_array_equal(fraction, [[0.5, 0.9], [0.7, 1.0]])  # (threshold, N)


def test_verdict_grid_by_hand():
    rows = combination_rows()
    data = analysis.comparison_map_data(rows[rows.arrangement == "b"], rows[rows.arrangement == "a"])
    n_x, n_y, codes, en = analysis.verdict_grid(data)
    assert n_x.tolist() == [4, 5] and n_y.tolist() == [4, 5]
    # y = a at N = 4: 0.20 ± 0.04 against x = b at N = 4: 0.17 ± 0.03: E_n = 0.03 / 0.05 = 0.6 → compatible
    np.testing.assert_allclose(en[0, 0], 0.6)
    assert codes[0, 0] == 0
    # y = a at N = 4 (0.20 ± 0.04) against x = b at N = 5 (0.12 ± 0.025): E_n = 0.08 / 0.0472 > 1, x better
    assert codes[0, 1] == 1
    # y = a at N = 5 (0.10 ± 0.025) against x = b at N = 4 (0.17 ± 0.03): E_n = 0.07 / 0.039 > 1, y better
    assert codes[1, 0] == -1


def test_fraction_tables_per_arrangement():
    rows = combination_rows()
    panels = analysis.cdf_panels(rows, [0.3, 0.6])
    assert [(p.arrangement, p.label) for p in panels] == [("a", "d"), ("b", "d")]
    tables = analysis.fraction_tables(panels, 0.3)
    assert [name for name, _, _ in tables] == ["a", "b"]
    _, labels, table = tables[1]
    assert labels == ["d"] and table["d F [%]"].tolist() == [60.0, 80.0]
