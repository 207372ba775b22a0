"""No command writes over one of its inputs: one test per writing command."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import yaml
from typer.testing import CliRunner

from anchorplan.frontends.cli import app

DATA = Path(__file__).resolve().parents[1] / "data"
runner = CliRunner()


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_calibrate_refuses_to_write_over_its_ranges(tmp_path):
    ranges = shutil.copy(DATA / "dw1000_static_slice.csv", tmp_path / "ranges.csv")
    before = _digest(Path(ranges))
    run = runner.invoke(app, ["calibrate", str(ranges), "--out", str(ranges), "--subsets", "2"])
    assert run.exit_code == 2
    assert "--out" in run.output and "input" in run.output
    assert _digest(Path(ranges)) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ranges.csv"]


def test_calibrate_refuses_a_side_file_that_is_its_input(tmp_path):
    # --out dev.yaml also writes dev-sample-size.csv: that must not be the measured ranges
    ranges = shutil.copy(DATA / "dw1000_static_slice.csv", tmp_path / "dev-sample-size.csv")
    before = _digest(Path(ranges))
    run = runner.invoke(app, ["calibrate", str(ranges), "--out", str(tmp_path / "dev.yaml"), "--subsets", "2"])
    assert run.exit_code == 2 and "sample-size.csv" in run.output
    assert _digest(Path(ranges)) == before


def test_calibrate_refuses_a_directory_as_output(tmp_path):
    ranges = shutil.copy(DATA / "dw1000_static_slice.csv", tmp_path / "ranges.csv")
    (tmp_path / "out").mkdir()
    run = runner.invoke(app, ["calibrate", str(ranges), "--out", str(tmp_path / "out")])
    assert run.exit_code == 2 and "directory" in run.output


def _tiny_file(tmp_path: Path, tiny_data: dict) -> Path:
    path = tmp_path / "site" / "my-site.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(tiny_data))
    return path


def test_design_refuses_a_results_folder_that_holds_its_scenario(tmp_path, tiny_data):
    scenario = _tiny_file(tmp_path, tiny_data)
    before = _digest(scenario)
    for out in (scenario.parent, tmp_path):
        run = runner.invoke(app, ["design", str(scenario), "--out", str(out), "--no-figures"])
        assert run.exit_code == 2, run.output
        assert "holds an input" in run.output
    assert _digest(scenario) == before
    assert sorted(p.name for p in scenario.parent.iterdir()) == ["my-site.yaml"]


def test_design_refuses_a_device_file_inside_the_results_folder(tmp_path, tiny_data):
    devices = tmp_path / "out"
    devices.mkdir()
    device = devices / "mine.yaml"
    device.write_text((Path(__file__).resolve().parents[2] / "src/anchorplan/data/devices/ubisense.yaml").read_text()
                      .replace("name: ubisense", "name: mine"))
    tiny_data["devices"] = [{"file": "out/mine.yaml"}]
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(tiny_data))
    run = runner.invoke(app, ["design", str(scenario), "--out", str(devices), "--no-figures"])
    assert run.exit_code == 2 and "mine.yaml" in run.output
    assert device.exists()


def test_design_replaces_only_empty_or_earlier_results_folders(tmp_path, tiny_data):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(tiny_data))
    documents = tmp_path / "documents"
    documents.mkdir()
    (documents / "thesis.tex").write_text("precious")
    run = runner.invoke(app, ["design", str(scenario), "--out", str(documents), "--no-figures"])
    assert run.exit_code == 2 and "neither empty nor an anchorplan results folder" in run.output
    assert (documents / "thesis.tex").read_text() == "precious"
    # a results folder from an earlier run is replaced, as documented
    out = tmp_path / "results"
    for _ in range(2):
        run = runner.invoke(app, ["design", str(scenario), "--out", str(out), "--no-figures"])
        assert run.exit_code == 0, run.output
    assert (out / "summary.json").is_file()


def test_validate_refuses_to_write_over_its_measurements(tmp_path):
    # an experiment whose measurement file has the name of one of validate's outputs
    from anchorplan.validation import load_experiment

    bundled = load_experiment("paper-static-validation")
    measured = tmp_path / "static_points.csv"
    rows = ["point,anchor,range"] + [f"{p},{a},{3.0 + 0.01 * i}" for i, p in enumerate(bundled.static.points)
                                      for a in bundled.anchors for _ in range(3)]
    measured.write_text("\n".join(rows) + "\n")
    before = _digest(measured)
    data = bundled.model_dump(mode="json")
    data["static"]["measurements"] = "static_points.csv"
    data["simulation"]["bias_realisations"] = 2
    data["simulation"]["repeats"] = 5
    experiment = tmp_path / "exp.yaml"
    experiment.write_text(yaml.safe_dump(data))
    run = runner.invoke(app, ["validate", str(experiment), "--out", str(tmp_path), "--no-figures"])
    assert run.exit_code == 2, run.output
    assert "static_points.csv" in run.output and "input" in run.output
    assert _digest(measured) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["exp.yaml", "static_points.csv"]


def test_design_refuses_an_output_folder_that_cannot_be_created(tmp_path, tiny_data):
    # a file where a parent folder should be: refused before the simulation, nothing written
    scenario = _tiny_file(tmp_path, tiny_data)
    (tmp_path / "blocker").write_text("not a folder")
    run = runner.invoke(app, ["design", str(scenario), "--out", str(tmp_path / "blocker" / "deeper" / "out")])
    assert run.exit_code == 2, run.output
    assert "--out" in run.output and "blocker" in run.output and "not a folder" in run.output
    assert "Traceback" not in run.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["blocker", "site"]


def test_calibrate_refuses_an_output_file_that_cannot_be_created(tmp_path):
    ranges = shutil.copy(DATA / "dw1000_static_slice.csv", tmp_path / "ranges.csv")
    (tmp_path / "blocker").write_text("not a folder")
    run = runner.invoke(app, ["calibrate", str(ranges), "--out", str(tmp_path / "blocker" / "dev.yaml")])
    assert run.exit_code == 2 and "--out" in run.output and "not a folder" in run.output
