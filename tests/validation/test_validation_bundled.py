"""The paper's bundled setups, the ``validate`` command, and the real DW1000 dynamic slice."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml
from typer.testing import CliRunner

import validation_synthetic as synthetic
from anchorplan.calibration import calibrate_device
from anchorplan.frontends.cli import app
from anchorplan.validation import experiment_names, load_experiment, plan_route, validate

DATA = Path(__file__).resolve().parents[1] / "data"


def _quick(name: str):
    """A bundled experiment with fewer accuracy realisations (the shape of the result is the same)."""
    experiment = load_experiment(name)
    return experiment.model_copy(update={"simulation": experiment.simulation.model_copy(update={"bias_realisations": 3})})


def test_bundled_experiments_are_listed():
    assert {"paper-static-validation", "paper-dynamic-validation"} <= set(experiment_names())


def test_paper_dynamic_route_counts_2540_localizations():
    experiment = load_experiment("paper-dynamic-validation")
    route = plan_route(experiment.dynamic, experiment.tag_height)
    assert [index.size for _, _, index in route.legs] == [320, 754, 320, 754]
    assert route.positions.shape[0] == 320 + 754 + 320 + 754 - 4  # corners once
    assert route.n_localizations == 2540
    # Consecutive legs share their corner; the closed route ends where it starts.
    legs = route.legs
    assert all(a[2][-1] == b[2][0] for a, b in zip(legs, legs[1:])) and legs[-1][2][-1] == legs[0][2][0]
    assert np.allclose(route.positions[legs[1][2][0]], [19.0, 3.3, 1.0])


def test_paper_dynamic_prediction_has_every_part():
    result = validate(_quick("paper-dynamic-validation"))
    assert result.is_prediction and "prediction only" in result.notes[0]
    assert [p.name for p in result.dynamic.paths] == ["path1", "path2", "path3", "path4"]
    assert [p.simulated.n for p in result.dynamic.paths] == [320, 754, 320, 754]
    assert [w.simulated.n for w in result.dynamic.waypoints] == [100] * 4
    assert all(p.measured is None and p.compatible is None for p in result.dynamic.paths)
    assert result.dynamic.n_localizations == 2540


def test_paper_static_prediction(tmp_path):
    result = validate(_quick("paper-static-validation"))
    assert [p.name for p in result.static.points] == [f"T{i}" for i in range(1, 11)]
    assert all(p.simulated.n == 100 for p in result.static.points)
    # The paper's simulated mean error is 0.20 m; the chosen anchor corners give the same order.
    assert 0.1 < result.static.simulated.mean < 0.4


def test_validate_command_by_name_writes_prediction(tmp_path):
    out = tmp_path / "static"
    run = CliRunner().invoke(app, ["validate", "paper-static-validation", "--out", str(out)])
    assert run.exit_code == 0, run.output
    assert "prediction only" in run.output
    summary = json.loads((out / "validation.json").read_text())
    assert summary["prediction_only"] is True and len(summary["static"]["points"]) == 10
    assert {"static_points.csv", "static_localizations.csv", "static_errors.png"} <= {p.name for p in out.iterdir()}


def test_validate_command_writes_every_dynamic_file(tmp_path):
    out = tmp_path / "dyn"
    run = CliRunner().invoke(app, ["validate", str(synthetic.write_dynamic(tmp_path)), "--out", str(out)])
    assert run.exit_code == 0, run.output
    assert "compatible" in run.output
    names = {p.name for p in out.iterdir()}
    assert names == {"validation.json", "epochs.csv", "waypoints.csv", "paths.csv", "path_fits.csv", "path_points.csv",
                     "paths.png", "waypoints.png", "errors_vs_time.png", "trajectory.png", "report.html"}
    summary = json.loads((out / "validation.json").read_text())
    assert summary["dynamic"]["compatible_paths"] == {"compatible": 2, "compared": 2}


def test_validate_command_refuses_bad_files_and_writes_nothing(tmp_path):
    experiment = synthetic.write_dynamic(tmp_path)
    (tmp_path / "truth.csv").write_text("time,x,y,z\n0,0,0,1\n0,1,0,1\n")
    out = tmp_path / "results"
    run = CliRunner().invoke(app, ["validate", str(experiment), "--out", str(out)])
    assert run.exit_code == 2
    assert "truth.csv" in run.output and "row 3, column 'time'" in run.output
    assert "Traceback" not in run.output
    assert not out.exists()
    assert not any(p.name.startswith(".") for p in tmp_path.iterdir())


def test_real_dw1000_dynamic_slice(tmp_path):
    """Calibrate on the static slice, validate the dynamic slice against that prediction."""
    calibration = calibrate_device(DATA / "dw1000_static_slice.csv", name="dw1000")
    device_file = tmp_path / "dw1000.yaml"
    device_file.write_text(yaml.safe_dump(calibration.device_file_data()))
    anchors = yaml.safe_load((DATA / "dw1000_dynamic_anchors.yaml").read_text())["anchors"]
    experiment = {
        "name": "dw1000-slice", "anchors": anchors, "device": {"file": str(device_file), "condition": "LOS"},
        "tag_height": 1.13, "simulation": {"bias_realisations": 5},
        "dynamic": {"trajectory": str(DATA / "dw1000_dynamic_trajectory.csv"),
                    "measurements": str(DATA / "dw1000_dynamic_measurements.csv"), "epoch_window": 0.05},
    }
    path = tmp_path / "experiment.yaml"
    path.write_text(yaml.safe_dump(experiment))
    result = validate(path)
    dynamic = result.dynamic
    # 35 s of 10 Hz rounds: about 350 epochs, three in four with all four anchors.
    assert 300 <= len(dynamic.epochs) <= 360
    assert (dynamic.epochs["n_anchors"] == 4).mean() > 0.7
    # Real errors are decimetres to a metre with this anchor cluster; the prediction is of the same order.
    assert 0.05 < dynamic.measured_summary["median_error"] < 1.5
    assert 0.2 < dynamic.simulated_summary["median_error"] / dynamic.measured_summary["median_error"] < 5
