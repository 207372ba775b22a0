"""report.html: built from the results files, self-contained, its data equal to the CSV files."""

import json
import re

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import anchorplan as ap
from anchorplan.frontends.cli import app
from anchorplan.pipeline._paper_configurations import PAPER_TABLES

#: Two arrangements × N = 4..5 × two devices, 18 tag points: every section of the report has content.
SMALL = {
    "name": "report-test",
    "domain": {"size": [8.0, 6.0, 3.0]},
    "tag_region": {"counts": [3, 3, 2]},
    "arrangements": [{"strategy": "configuration-1"}, {"strategy": "configuration-2"}],
    "anchors": {"minimum": 4, "maximum": 5},
    "target": {"error_thresholds": [0.3], "cdf_thresholds": [0.1, 0.3, 0.6]},
    "devices": ["decawave-trek1000", "ubisense"],
    "simulation": {"repeats": [5], "solvers": ["levenberg-marquardt"]},
    "seed": 3,
}


def embedded_data(path):
    """The JSON block of a report.html."""
    text = path.read_text(encoding="utf-8")
    block = re.search(r'<script type="application/json" id="report-data">(.*?)</script>', text, re.S).group(1)
    return json.loads(block.replace("<\\/", "</"))


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    result = ap.design(ap.Scenario.model_validate(SMALL))
    return ap.write_results(result, tmp_path_factory.mktemp("report") / "out", figures=False)


def test_embedded_table_equals_combinations_csv(folder):
    data = embedded_data(folder / "report.html")
    csv = pd.read_csv(folder / "combinations.csv")
    assert data["combinations"]["columns"] == list(csv.columns)
    embedded = pd.DataFrame(data["combinations"]["rows"], columns=data["combinations"]["columns"])
    for column in csv.columns:
        expected = csv[column].to_numpy()
        if expected.dtype.kind == "f":
            np.testing.assert_array_equal(embedded[column].to_numpy(float), expected)  # bit for bit, NaN where NaN
        else:
            assert [None if pd.isna(v) else v for v in expected] == embedded[column].tolist()


def test_embedded_errors_and_anchors_equal_the_files(folder):
    data = embedded_data(folder / "report.html")
    errors = pd.read_parquet(folder / "errors.parquet")
    layouts = pd.read_csv(folder / "layouts.csv")
    table = pd.read_csv(folder / "combinations.csv")
    for index, row in table.iterrows():
        mine = errors[errors["combination"] == row["combination"]].sort_values("tag")
        np.testing.assert_array_equal(np.array(data["errors"][str(row["combination"])], float), mine["error"].to_numpy())
        placed = layouts[(layouts.arrangement == row["arrangement"]) & (layouts.n_anchors == row["n_anchors"])]
        np.testing.assert_array_equal(np.array(data["anchors"][index]), placed[["x", "y", "z"]].to_numpy())
        curve = data["ecdf"][str(row["combination"])]
        # F̂ at the i-th smallest error is i/n (hand definition of the ECDF)
        np.testing.assert_array_equal(curve["error"], np.sort(mine["error"].to_numpy()))
        np.testing.assert_allclose(curve["F"], np.arange(1, len(mine) + 1) / len(mine))
    assert np.array(data["tags"]).shape == (int(table["n_points"].iloc[0]), 3)


def test_embedded_comparisons_equal_the_comparison_csv_files(folder):
    data = embedded_data(folder / "report.html")
    for panel in data["comparison"]:
        device = panel["context"]
        csv = pd.read_csv(folder / "comparisons" / f"comparison_{device}_map_configuration-2-vs-configuration-1.csv")
        grid = csv.pivot(index="n_anchors_y", columns="n_anchors_x", values="verdict").to_numpy()
        assert panel["maps"][0]["verdict"] == grid.tolist()
        mean = pd.read_csv(folder / "comparisons" / f"comparison_{device}_mean-error.csv")
        np.testing.assert_array_equal(panel["mean"]["expanded_uncertainty"], mean["expanded_uncertainty"])
    cdf = pd.read_csv(folder / "comparisons" / "cdf-maps.csv")
    for panel in data["cdf_maps"]:
        part = cdf[(cdf.arrangement == panel["arrangement"]) & (cdf.device == panel["label"])]
        np.testing.assert_array_equal(np.array(panel["F"]), part.pivot(index="threshold", columns="n_anchors", values="F").to_numpy())


