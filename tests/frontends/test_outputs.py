"""Result files: complete, loadable, identical for the same seed."""

import hashlib
import json

import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

import anchorplan as ap
from anchorplan.frontends.cli import app

runner = CliRunner()


def _digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_results_folder_contents(tiny_scenario, tmp_path):
    result = ap.design(tiny_scenario)
    folder = result.save(tmp_path / "out")
    names = {p.name for p in folder.iterdir()}
    assert {"scenario.yaml", "summary.json", "combinations.csv", "errors.parquet", "layouts.csv",
            "ecdf_curves.png", "coverage_vs_anchors_0.3m.png", "layout_even-fill.png"} <= names
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["recommendations"][0]["n_anchors"] == result.best.n_anchors
    table = pd.read_csv(folder / "combinations.csv")
    assert len(table) == len(result.combinations) and "F_low_0.3" in table
    errors = pd.read_parquet(folder / "errors.parquet")
    assert len(errors) == len(result.combinations) * len(result.tag_positions)
    resolved = yaml.safe_load((folder / "scenario.yaml").read_text())
    assert resolved["seed"] == 11 and resolved["devices"][0]["accuracy"] == 0.1
    # the resolved scenario reproduces the run
    again = ap.design(ap.Scenario.model_validate(resolved))
    pd.testing.assert_frame_equal(again.combinations, result.combinations)


def test_same_seed_gives_identical_files(tiny_data, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(tiny_data))
    for name in ("a", "b"):
        outcome = runner.invoke(app, ["design", str(path), "--out", str(tmp_path / name), "--no-figures", "--seed", "5"])
        assert outcome.exit_code == 0, outcome.output
    for name in ("combinations.csv", "errors.parquet", "summary.json", "scenario.yaml"):
        assert _digest(tmp_path / "a" / name) == _digest(tmp_path / "b" / name), name
    assert not (tmp_path / "a.partial").exists()


def test_rerun_replaces_folder_only_when_complete(tiny_scenario, tmp_path):
    result = ap.design(tiny_scenario)
    folder = result.save(tmp_path / "out", figures=False)
    (folder / "stale.txt").write_text("old")

    def failing(_result, _staging):
        raise RuntimeError("disk full")

    try:
        ap.write_results(result, folder, figures=False, extra=failing)
    except RuntimeError:
        pass
    assert (folder / "stale.txt").exists()  # the old folder survives a failed write
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    result.save(folder, figures=False)
    assert not (folder / "stale.txt").exists()


def test_example_and_devices_commands():
    listing = runner.invoke(app, ["example"])
    assert listing.exit_code == 0 and "small-office" in listing.output
    text = runner.invoke(app, ["example", "small-office"]).output
    assert yaml.safe_load(text)["name"] == "small-office"
    devices = runner.invoke(app, ["devices"], terminal_width=200)
    assert devices.exit_code == 0
    for name in ("decawave-trek1000", "bespoon", "ubisense"):
        assert name in devices.output


POOL_SCRIPT = """
import multiprocessing
import sys

import pytest
import yaml


def save(arguments):
    import anchorplan as ap

    scenario, folder = arguments
    return sorted(p.name for p in ap.design(ap.load_scenario(scenario)).save(folder, figures=True).iterdir())


if __name__ == "__main__":
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        print(" ".join(pool.map(save, [(sys.argv[1], sys.argv[2])])[0]))
"""


def test_results_can_be_saved_inside_a_pool_worker(tiny_data, tmp_path):
    # a pool worker is daemonic and may not start the forked figure and report writers: they run in
    # turn there; the pool runs in a fresh interpreter (no fork of this multi-threaded test process)
    import os
    import subprocess
    import sys
    from pathlib import Path

    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(yaml.safe_dump(tiny_data))
    script = tmp_path / "pool.py"
    script.write_text(POOL_SCRIPT)
    src = str(Path(__file__).resolve().parents[2] / "src")
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run([sys.executable, str(script), str(scenario), str(tmp_path / "out")], env=environment,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    names = run.stdout.split()
    assert "summary.json" in names and "report.html" in names and "ecdf_curves.png" in names


def test_ctrl_c_while_waiting_for_the_writers_stops_them_first(tmp_path):
    # the staging folder is deleted right after: no writer may still be running then
    import multiprocessing
    import signal
    import time

    from anchorplan.frontends.results import run_side_by_side

    if "fork" not in multiprocessing.get_all_start_methods():
        return
    marker = tmp_path / "late.txt"

    def slow_writer():
        time.sleep(3)
        marker.write_text("written after the parent gave up")

    previous = signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    signal.setitimer(signal.ITIMER_REAL, 0.5)  # Ctrl-C while the parent waits in join()
    try:
        with pytest.raises(KeyboardInterrupt):
            run_side_by_side([lambda: None, slow_writer])
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert multiprocessing.active_children() == []
    time.sleep(3.5)
    assert not marker.exists()
