"""Scoring against the paper's Tables IV–V: the transcription, the cell count and the findings."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from anchorplan.analysis import cell_scores, findings_reproduced, our_tables, paper_score
from anchorplan.pipeline._paper_configurations import PAPER_DEVICES, PAPER_TABLES

DATA = Path(__file__).resolve().parents[1] / "data" / "paper_tables_IV_V.txt"
CELL = re.compile(r"(\d+\.\d) \((\d+\.\d), (\d+\.\d)\)")


def parse_paper_tables(text: str) -> dict[str, dict[str, tuple[tuple[float, float, float], ...]]]:
    """The two blocks of the paper's text: TABLE IV (configuration 1), TABLE V (configuration 2)."""
    tables = {}
    for block in re.split(r"\n(?=TABLE )", text.strip()):
        name = "configuration-1" if block.startswith("TABLE IV") else "configuration-2"
        header = next(line for line in block.splitlines() if "DecaWave" in line).split()
        rows = [line.split("\t") for line in block.splitlines() if re.match(r"^\d+\t", line)]
        assert [int(r[0]) for r in rows] == list(range(4, 13))
        devices = {"DecaWave": "DecaWave", "BeSpooon": "BeSpoon", "Ubisense": "Ubisense"}
        tables[name] = {devices[d]: tuple(tuple(float(v) for v in CELL.fullmatch(r[1 + i]).groups()) for r in rows)
                        for i, d in enumerate(header)}
    return tables


def test_transcription_matches_the_papers_text():
    parsed = parse_paper_tables(DATA.read_text(encoding="utf-8"))
    assert set(parsed) == {"configuration-1", "configuration-2"}
    assert parsed == PAPER_TABLES


PAPER = {"configuration-1": {"DecaWave": ((50.0, 40.0, 60.0), (90.0, 85.0, 95.0), (100.0, 100.0, 100.0), (80.0, 75.0, 85.0))}}


def test_cell_count_against_a_hand_made_table():
    # 40.0 sits on the lower limit (within); 96.0 is above 95.0; 99.96 prints as 100.0 (within); NaN never counts.
    ours = {"configuration-1": {"DecaWave": np.array([40.0, 96.0, 99.96, np.nan])}}
    scores = cell_scores(ours, PAPER)
    assert scores.loc[0, "within"] == 2
    assert scores.loc[0, "largest_deviation"] == pytest.approx(-10.0)
    assert scores.loc[0, "at_n"] == 4


def test_cell_count_moves_with_the_values():
    ours = {"configuration-1": {"DecaWave": np.array([61.0, 90.0, 99.9, 80.0])}}
    scores = cell_scores(ours, PAPER)
    assert scores.loc[0, "within"] == 2  # 61 > 60 and 99.9 < 100
    assert scores.loc[0, "largest_deviation"] == pytest.approx(11.0)


def _combinations(c1: dict[str, list[float]], c2: dict[str, list[float]], u: dict[str, float]) -> pd.DataFrame:
    rows = []
    for arrangement, means in (("configuration-1", c1), ("configuration-2", c2)):
        for paper, values in means.items():
            for n, mean in zip(range(4, 13), values):
                rows.append({"arrangement": arrangement, "device": PAPER_DEVICES[paper], "n_anchors": n, "solver": "s",
                             "mean_error": mean, "mean_error_expanded_uncertainty": u[paper], "F_0.6": 0.5})
    return pd.DataFrame(rows)


C1_DW = [0.60, 0.45, 0.35, 0.29, 0.21, 0.20, 0.20, 0.20, 0.20]
U = {"DecaWave": 0.02, "BeSpoon": 0.02, "Ubisense": 0.03}


def _base():
    c1 = {"DecaWave": C1_DW, "BeSpoon": C1_DW, "Ubisense": [m + 0.05 for m in C1_DW]}
    c2 = {"DecaWave": [0.20] * 9, "BeSpoon": [0.20] * 9, "Ubisense": [0.22] * 9}
    return c1, c2


