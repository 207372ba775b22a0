"""CLI command ``report``: rebuild ``report.html`` from a results folder, without simulating."""

from __future__ import annotations

import time
from pathlib import Path

import typer

from anchorplan.frontends._app import app, console, reports_input_errors


@app.command()
@reports_input_errors
def report(
    results_dir: Path = typer.Argument(..., help="Results folder written by 'anchorplan design'."),
) -> None:
    """Rebuild RESULTS_DIR/report.html (interactive, self-contained) from the folder's files
    (a design's results, or a validation's when the folder holds validation.json and no scenario.yaml)."""
    from anchorplan._errors import InputError

    if not results_dir.is_dir():
        raise InputError("RESULTS_DIR", str(results_dir), "no such folder")
    started = time.perf_counter()
    if (results_dir / "validation.json").is_file() and not (results_dir / "scenario.yaml").is_file():
        from anchorplan.frontends.report_validation import write_validation_report as write
    else:
        from anchorplan.frontends.report import write_report as write
    path = write(results_dir)
    console.print(f"report written to [bold]{path}[/] ({path.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - started:.2f} s)")
