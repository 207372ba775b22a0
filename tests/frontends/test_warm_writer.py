"""The warm writer: a process forked before the simulation that runs the writing tasks later."""

from __future__ import annotations

import functools
import os
import signal
import time

import pytest

from anchorplan.frontends import _warm_writer
from anchorplan.frontends._warm_writer import WarmWriter, take_warm_writer, warm_writer
from anchorplan.frontends.results import WriterTask, run_side_by_side

posix_only = pytest.mark.skipif(not _warm_writer.can_fork_writers(), reason="needs fork and two cores")


def _write(path: str, text: str) -> None:
    with open(path, "w") as file:
        file.write(f"{text} {os.getpid()}")


def _fail() -> None:
    raise ValueError("this writer fails")


def _slow_write(path: str) -> None:
    time.sleep(3)
    _write(path, "written after the command gave up")


def _reaped(pid: int) -> bool:
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


@posix_only
def test_the_tasks_run_in_the_writer_side_by_side_and_it_is_reaped(tmp_path):
    writer = WarmWriter(["json"])
    paths = [tmp_path / f"{k}.txt" for k in range(3)]
    assert writer.run([functools.partial(_write, str(p), f"task {k}") for k, p in enumerate(paths)])
    pids = [int(p.read_text().split()[-1]) for p in paths]
    assert pids[0] == writer.pid  # the first task in the writer itself, the others in processes it forked
    assert len(set(pids)) == 3 and os.getpid() not in pids
    assert _reaped(writer.pid)


@posix_only
def test_a_failing_task_fails_the_run(tmp_path, capfd):
    writer = WarmWriter([])
    with pytest.raises(RuntimeError, match="failed in a worker process"):
        writer.run([functools.partial(_write, str(tmp_path / "a.txt"), "a"), _fail])
    assert "ValueError: this writer fails" in capfd.readouterr().err
    assert _reaped(writer.pid)


@posix_only
def test_tasks_that_do_not_pickle_run_here_and_the_writer_is_stopped(tmp_path):
    target = tmp_path / "here.txt"
    with warm_writer([]):
        writer = _warm_writer._CURRENT[0]
        run_side_by_side([lambda: _write(str(target), "lambda"), lambda: None])  # lambdas do not pickle
        assert take_warm_writer() is None  # handed out once
    assert int(target.read_text().split()[-1]) == os.getpid()
    assert _reaped(writer.pid)


@posix_only
def test_an_unused_writer_is_stopped_quietly_when_the_block_ends(capfd):
    with warm_writer(["json"]):
        pid = _warm_writer._CURRENT[0].pid
    assert _reaped(pid)
    assert capfd.readouterr().err == ""


@posix_only
def test_ctrl_c_while_waiting_stops_the_writer_and_its_children_first(tmp_path):
    marker = tmp_path / "late.txt"
    writer = WarmWriter([])
    previous = signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    signal.setitimer(signal.ITIMER_REAL, 0.5)  # Ctrl-C while the command waits for the answer
    try:
        with pytest.raises(KeyboardInterrupt):
            writer.run([functools.partial(time.sleep, 0), functools.partial(_slow_write, str(marker))])
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert _reaped(writer.pid)
    time.sleep(3.5)
    assert not marker.exists()


def test_a_writer_task_is_a_named_call_that_pickles(tmp_path):
    import pickle

    task = WriterTask("os.path", "join", (str(tmp_path), "a"), {})
    assert pickle.loads(pickle.dumps(task))() == os.path.join(str(tmp_path), "a")


DESIGN_SCRIPT = """
import atexit
import sys
from anchorplan.frontends.cli import main
# main() ends the process (cli.leave), running the exit functions first
atexit.register(lambda: print("matplotlib imported here:", "matplotlib" in sys.modules))
main()
"""


