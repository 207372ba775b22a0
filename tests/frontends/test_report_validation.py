"""report.html of ``anchorplan validate``: written from the validation files, self-contained."""

import json
import re

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from anchorplan.frontends.cli import app


def embedded_data(path):
    text = path.read_text(encoding="utf-8")
    block = re.search(r'<script type="application/json" id="report-data">(.*?)</script>', text, re.S).group(1)
    return json.loads(block.replace("<\\/", "</"))


@pytest.fixture(scope="module")
def static_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("validation") / "static"
    outcome = CliRunner().invoke(app, ["validate", "paper-static-validation", "--out", str(out), "--no-figures"])
    assert outcome.exit_code == 0, outcome.output
    return out


def test_validation_report_embeds_the_files(static_folder):
    data = embedded_data(static_folder / "report.html")
    assert data["summary"] == json.loads((static_folder / "validation.json").read_text(encoding="utf-8"))
    points = pd.read_csv(static_folder / "static_points.csv")
    np.testing.assert_array_equal(np.array(data["tables"]["static_points"]["simulated_mean_error"], float),
                                  points["simulated_mean_error"].to_numpy())
    assert len(data["tables"]["static_localizations"]["error"]) == len(pd.read_csv(static_folder / "static_localizations.csv"))


def test_validation_report_is_self_contained_and_lists_every_verdict(static_folder):
    text = (static_folder / "report.html").read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]*\bsrc=", text) and "<link" not in text and text.count("* plotly.js v") == 1
    verdicts = json.loads((static_folder / "validation.json").read_text(encoding="utf-8"))["verdicts"]
    table = re.search(r'<table id="verdicts">.*?</table>', text, re.S).group(0)
    assert table.count("<tr>") == 1 + len(verdicts)
    assert f"<td>{verdicts[0]['simulated']:.3f}</td>" in table


def test_validate_no_report_skips_it(tmp_path):
    outcome = CliRunner().invoke(app, ["validate", "paper-static-validation", "--out", str(tmp_path / "v"),
                                       "--no-figures", "--no-report"])
    assert outcome.exit_code == 0, outcome.output
    assert (tmp_path / "v" / "validation.json").exists() and not (tmp_path / "v" / "report.html").exists()


def test_report_command_rebuilds_a_validation_report(static_folder):
    written = (static_folder / "report.html").read_bytes()
    (static_folder / "report.html").unlink()
    outcome = CliRunner().invoke(app, ["report", str(static_folder)])
    assert outcome.exit_code == 0, outcome.output
    assert (static_folder / "report.html").read_bytes() == written
