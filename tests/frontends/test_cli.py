"""The entry point ends the process itself (cli.leave): what a normal exit does for others still happens."""

import subprocess
import sys
from pathlib import Path

import pytest

SRC = str(Path(__file__).resolve().parents[2] / "src")


def _run(code: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *args], env={"PYTHONPATH": SRC, "PATH": "/usr/bin:/bin"},
                          capture_output=True, text=True, timeout=120)


LEAVE = """
import atexit, sys, threading, time
from anchorplan.frontends.cli import leave
out = sys.argv[1]
def late():
    time.sleep(0.2)
    open(out + ".thread", "w").write("joined")
threading.Thread(target=late).start()  # not a daemon: a normal exit waits for it
atexit.register(lambda: open(out + ".atexit", "w").write("ran"))
print("buffered, not flushed", end="")
leave({code})
"""


@pytest.mark.parametrize(("code", "status"), [(None, 0), (0, 0), (2, 2), (130, 130), ("'no such scenario'", 1)])
def test_leave_joins_threads_runs_exit_functions_flushes_and_exits_with_the_code(tmp_path, code, status):
    run = _run(LEAVE.format(code=code), str(tmp_path / "marker"))
    assert run.returncode == status
    assert run.stdout == "buffered, not flushed"
    assert (tmp_path / "marker.thread").read_text() == "joined"
    assert (tmp_path / "marker.atexit").read_text() == "ran"
    if status == 1:
        assert run.stderr.strip() == "no such scenario"


def test_main_ends_the_process_with_the_command_exit_code(tmp_path):
    main = "from anchorplan.frontends.cli import main; main(); print('not reached')"
    bad = _run(main, "design", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "out"))
    assert bad.returncode == 2
    assert "error:" in bad.stderr and "Traceback" not in bad.stderr
    assert "not reached" not in bad.stdout
    assert not (tmp_path / "out").exists()
    listing = _run(main, "devices")
    assert listing.returncode == 0
    assert "decawave" in listing.stdout.lower() and "not reached" not in listing.stdout
