"""Crash safety: a killed `design` leaves `--out` complete (old or new), and a rerun repairs all.

The subprocess cases use the harness of benchmarks/crash_safety.py (which runs the full set,
≥ 20 random SIGKILLs, before a release); here a handful, each a seeded moment or a named
fault point, so that CI stays fast.
"""

from __future__ import annotations

import importlib.util
import os
import random
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from anchorplan.frontends.results import repair_folder, replace_folder

HARNESS_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "crash_safety.py"
_spec = importlib.util.spec_from_file_location("crash_safety_harness", HARNESS_PATH)
harness = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = harness  # a dataclass looks its module up there
_spec.loader.exec_module(harness)

posix_only = pytest.mark.skipif(os.name != "posix", reason="signals and fork as on POSIX")


def _dead_pid() -> int:
    """The pid of a process that has ended and been reaped."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _folder(path: Path, text: str) -> Path:
    path.mkdir()
    (path / "summary.json").write_text(text)
    return path


# --- repair: what a killed run leaves, in-process -------------------------------------------


def test_repair_deletes_a_dead_runs_folders_and_keeps_a_live_runs(tmp_path):
    out = _folder(tmp_path / "out", "current")
    dead, alive = _dead_pid(), os.getppid()
    for kind in ("staging", "old", "trash"):
        _folder(tmp_path / f".out.{kind}-{dead}-0a1b", kind)
    live = _folder(tmp_path / f".out.staging-{alive}-0c", "being filled")
    _folder(tmp_path / ".out.old", "legacy retired folder")
    unrelated = _folder(tmp_path / ".out.staging-notapid", "not ours")
    repair_folder(out)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, live.name, unrelated.name])
    assert (out / "summary.json").read_text() == "current"


def test_repair_restores_a_folder_retired_by_a_killed_swap(tmp_path):
    dead = _dead_pid()
    _folder(tmp_path / f".out.old-{dead}-0a", "old results")
    _folder(tmp_path / f".out.staging-{dead}-0b", "new results, never swapped in")
    repair_folder(tmp_path / "out")
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    assert (tmp_path / "out" / "summary.json").read_text() == "old results"


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2-exchange", "portable"])
def test_replace_folder_swaps_in_the_new_folder_and_leaves_nothing_beside_it(tmp_path, monkeypatch, exchange):
    import anchorplan.frontends.results as results

    if not exchange:
        monkeypatch.setattr(results, "_exchange", lambda a, b: False)
    out = _folder(tmp_path / "out", "old")
    replace_folder(out, lambda staging: (staging / "summary.json").write_text("new"))
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    assert (out / "summary.json").read_text() == "new"


def test_replace_folder_keeps_the_old_folder_when_filling_fails(tmp_path):
    out = _folder(tmp_path / "out", "old")

    def fail(staging: Path) -> None:
        (staging / "summary.json").write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        replace_folder(out, fail)
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    assert (out / "summary.json").read_text() == "old"


# --- killed subprocesses ---------------------------------------------------------------------


_PREPARED: dict = {}


@pytest.fixture
def setup(tiny_data, tmp_path_factory):
    """The scenario file, an older results folder and the reference run: made once per session."""
    if not _PREPARED:
        _PREPARED.update(harness.prepare(tmp_path_factory.mktemp("crash"), tiny_data))
    return _PREPARED


def _cases(seconds: float) -> list:
    rng = random.Random(20261215)
    kill = signal.SIGKILL
    return [
        harness.Case(kill, fault="checkpoint:2"),  # inside a checkpoint write, no results yet
        harness.Case(kill, fault="swap:2", old_folder=True),  # exchanged, the old folder not yet deleted
        harness.Case(kill, fault="swap:2", old_folder=True, portable=True),  # the moment with no --out
        harness.Case(kill, fault="swap:3", old_folder=True, portable=True),
        harness.Case(kill, delay=rng.uniform(0.3, seconds), old_folder=True),
        harness.Case(kill, delay=rng.uniform(0.3, seconds)),
        harness.Case(signal.SIGTERM, delay=rng.uniform(0.3, seconds), old_folder=True),
    ]


@posix_only
@pytest.mark.parametrize("index", range(7))
def test_a_killed_design_leaves_a_complete_folder_and_the_rerun_is_identical(setup, tmp_path, index):
    case = _cases(setup["seconds"])[index]
    outcome = harness.try_case(case, tmp_path, setup)
    assert outcome["safe"], f"{case.moment}: --out is {outcome['state']}"
    if case.fault:
        assert outcome["rc"] == -signal.SIGKILL, outcome["stderr"]  # the fault point was reached
    assert outcome["identical"], outcome["rerun_stderr"]
    assert outcome["remains"] == []


@posix_only
@pytest.mark.parametrize("delay", [0.1, 0.3], ids=["importing-the-cli", "importing-numpy-reading-the-scenario"])
def test_ctrl_c_at_startup_prints_one_line_and_exits_130(setup, tmp_path, delay):
    # SIGINT from a timer started by the child's first line: the moment counts from the end
    # of Python's own start-up (site), which no program can guard, however loaded the machine
    timer = ("import os, signal; signal.signal(signal.SIGALRM, lambda *_: os.kill(os.getpid(), signal.SIGINT)); "
             f"signal.setitimer(signal.ITIMER_REAL, {delay}); ")
    argv = harness.command(setup["scenario"], tmp_path / "out")
    argv[2] = timer + argv[2]
    rc, err = harness.run(argv, harness.environment())
    assert rc == 130, err
    assert "Traceback" not in err and len([line for line in err.splitlines() if line.strip()]) == 1, err
    assert "interrupted" in err
    assert list(tmp_path.iterdir()) == []


# --- validate: the same staging, whole swap where it loses nothing ----------------------------


def test_validate_replaces_its_own_earlier_folder_in_one_swap(tmp_path):
    from typer.testing import CliRunner

    from anchorplan.frontends.cli import app

    out = tmp_path / "static"
    command = ["validate", "paper-static-validation", "--out", str(out), "--no-figures"]
    first = CliRunner().invoke(app, command)
    assert first.exit_code == 0, first.output
    files, inode = harness.digests(out), out.stat().st_ino
    again = CliRunner().invoke(app, command)
    assert again.exit_code == 0, again.output
    assert harness.digests(out) == files and out.stat().st_ino != inode  # a new folder, same files
    assert [p.name for p in tmp_path.iterdir()] == ["static"]


@pytest.mark.parametrize("extra", [None, "notes.txt"], ids=["own-folder", "with-a-users-file"])
def test_staged_files_swap_in_whole_only_where_that_loses_nothing(tmp_path, extra):
    from anchorplan.frontends._cli_measure import _place_folder
    from anchorplan.frontends.results import staging_folder

    out = _folder(tmp_path / "out", "old")
    if extra:
        (out / extra).write_text("mine")
    inode = out.stat().st_ino
    with staging_folder(out) as staging:
        (staging / "summary.json").write_text("new")
        _place_folder(staging, out, {"summary.json"})
    assert (out / "summary.json").read_text() == "new"
    assert (out.stat().st_ino == inode) == bool(extra)  # swapped whole only without the user's file
    assert not extra or (out / extra).read_text() == "mine"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