def test_recommendation_section_shows_summary_numbers(folder):
    text = (folder / "report.html").read_text(encoding="utf-8")
    best = json.loads((folder / "summary.json").read_text())["recommendations"][0]
    assert f"{best['n_anchors']} anchors</b>" in text
    assert f"F({best['threshold']:g} m) = <b>{100 * best['fraction']:.1f} %</b>" in text
    assert f"mean error {best['mean_error']:.3f} m, 95th percentile {best['p95_error']:.3f} m" in text
    for k, p in enumerate(best["anchor_positions"]):
        assert f"<td>A{k + 1}</td>" + "".join(f"<td>{c:.3f}</td>" for c in p) in text
    assert f"seed {SMALL['seed']}" in text and f"anchorplan {ap.__version__}" in text


def test_report_is_self_contained(folder):
    text = (folder / "report.html").read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]*\bsrc=", text) and "<link" not in text
    assert text.count("* plotly.js v") == 1  # plotly's licence header: embedded exactly once


def test_report_command_rebuilds_the_same_bytes(folder):
    written = (folder / "report.html").read_bytes()
    (folder / "report.html").unlink()
    outcome = CliRunner().invoke(app, ["report", str(folder)])
    assert outcome.exit_code == 0, outcome.output
    assert (folder / "report.html").read_bytes() == written


def test_report_command_refuses_a_folder_that_is_not_a_result(tmp_path):
    outcome = CliRunner().invoke(app, ["report", str(tmp_path)])
    assert outcome.exit_code == 2 and "not a design results folder" in outcome.output
    assert not (tmp_path / "report.html").exists()


def test_no_report_skips_it(tmp_path):
    scenario = tmp_path / "s.yaml"
    import yaml

    scenario.write_text(yaml.safe_dump(SMALL))
    outcome = CliRunner().invoke(app, ["design", str(scenario), "--out", str(tmp_path / "out"), "--no-figures",
                                       "--no-resume", "--no-report"])
    assert outcome.exit_code == 0, outcome.output
    assert (tmp_path / "out" / "combinations.csv").exists() and not (tmp_path / "out" / "report.html").exists()


def test_paper_tables_beside_the_paper(tmp_path):
    data = dict(SMALL, name="paper-case-study", devices=["decawave-trek1000", "bespoon", "ubisense"])
    result = ap.design(ap.Scenario.model_validate(data))
    folder = ap.write_results(result, tmp_path / "out", figures=False)
    rows = pd.DataFrame(embedded_data(folder / "report.html")["paper"]["rows"])
    assert set(rows["table"]) == {"IV", "V"} and len(rows) == 2 * 2 * 3  # two tables × N = 4, 5 × three devices
    first = rows[(rows.table == "IV") & (rows.device == "DecaWave") & (rows.n_anchors == 4)].iloc[0]
    assert (first.paper_F, first.paper_F_low, first.paper_F_up) == PAPER_TABLES["configuration-1"]["DecaWave"][0]
    table = result.combinations
    ours = table[(table.arrangement == "configuration-1") & (table.device == "decawave-trek1000") & (table.n_anchors == 4)].iloc[0]
    assert first.F == 100 * ours["F_0.6"] and first.F_low == 100 * ours["F_low_0.6"]
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert "Table IV (configuration-1)" in html and "50.5 (43.8, 57.1)" in html


def test_a_run_without_figures_never_imports_matplotlib(tmp_path):
    # importing matplotlib costs ≈ 0.4 s CPU: tables and the report must not need it
    import subprocess
    import sys

    script = (
        "import sys, json, anchorplan as ap\n"
        f"scenario = ap.Scenario.model_validate(json.loads({json.dumps(json.dumps(SMALL))}))\n"
        f"ap.write_results(ap.design(scenario), {str(tmp_path / 'out')!r}, figures=False)\n"
        "print('matplotlib' in sys.modules)\n"
    )
    import os

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False" and (tmp_path / "out" / "report.html").exists()
