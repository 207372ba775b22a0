"""A writer process forked before the simulation, so that importing matplotlib costs the run nothing.

On a machine with a few cores a design run is one busy core most of the time before it
simulates (Python importing pandas, numba and pydantic; numba loading its cached kernels)
and both cores busy after it (the figures, the tables and the report, side by side). Every
writer process used to import matplotlib and the figure modules itself after the
simulation, ≈ 0.3–0.4 s of CPU each on the busy part of the run. The warm writer is forked
first thing (:func:`start_for`, from ``cli.main``, before typer is imported and the command line
parsed; or when the ``design`` command starts): it imports the writers on the idle core while
the command itself imports and simulates, then waits. The command may hand it preparation
tasks first (:meth:`WarmWriter.prepare`: the layout figures, which depend on the scenario
only), which it runs in its own process while the command simulates.
:func:`~anchorplan.frontends.results.run_side_by_side` hands it the writing tasks (pickled:
:class:`~anchorplan.frontends.results.WriterTask`, a module and a function name each); it runs
them side by side (forking from its warm state, what it prepared included) and answers one
byte. :func:`~anchorplan.frontends.results.side_by_side` hands them over first and waits last,
so the command writes its tables and the report meanwhile.

The process ignores Ctrl-C (the command answers it, and stops the writer first); it ends
when its pipe closes (the command finished or died), and a SIGTERM stops it and every
writer it started at once (:func:`_stop_on_sigterm`). :meth:`WarmWriter.stop` closes the pipe
before it signals, and kills a writer that has not ended after :data:`STOP_GRACE` seconds: a
stop never waits on the writer's cooperation.
"""

from __future__ import annotations

import contextlib
import gc
import importlib
import os
import pickle
import signal
import struct
import sys
import time
from typing import Callable, Iterator, Sequence

_OK, _FAILED = b"\x00", b"\x01"

#: Largest preparation message [bytes] sent (:meth:`WarmWriter.prepare`): below a pipe's buffer
#: (64 KiB on Linux), so that sending never waits for the writer to read.
PREPARE_LIMIT = 32768

#: How long [s] :meth:`WarmWriter.stop` waits for the writer to end on SIGTERM before it kills
#: it (SIGKILL): the writer's handler runs between two bytecodes of its main thread, so a
#: writer stuck in C code (a lock its parent held when it forked, say) never runs it.
STOP_GRACE = 5.0