def test_findings_all_hold_on_a_hand_made_run():
    # E_n limits: DW/BS pairs √2·0.02 = 0.028 m, with Ubisense √(0.02² + 0.03²) = 0.036 m, Ubisense pair 0.042 m.
    c1, c2 = _base()
    assert findings_reproduced(_combinations(c1, c2, U)) == dict.fromkeys(
        ("F1 c2 wins few", "F2 c1 monotone", "F3 c2 flat", "F4 Ubisense worst"), True)


def test_findings_fail_where_the_hand_made_run_breaks_them():
    c1, c2 = _base()
    # DecaWave configuration 2 at 0.30 m: configuration 1 wins at N ≥ 8 (0.21 vs 0.30) → F1 fails; DecaWave and
    # BeSpoon differ in configuration 2 → F4 fails; configuration 2 stays flat and configuration 1 unchanged.
    worse = _combinations(c1, {**c2, "DecaWave": [0.30] * 9}, U)
    assert findings_reproduced(worse) == {"F1 c2 wins few": False, "F2 c1 monotone": True, "F3 c2 flat": True,
                                          "F4 Ubisense worst": False}
    # Ubisense configuration 2 at N = 12 rises to 0.30 m: N = 12 lies beyond Ubisense's limit of 11, so F3 still
    # holds; against configuration 1's 0.25 m at N = 12 the difference 0.05 > 0.042 m → F1 fails.
    late = _combinations(c1, {**c2, "Ubisense": [0.22] * 8 + [0.30]}, U)
    assert findings_reproduced(late) == {"F1 c2 wins few": False, "F2 c1 monotone": True, "F3 c2 flat": True,
                                         "F4 Ubisense worst": True}
    # Ubisense configuration 2 at N = 11 at 0.30 m: no longer compatible with N = 4 → F3 fails too.
    early = _combinations(c1, {**c2, "Ubisense": [0.22] * 7 + [0.30, 0.22]}, U)
    assert findings_reproduced(early)["F3 c2 flat"] is False
    # DecaWave configuration 1 reaching 0.30 m only at N = 9 → F2's example fails (and only F2: 0.31 at N = 8 vs
    # configuration 2's 0.20 makes configuration 2 better at N = 8 as well → F1 fails).
    slow = _combinations({**c1, "DecaWave": [0.60, 0.45, 0.40, 0.35, 0.31, 0.20, 0.20, 0.20, 0.20]}, c2, U)
    result = findings_reproduced(slow)
    assert result["F2 c1 monotone"] is False and result["F1 c2 wins few"] is False


def test_paper_score_counts_cells_of_a_run():
    c1, c2 = _base()
    run = _combinations(c1, c2, U)
    # F = 50 % everywhere: within the paper's limits only where they include 50.0 — Table IV DecaWave N = 4
    # (43.8, 57.1) and Ubisense N = 6 (46.1, 59.4), nowhere else.
    expected = sum(low <= 50.0 <= up for devices in PAPER_TABLES.values() for cells in devices.values() for _, low, up in cells)
    assert expected == 2
    score = paper_score(run)
    assert score["within"] == expected and score["IV DecaWave"] == 1 and score["IV Ubisense"] == 1
    assert our_tables(run)["configuration-2"]["Ubisense"] == pytest.approx(np.full(9, 50.0))


def test_as_published_scenario_is_bundled_and_listed():
    from typer.testing import CliRunner

    import anchorplan as ap
    from anchorplan.frontends.cli import app

    scenario = ap.load_scenario("paper-case-study-as-published")
    assert scenario.tag_region.layout == "inclusive" and scenario.simulation.start == "centroid"
    assert scenario.simulation.solvers == ("nelder-mead",) and not scenario.simulation.bounded
    assert len(ap.pipeline.tag_positions(scenario)) == 216
    listing = CliRunner().invoke(app, ["example"])
    assert listing.exit_code == 0
    names = {match.group(1) for match in re.finditer(r"^\W*([a-z][a-z0-9-]+)\s", listing.output, re.MULTILINE)}
    assert {"paper-case-study", "paper-case-study-as-published"} <= names
