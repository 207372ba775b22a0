"""Bad experiment values refused by field; run sizes checked before simulating; ``--drop-invalid``."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import validation_synthetic as synthetic
from anchorplan._errors import InputError
from anchorplan.frontends.cli import app
from anchorplan.validation import load_experiment, validate
from anchorplan.validation._limits import MAX_LOCALIZATIONS

PREDICTION = {
    "name": "small", "anchors": synthetic.ANCHORS, "device": synthetic.device(), "solver": "levenberg-marquardt",
    "simulation": {"repeats": 3, "bias_realisations": 2},
    "static": {"points": {"P1": [4.0, 3.0, 1.2], "P2": [10.0, 5.0, 1.0]}},
}
ROUTE = {
    **{k: v for k, v in PREDICTION.items() if k != "static"}, "tag_height": 1.0,
    "dynamic": {"waypoints": {"W1": [2.0, 2.0, 1.0], "W2": {"x": 18.0, "y": 2.0, "z": 1.0}},
                "route": {"speed": 1.0, "sample_interval": 1.0, "waypoint_repeats": 2}},
}


def write_experiment(folder: Path, data: dict) -> Path:
    path = folder / "experiment.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def changed(base: dict, path: tuple, value) -> dict:
    data = copy.deepcopy(base)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


@pytest.mark.parametrize(
    ("base", "path", "value", "field", "reason"),
    [
        (PREDICTION, ("anchors", "A1", 0), float("nan"), "anchors.A1.0", "finite number"),
        (PREDICTION, ("anchors", "A2", 2), float("inf"), "anchors.A2.2", "finite number"),
        (PREDICTION, ("static", "points", "P1", 1), -float("inf"), "static.points.P1.1", "finite number"),
        (ROUTE, ("dynamic", "waypoints", "W2", "z"), 1e30, "dynamic.waypoints.W2.z", "less than or equal to 1000000"),
        (PREDICTION, ("simulation", "bias_realisations"), 2**63, "simulation.bias_realisations", "less than or equal to 10000"),
        (PREDICTION, ("simulation", "repeats"), "10", "simulation.repeats", "valid integer"),
        (PREDICTION, ("simulation", "repeats"), True, "simulation.repeats", "valid integer"),
        (PREDICTION, ("simulation", "seed"), 2**64, "simulation.seed", "less than or equal to 18446744073709551615"),
        (PREDICTION, ("comparison",), {"coverage_factor": "3"}, "comparison.coverage_factor", "not the text '3'"),
        (PREDICTION, ("tag_height",), "1e3", "tag_height", "write 1.0e3"),
        (ROUTE, ("dynamic", "route", "closed"), "yes", "dynamic.route.closed", "valid boolean"),
        (ROUTE, ("dynamic", "route", "speed"), float("nan"), "dynamic.route.speed", "finite number"),
    ],
)
def test_non_finite_coerced_or_huge_values_are_refused_by_field(tmp_path, base, path, value, field, reason):
    with pytest.raises(InputError) as info:
        load_experiment(write_experiment(tmp_path, changed(base, path, value)))
    assert info.value.field == field
    assert reason in info.value.reason


def test_two_anchor_ids_that_read_the_same_are_refused_naming_both(tmp_path):
    data = copy.deepcopy(PREDICTION)
    data["anchors"] = {**data["anchors"], 7: [5.0, 5.0, 3.0], "7": [6.0, 5.0, 3.0]}
    with pytest.raises(InputError) as info:
        load_experiment(write_experiment(tmp_path, data))
    assert info.value.field == "anchors" and "ids 7 and '7' are both '7'" in info.value.reason


def test_a_run_too_large_stops_before_simulating_naming_its_size(tmp_path):
    repeats, realisations = 100_000, 100
    data = changed(changed(PREDICTION, ("simulation", "repeats"), repeats), ("simulation", "bias_realisations"), realisations)
    with pytest.raises(InputError) as info:
        validate(write_experiment(tmp_path, data))
    size = 2 * repeats * realisations  # 2 points
    assert info.value.field == "simulation.repeats"
    assert f"= {size:,} simulated localizations, {size / MAX_LOCALIZATIONS:.3g} × the limit" in info.value.reason


def test_a_route_too_dense_stops_before_sampling(tmp_path):
    data = changed(ROUTE, ("dynamic", "route", "sample_interval"), 1e-9)
    with pytest.raises(InputError) as info:
        validate(write_experiment(tmp_path, data))
    # 16 m out and back at 1 m/s every 1e-9 s: 2 × 1.6e10 route points.
    assert info.value.field == "dynamic.route.sample_interval" and "= 32,000,000,000 simulated localizations" in info.value.reason


def _static_with_dropouts(tmp_path: Path) -> tuple[Path, Path, dict[int, str]]:
    experiment = synthetic.write_static(tmp_path, epochs=5)
    lines = (tmp_path / "static.csv").read_text().splitlines()
    bad = {3: "0", 9: "nan", 17: "5000"}  # rows 4, 10, 18 of the file
    clean = [line for i, line in enumerate(lines) if i not in bad]
    for i, value in bad.items():
        point, anchor, _, sample = lines[i].split(",")
        lines[i] = ",".join([point, anchor, value, sample])
    (tmp_path / "static.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "clean.csv").write_text("\n".join(clean) + "\n")
    data = yaml.safe_load(experiment.read_text())
    data["static"]["measurements"] = "clean.csv"
    clean_experiment = tmp_path / "clean.yaml"
    clean_experiment.write_text(yaml.safe_dump(data))
    anchors = {i: lines[i].split(",")[1] for i in bad}
    return experiment, clean_experiment, anchors


def test_static_dropouts_stop_with_row_and_column_without_the_flag(tmp_path):
    experiment, _, _ = _static_with_dropouts(tmp_path)
    with pytest.raises(InputError) as info:
        validate(experiment)
    assert info.value.field == "row 4, column 'range'" and info.value.source.endswith("static.csv")


def test_drop_invalid_in_validate_is_counted_and_equals_removing_the_rows(tmp_path):
    experiment, clean, anchors = _static_with_dropouts(tmp_path)
    out = tmp_path / "out"
    run = CliRunner().invoke(app, ["validate", str(experiment), "--out", str(out), "--no-figures", "--drop-invalid"])
    assert run.exit_code == 0, run.output
    summary = json.loads((out / "validation.json").read_text())
    expected: dict[str, dict[str, int]] = {}
    for i, reason in zip(sorted(anchors), ("not positive", "not a number", "implausible")):
        expected.setdefault(anchors[i], {})[reason] = expected.get(anchors[i], {}).get(reason, 0) + 1
    report = summary["invalid_ranges"]
    assert (report["dropped"], report["of"], report["by_anchor"]) == (3, 120, expected)
    assert any("--drop-invalid: dropped 3 of 120 ranges" in note for note in summary["notes"])
    assert "dropped 3 of 120" in " ".join(run.stdout.split())
    # With a sample column the epochs are the same as the file without those rows: same numbers.
    reference = validate(clean)
    dropped = validate(experiment, drop_invalid=True)
    for a, b in zip(dropped.static.points, reference.static.points):
        assert a.measured.mean == b.measured.mean and np.array_equal(a.simulated.mean, b.simulated.mean)


def test_dynamic_drop_invalid_drops_rows_and_reports_them(tmp_path):
    experiment = synthetic.write_dynamic(tmp_path)
    lines = (tmp_path / "ranges.csv").read_text().splitlines()
    time, anchor, _ = lines[5].split(",")
    lines[5] = f"{time},{anchor},0"
    (tmp_path / "ranges.csv").write_text("\n".join(lines) + "\n")
    result = validate(experiment, drop_invalid=True)
    assert result.dropped.counts() == {anchor: {"not positive": 1}}
    assert result.summary()["invalid_ranges"]["of"] == len(lines) - 1
    assert "invalid_ranges" not in validate(synthetic.write_dynamic(tmp_path)).summary()
