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
    """Rebuild RESULTS_DIR/report.html (interactive, self-contained) from the folder's files."""
    from anchorplan._errors import InputError
    from anchorplan.frontends.report import write_report

    if not results_dir.is_dir():
        raise InputError("RESULTS_DIR", str(results_dir), "no such folder")
    started = time.perf_counter()
    path = write_report(results_dir)
    console.print(f"report written to [bold]{path}[/] ({path.stat().st_size / 1e6:.1f} MB, {time.perf_counter() - started:.2f} s)")
