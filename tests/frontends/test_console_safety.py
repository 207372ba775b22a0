"""What the CLI prints: user text never read as rich markup; a refusal is its one line alone."""

from __future__ import annotations

import json

import yaml
from typer.testing import CliRunner

from anchorplan import get_device_preset
from anchorplan.frontends.cli import app

runner = CliRunner()


def _write(tmp_path, data) -> str:
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


def test_brackets_in_scenario_and_device_names_are_printed_as_written(tiny_data, tmp_path):
    # unescaped, "[bold]" would be taken as a style and vanish from the line ("[/x]", which
    # raised rich.errors.MarkupError, is no longer a valid name: names become file names)
    lab = get_device_preset("decawave-trek1000").model_dump(mode="json") | {"name": "[lab]"}
    tiny_data |= {"name": "[bold]site", "devices": [lab]}
    out = tmp_path / "results"
    run = runner.invoke(app, ["design", _write(tmp_path, tiny_data), "--out", str(out), "--no-figures"])
    assert run.exit_code == 0, run.output
    assert "[bold]site: recommendation" in run.output
    assert "device [lab]," in run.output
    assert json.loads((out / "summary.json").read_text())  # the run completed and wrote its folder


def test_brackets_in_a_refused_value_stay_in_the_error_line(tiny_data, tmp_path):
    tiny_data["devices"] = ["[red]"]
    run = runner.invoke(app, ["design", _write(tmp_path, tiny_data), "--out", str(tmp_path / "r")])
    assert run.exit_code == 2
    assert "[red]" in run.output and "devices[0]" in run.output
    assert not (tmp_path / "r").exists()


def test_a_refusal_inside_the_run_is_not_preceded_by_a_progress_bar(tiny_data, tmp_path):
    # an option Levenberg-Marquardt does not take is refused when the run checks its solvers
    tiny_data["simulation"]["solver_options"] = {"levenberg-marquardt": {"no_such_option": 1}}
    run = runner.invoke(app, ["design", _write(tmp_path, tiny_data), "--out", str(tmp_path / "r")])
    assert run.exit_code == 2
    lines = [line for line in run.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and "no_such_option" in lines[0], run.output
    assert "simulating" not in run.output


def test_the_cli_module_loads_no_numerics_so_ctrl_c_at_start_up_meets_its_handler():
    # Ctrl-C during an import that runs before cli.py's guard would print a traceback: the
    # package and the CLI module must load without numpy, pandas, numba or scipy
    import os
    import subprocess
    import sys
    from pathlib import Path

    src = str(Path(__file__).resolve().parents[2] / "src")
    code = ("import sys, anchorplan.frontends.cli; "
            "print(sorted(m for m in ('numpy', 'pandas', 'numba', 'scipy') if m in sys.modules))")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (src, os.environ.get("PYTHONPATH")))))
    loaded = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True, timeout=120)
    assert loaded.stdout.strip() == "[]"
