"""A run that cannot finish for a reason outside its input: one line, exit code 1, no traceback."""

from __future__ import annotations

import errno

import pytest
import typer
from typer.testing import CliRunner

from anchorplan._errors import RunError
from anchorplan.frontends._app import EXIT_FAILED, reports_input_errors


def _command(exc: BaseException):
    application = typer.Typer()

    @application.command()
    @reports_input_errors
    def fails() -> None:
        raise exc

    return application


@pytest.mark.parametrize("exc, shown", [
    (RunError("a worker process ended abruptly (killed by SIGKILL);\n 3 of 9 tasks had finished"),
     "error: a worker process ended abruptly (killed by SIGKILL); 3 of 9 tasks had finished"),
    (OSError(errno.ENOSPC, "No space left on device", "/data/out/errors.parquet"),
     "error: No space left on device: /data/out/errors.parquet; nothing half-written was left"),
])
def test_a_failed_run_is_one_line_and_exit_code_1(exc, shown):
    outcome = CliRunner().invoke(_command(exc), [])
    assert outcome.exit_code == EXIT_FAILED == 1
    lines = [line for line in outcome.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(shown), outcome.output
    assert "Traceback" not in outcome.output


def test_report_rewrites_its_file_whole_or_not_at_all(tmp_path, monkeypatch):
    from anchorplan.frontends.report import write_whole

    target = tmp_path / "report.html"
    target.write_text("old report", encoding="utf-8")

    def no_space(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(self))

    monkeypatch.setattr(type(target), "write_text", no_space)
    with pytest.raises(OSError):
        write_whole(target, "new report")
    monkeypatch.undo()
    assert target.read_text(encoding="utf-8") == "old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]
    write_whole(target, "new report")
    assert target.read_text(encoding="utf-8") == "new report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]


def test_ctrl_c_while_writing_says_what_the_results_folder_holds(tmp_path, tiny_data, monkeypatch):
    import yaml

    from anchorplan.frontends import results
    from anchorplan.frontends.cli import app

    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(tiny_data))
    out = tmp_path / "results"
    command = ["design", str(scenario), "--out", str(out), "--no-figures", "--no-report"]
    real_write_results = results.write_results

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(results, "write_results", interrupted)
    for expected in (f"interrupted while writing: nothing written to {out}",  # none there yet
                     f"interrupted while writing: {out} holds its complete old results or the new ones"):
        outcome = CliRunner().invoke(app, command)
        assert outcome.exit_code == 130, outcome.output
        lines = [line for line in outcome.output.splitlines() if line.strip()]
        assert lines[-1].startswith(expected) and "Traceback" not in outcome.output, outcome.output
        assert "rerun the same command" in lines[-1]
        monkeypatch.setattr(results, "write_results", real_write_results)
        assert CliRunner().invoke(app, command).exit_code == 0  # an earlier folder for the second round
        monkeypatch.setattr(results, "write_results", interrupted)