@posix_only
def test_design_with_figures_draws_them_in_the_warm_writer_only(tiny_data, tmp_path):
    # a fresh interpreter, as the command runs: its own process never imports matplotlib, and the
    # files are those of the same run without the warm writer (figures drawn by the library call)
    import subprocess
    import sys
    from pathlib import Path

    import numpy as np
    import yaml
    from PIL import Image

    import anchorplan as ap

    scenario = tmp_path / "tiny.yaml"
    scenario.write_text(yaml.safe_dump(tiny_data))
    script = tmp_path / "design.py"
    script.write_text(DESIGN_SCRIPT)
    src = str(Path(__file__).resolve().parents[2] / "src")
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")])}
    run = subprocess.run([sys.executable, str(script), "design", str(scenario), "--out", str(tmp_path / "cli"), "--no-resume"],
                         env=environment, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "matplotlib imported here: False" in run.stdout
    ap.design(ap.load_scenario(scenario)).save(tmp_path / "api")
    written = sorted(p.relative_to(tmp_path / "api") for p in (tmp_path / "api").rglob("*") if p.is_file())
    assert sorted(p.relative_to(tmp_path / "cli") for p in (tmp_path / "cli").rglob("*") if p.is_file()) == written
    assert any(p.suffix == ".png" for p in written)
    for name in written:
        a, b = tmp_path / "api" / name, tmp_path / "cli" / name
        if name.suffix == ".png":
            assert np.array_equal(np.asarray(Image.open(a)), np.asarray(Image.open(b))), name
        else:
            assert a.read_bytes() == b.read_bytes(), name


def test_without_a_process_to_spare_the_command_runs_without_a_warm_writer(monkeypatch):
    def no_fork():
        raise BlockingIOError(11, "Resource temporarily unavailable")

    monkeypatch.setattr(_warm_writer, "can_fork_writers", lambda: True)
    monkeypatch.setattr(os, "fork", no_fork)
    with warm_writer(["json"]):
        assert take_warm_writer() is None


@posix_only
def test_a_writer_whose_imports_failed_leaves_the_tasks_to_the_command(tmp_path, capfd):
    writer = WarmWriter(["anchorplan.no_such_module"])
    os.waitpid(writer.pid, 0)  # it has ended (reaped here; stop() then finds nothing to wait for)
    target = tmp_path / "here.txt"
    assert not writer.run([functools.partial(_write, str(target), "here"), functools.partial(time.sleep, 0)])
    assert "No module named 'anchorplan.no_such_module'" in capfd.readouterr().err


@pytest.mark.parametrize(("arguments", "expected"), [
    (["design"], True),
    (["design", "small-office", "--out", "x", "--seed", "3"], True),
    (["design", "small-office", "--figures"], True),
    (["design", "small-office", "--no-figures"], False),
    (["design", "--help"], False),
    (["validate", "paper-static-validation"], False),
    (["devices"], False),
    ([], False),
])
def test_the_first_look_at_the_command_line_starts_a_writer_only_for_a_design_run_with_figures(arguments, expected):
    assert _warm_writer.draws_figures(arguments) is expected


def test_the_figure_writers_load_neither_numba_nor_the_kernels():
    # what the warm writer imports while the command imports and loads the kernels: numba's import
    # (≈ 0.2 s) and the kernel modules would be spent twice
    import subprocess
    import sys

    code = ("import importlib, sys\n"
            "from anchorplan.frontends._warm_writer import DESIGN_WRITER_MODULES\n"
            "for name in DESIGN_WRITER_MODULES: importlib.import_module(name)\n"
            "import anchorplan.pipeline._strategies\n"  # the site plan's candidate places
            "print(sorted(m for m in sys.modules if m == 'numba' or m.startswith(('anchorplan.positioning', "
            "'anchorplan.ranging.', 'anchorplan.placement.'))))\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"


REFUSED_SCRIPT = """
import sys
from anchorplan.frontends import _warm_writer, cli
marker, started = sys.argv[1], _warm_writer.WarmWriter.__init__
def recorded(self, modules):
    started(self, modules)
    open(marker, "w").write(str(self.pid))
_warm_writer.WarmWriter.__init__ = recorded
sys.argv = ["anchorplan", "design", "small-office", "--no-such-option"]
cli.main()
"""


@posix_only
def test_a_writer_started_for_a_command_line_that_typer_refuses_is_stopped(tmp_path):
    import subprocess
    import sys

    marker = tmp_path / "writer.pid"
    script = tmp_path / "refused.py"
    script.write_text(REFUSED_SCRIPT)
    run = subprocess.run([sys.executable, str(script), str(marker)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 2
    assert "No such option" in run.stderr and "Traceback" not in run.stderr
    pid = int(marker.read_text())  # started before typer looked at the line
    with pytest.raises(ProcessLookupError):  # stopped and reaped by the command before it ended
        os.kill(pid, 0)


_REMEMBERED: dict[str, str] = {}


def _remember(text: str) -> None:
    _REMEMBERED["text"] = f"{text} {os.getpid()}"


def _write_remembered(path: str) -> None:
    with open(path, "w") as file:
        file.write(_REMEMBERED.get("text", "nothing prepared"))


@posix_only
def test_preparations_run_in_the_writer_before_the_tasks_which_find_what_they_left(tmp_path, capfd):
    writer = WarmWriter([])
    assert writer.prepare([_fail, functools.partial(_remember, "prepared")])  # a failing one is passed over
    target = tmp_path / "found.txt"
    assert writer.run([functools.partial(_write_remembered, str(target)), functools.partial(time.sleep, 0)])
    assert target.read_text() == f"prepared {writer.pid}"  # in the writer's own process, before the tasks
    assert "this writer fails" not in capfd.readouterr().err
    assert "text" not in _REMEMBERED  # not here
    assert _reaped(writer.pid)


@posix_only
def test_a_preparation_that_would_fill_the_pipe_or_does_not_pickle_is_not_sent(tmp_path):
    writer = WarmWriter([])
    assert not writer.prepare([functools.partial(_remember, "x" * _warm_writer.PREPARE_LIMIT)])
    assert not writer.prepare([lambda: None])
    target = tmp_path / "found.txt"
    assert writer.run([functools.partial(_write_remembered, str(target)), functools.partial(time.sleep, 0)])
    assert target.read_text() == "nothing prepared"


def _touch(path: str) -> None:
    open(path, "w").close()


def _busy_in_weakref_callbacks(marker: str, seconds: float) -> None:
    # as importlib runs a weakref callback on every import: a signal's handler, run between two
    # bytecodes, then runs inside the callback nearly always, where an exception it raises is
    # printed and dropped
    import weakref

    class Thing:
        pass

    def spin(_reference: object) -> None:
        end = time.monotonic() + 0.05
        while time.monotonic() < end:
            pass

    _touch(marker)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        thing = Thing()
        reference = weakref.ref(thing, spin)  # noqa: F841  (alive until the thing dies)
        del thing


def _wait_for(path, seconds: float = 60.0) -> None:
    deadline = time.monotonic() + seconds
    while not path.exists():
        assert time.monotonic() < deadline, f"{path.name} never appeared"
        time.sleep(0.01)


def _stopped_within(writer: WarmWriter, seconds: float) -> bool:
    """Whether ``writer.stop()`` returns within ``seconds`` [s]; a stop that would wait for ever
    is ended here (the writer killed), so that the test fails rather than hangs."""
    import threading

    stopper = threading.Thread(target=writer.stop)
    stopper.start()
    stopper.join(seconds)
    if stopper.is_alive():
        os.kill(writer.pid, signal.SIGKILL)
        stopper.join()
        return False
    return True


@posix_only
def test_a_writer_stopped_inside_a_weakref_callback_ends_at_once(tmp_path, capfd):
    # CI hung here: a design refused at once stopped a writer that was still importing, the
    # SIGTERM's SystemExit was dropped in importlib's callback, and the writer waited for a
    # request while the command waited for the writer
    marker = tmp_path / "busy"
    writer = WarmWriter([])
    assert writer.prepare([functools.partial(_busy_in_weakref_callbacks, str(marker), 30.0)])
    _wait_for(marker)
    assert _stopped_within(writer, 2.0)
    assert _reaped(writer.pid)
    assert "Exception ignored" not in capfd.readouterr().err


@posix_only
def test_a_writer_that_ignores_sigterm_ends_when_its_pipe_closes(tmp_path):
    marker = tmp_path / "ignoring"
    writer = WarmWriter([])
    assert writer.prepare([functools.partial(signal.signal, signal.SIGTERM, signal.SIG_IGN),
                           functools.partial(_touch, str(marker))])
    _wait_for(marker)
    assert _stopped_within(writer, _warm_writer.STOP_GRACE / 2)  # not killed: it read the pipe's end
    assert _reaped(writer.pid)


@posix_only
def test_a_writer_still_there_after_the_grace_is_killed(tmp_path, monkeypatch):
    monkeypatch.setattr(_warm_writer, "STOP_GRACE", 0.3)
    marker = tmp_path / "stuck"
    writer = WarmWriter([])
    assert writer.prepare([functools.partial(signal.signal, signal.SIGTERM, signal.SIG_IGN),
                           functools.partial(_touch, str(marker)), functools.partial(time.sleep, 60)])
    _wait_for(marker)
    assert _stopped_within(writer, 5.0)
    assert _reaped(writer.pid)


def _write_sigterm_state(path: str) -> None:
    with open(path, "w") as file:
        file.write(f"{signal.getsignal(signal.SIGTERM) is signal.SIG_DFL} "
                   f"{signal.SIGTERM in signal.pthread_sigmask(signal.SIG_BLOCK, [])} {os.getpid()}")


@posix_only
def test_the_writers_a_writer_forks_end_at_once_on_sigterm(tmp_path):
    # the default action and not blocked: what the warm writer's handler relies on when it
    # stops them (terminate, then join); the command's own mask is left as it was
    paths = [tmp_path / f"{k}.txt" for k in range(3)]
    writer = WarmWriter([])
    assert writer.run([functools.partial(_write_sigterm_state, str(p)) for p in paths])
    states = [p.read_text().split() for p in paths]
    assert states[0][0] == "False" and int(states[0][2]) == writer.pid  # the writer itself: its handler
    assert [state[:2] for state in states[1:]] == [["True", "False"]] * 2
    assert signal.SIGTERM not in signal.pthread_sigmask(signal.SIG_BLOCK, [])


@posix_only
def test_ctrl_c_while_the_writer_ends_after_its_answer_still_reaps_it(tmp_path, monkeypatch):
    # the writer has answered and is exiting (a few ms for a large process): Ctrl-C lands in
    # the command's waitpid; the writer must not outlive the command unreaped
    real_waitpid, interrupted = os.waitpid, []

    def interrupted_once(pid: int, options: int):
        if options == 0 and not interrupted:
            interrupted.append(pid)
            raise KeyboardInterrupt
        return real_waitpid(pid, options)

    writer = WarmWriter([])
    assert writer.start([functools.partial(_write, str(tmp_path / "a.txt"), "a")])
    monkeypatch.setattr(os, "waitpid", interrupted_once)
    with pytest.raises(KeyboardInterrupt):
        writer.wait()
    monkeypatch.undo()
    assert interrupted == [writer.pid]
    assert _reaped(writer.pid)