def _message(kind: str, tasks: list[Callable[[], object]]) -> bytes | None:
    """One request to the writer: its length (8 bytes) and the pickled ``(kind, tasks)``;
    None where the tasks do not pickle."""
    try:
        payload = pickle.dumps((kind, tasks), protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    return struct.pack("<Q", len(payload)) + payload


def _write_all(fd: int, data: bytes) -> None:
    """Write ``data`` to the file descriptor ``fd`` whole."""
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


class WarmWriter:
    """The parent's handle on a forked writer process (POSIX ``fork`` only).

    Parameters
    ----------
    modules : sequence of str
        Modules the writer imports at once (the figure and report writers).
    """

    def __init__(self, modules: Sequence[str]) -> None:
        requests, self._requests = os.pipe()
        self._answers, answers = os.pipe()
        try:
            self.pid = os.fork()
        except OSError:
            for fd in (requests, self._requests, self._answers, answers):
                os.close(fd)
            raise
        if self.pid == 0:  # the writer
            os.close(self._requests)
            os.close(self._answers)
            _serve(requests, answers, modules)  # never returns
        os.close(requests)
        os.close(answers)

    def run(self, tasks: list[Callable[[], object]]) -> bool:
        """Run ``tasks`` in the writer, side by side, and wait for them (:meth:`start`, :meth:`wait`).

        Returns
        -------
        bool
            False if the tasks cannot be pickled or the writer is gone (it is stopped, nothing
            ran there): run them here instead.

        Raises
        ------
        RuntimeError
            A task failed in the writer (its traceback is on stderr).
        """
        if not self.start(tasks):
            return False
        self.wait()
        return True

    def prepare(self, tasks: list[Callable[[], object]]) -> bool:
        """Hand the writer ``tasks`` to run in its own process, one after another, before the
        writing tasks: drawing what depends on the scenario only while the command simulates
        (kept in the writer's memory, for the writing tasks it forks later to find).

        Returns at once; nothing is sent where the tasks do not pickle, or would not fit the
        pipe's buffer (≥ :data:`PREPARE_LIMIT` bytes: the command never waits for the writer's
        imports). A failing preparation is passed over: the writing task it was for draws
        everything itself.

        Returns
        -------
        bool
            Whether the tasks were sent.
        """
        message = _message("prepare", tasks)
        if message is None or len(message) >= PREPARE_LIMIT or self._requests < 0:
            return False
        try:
            _write_all(self._requests, message)
        except BrokenPipeError:  # it ended early: start() finds out and says so
            return False
        return True

    def start(self, tasks: list[Callable[[], object]]) -> bool:
        """Hand ``tasks`` to the writer, which starts them side by side; returns at once.

        Returns
        -------
        bool
            False if the tasks cannot be pickled or the writer is gone (it is stopped, nothing
            runs there): run them here instead. True: call :meth:`wait` (or :meth:`stop`).
        """
        message = _message("run", tasks)
        if message is None:
            self.stop()
            return False
        requests = self._take("_requests")
        try:
            _write_all(requests, message)  # then closed: the writer reads no further request
        except BrokenPipeError:  # it ended early (its imports failed, say; its traceback is shown)
            self.stop()
            return False
        except BaseException:
            self.stop()
            raise
        finally:
            with contextlib.suppress(OSError):  # -1: never opened here
                os.close(requests)
        return True

    def wait(self) -> None:
        """Wait for the tasks handed over by :meth:`start`.

        Raises
        ------
        RuntimeError
            A task failed in the writer (its traceback is on stderr).
        """
        try:
            with os.fdopen(self._take("_answers"), "rb") as pipe:
                answer = pipe.read(1)
            os.waitpid(self.pid, 0)
        except BaseException:
            # Ctrl-C (or a failure) while the writer writes: the staging folder is deleted next,
            # so the writer and the processes it forked are stopped (and waited for) first; or
            # while it ends, after its answer: it is reaped all the same
            self.stop()
            raise
        if answer != _OK:
            raise RuntimeError("writing figures failed in a worker process")

    def stop(self) -> None:
        """Stop the writer and every writer it started; wait for it.

        The pipes close first, so that a writer waiting for a request ends at their end even
        where it never acts on the SIGTERM; one still there after :data:`STOP_GRACE` seconds is
        killed.
        """
        for name in ("_requests", "_answers"):
            fd = self._take(name)
            if fd >= 0:
                os.close(fd)
        with contextlib.suppress(ProcessLookupError):
            os.kill(self.pid, signal.SIGTERM)
        if not _reaped_within(self.pid, STOP_GRACE):
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)
            with contextlib.suppress(ChildProcessError):
                os.waitpid(self.pid, 0)

    def _take(self, name: str) -> int:
        """A pipe end, handed over once (closed by its taker; -1 afterwards)."""
        fd = getattr(self, name)
        setattr(self, name, -1)
        return fd


def _reaped_within(pid: int, seconds: float) -> bool:
    """Whether the child ``pid`` ends (and is reaped here) within ``seconds`` [s]; True if it is not a child."""
    deadline, pause = time.monotonic() + seconds, 0.0005
    while True:
        try:
            ended, _ = os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            return True
        if ended or time.monotonic() >= deadline:
            return bool(ended)
        time.sleep(pause)
        pause = min(2 * pause, 0.02)


def _stop_on_sigterm(signum: int, frame: object) -> None:
    """The writer's SIGTERM: stop the writers it forked, then end, at once.

    Not by raising SystemExit: a handler runs between two bytecodes of whatever Python code
    runs then, and an exception raised inside a weakref callback or a ``__del__`` is printed
    and dropped. importlib runs such a callback on every import, so a writer stopped while it
    imported went on, waited for a request that never came, and its command waited for it
    (a CI run hung so). The forked writers end at once on SIGTERM
    (:func:`~anchorplan.frontends.results.side_by_side` forks them with it blocked, so that
    none is forked and not yet known here).
    """
    try:
        process = sys.modules.get("multiprocessing.process")  # not imported: nothing was forked
        children = process.active_children() if process is not None else []
        for child in children:
            child.terminate()
        for child in children:
            child.join()
    finally:
        os._exit(128 + signum)  # no unwinding: the command discards what this process was writing


def _serve(requests: int, answers: int, modules: Sequence[str]) -> None:
    """The writer process: import, wait for tasks, run them, answer, exit (never returns)."""
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, _stop_on_sigterm)
        _CURRENT[:] = []  # the parent's handle, copied by fork: not this process's to use
        from anchorplan.frontends._imports import long_lived_imports

        with long_lived_imports():
            for name in modules:
                importlib.import_module(name)
        # a short-lived process: nothing it holds now needs collecting, and the figures it draws
        # live until written (see results._quiet_on_ctrl_c)
        gc.freeze()
        gc.disable()
        with os.fdopen(requests, "rb") as pipe:
            while True:
                header = pipe.read(8)
                if len(header) < 8:  # the command ended without writing: nothing to do
                    code = 0
                    return
                (size,) = struct.unpack("<Q", header)
                kind, tasks = pickle.loads(pipe.read(size))
                if kind == "run":
                    break
                for task in tasks:  # "prepare": in this process, before the writing tasks fork from it
                    try:
                        task()
                    except Exception:  # noqa: BLE001,S112  (an optimization only: the writing task draws it all)
                        continue
        from anchorplan.frontends.results import run_side_by_side

        run_side_by_side(tasks)
        code = 0
    except BaseException:  # noqa: BLE001  (a failing task: reported to the command as a failure)
        import traceback

        traceback.print_exc()
    finally:
        with contextlib.suppress(OSError):
            os.write(answers, _OK if code == 0 else _FAILED)
        with contextlib.suppress(Exception):
            sys.stderr.flush()
        os._exit(code)  # no atexit handlers, no flushing of buffers copied from the parent


#: The warm writer of this process, if one was started (at most one).
_CURRENT: list[WarmWriter] = []

#: What the warm writer of a design run imports: everything the figure and comparison writers
#: need (the command writes the report itself, beside them: results.side_by_side).
DESIGN_WRITER_MODULES = ("anchorplan.frontends.results", "anchorplan.frontends.comparisons",
                         "anchorplan.frontends._comparison_figures", "anchorplan.frontends.figures",
                         "anchorplan.frontends._heatmap_figures")


def take_warm_writer() -> WarmWriter | None:
    """The started warm writer, handed out once (then it is the caller's to run or stop)."""
    return _CURRENT.pop() if _CURRENT else None


def stop_unused() -> None:
    """Stop the warm writer if one was started and never handed out (a command that ended early)."""
    unused = take_warm_writer()
    if unused is not None:
        unused.stop()


def prepare(tasks: list[Callable[[], object]]) -> bool:
    """Hand the started warm writer preparation ``tasks`` (:meth:`WarmWriter.prepare`), if one was started."""
    return _CURRENT[0].prepare(tasks) if _CURRENT else False


def can_fork_writers() -> bool:
    """Whether writers can run side by side here: ``fork``, two cores or more, not a daemon."""
    import multiprocessing

    return ((os.cpu_count() or 1) >= 2 and "fork" in multiprocessing.get_all_start_methods()
            and not multiprocessing.current_process().daemon)


def _start(modules: Sequence[str]) -> None:
    """Fork a warm writer importing ``modules``, unless one runs or none can (then nothing)."""
    if _CURRENT or not can_fork_writers():
        return
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        _CURRENT[:] = [WarmWriter(modules)]
    except OSError:  # no process to spare (EAGAIN, ENOMEM): the writers start after the simulation
        pass


def draws_figures(arguments: Sequence[str]) -> bool:
    """Whether a command line (``sys.argv[1:]``) asks for a design run that draws figures.

    A first look, taken before the command line is parsed (typer, its options and their
    checks are ≈ 0.2–0.4 s of a run's start): the ``design`` command without ``--no-figures``
    or ``--help``. typer parses it properly next; where it refuses the line, the writer
    started on this look is stopped (:func:`stop_unused`, from ``cli.leave``).
    """
    return bool(arguments) and arguments[0] == "design" and not {"--no-figures", "--help"} & set(arguments)


def start_for(arguments: Sequence[str]) -> None:
    """Start the design run's warm writer first thing, if ``arguments`` ask for one (:func:`draws_figures`).

    Forked before the command imports typer and rich and parses its options, the writer
    imports matplotlib and the writers while the command does all that too: the command's
    start is otherwise the one part of a run with a core idle.
    """
    if draws_figures(arguments):
        _start(DESIGN_WRITER_MODULES)


@contextlib.contextmanager
def warm_writer(modules: Sequence[str]) -> Iterator[None]:
    """A warm writer importing ``modules`` for the block (the one :func:`start_for` started, if
    any; else one forked now); stopped at the block's end if unused."""
    _start(modules)
    try:
        yield
    finally:
        stop_unused()
