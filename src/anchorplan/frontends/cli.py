"""Entry point of the ``anchorplan`` command: collects the command modules.

Ctrl-C at any moment — while Python imports the commands, while a command reads and checks
its input, while it computes — ends the command with one line on stderr and exit code 130
(128 + SIGINT, what shells expect), never a traceback.
"""

from __future__ import annotations

import os
import sys
from typing import Any, NoReturn

EXIT_INTERRUPTED = 130  # _app.EXIT_INTERRUPTED; defined here too, for before _app is imported


def _interrupted() -> None:
    # plain write, not rich: this may run before rich is imported, or while it is importing
    sys.stderr.write("interrupted\n")
    sys.stderr.flush()


def _commands() -> Any:
    """The typer application with every command registered (imports typer, rich and the command modules)."""
    import importlib
    import importlib.util

    from anchorplan.frontends import _app, _cli_design  # noqa: F401  (_cli_design registers design, example, devices)
    from anchorplan.frontends import _cli_report  # noqa: F401  (registers report)

    # calibrate / validate (measured data) live in their own module
    if importlib.util.find_spec("anchorplan.frontends._cli_measure") is not None:
        importlib.import_module("anchorplan.frontends._cli_measure")
    return _app.app


def __getattr__(name: str) -> Any:
    # ``from anchorplan.frontends.cli import app``: the commands are imported when first asked for,
    # so that main() can start the warm writer before it imports them
    if name == "app":
        return _commands()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main() -> None:
    """Run the CLI, then end the process (:func:`leave`): it never returns.

    A design run that draws figures forks its warm writer first thing
    (:func:`anchorplan.frontends._warm_writer.start_for`), before the commands are imported.
    """
    code: object = 0
    try:
        from anchorplan.frontends import _warm_writer

        _warm_writer.start_for(sys.argv[1:])
        app = _commands()
    except KeyboardInterrupt:  # while Python imports the commands
        _interrupted()
        leave(EXIT_INTERRUPTED)
    try:
        app()
    except KeyboardInterrupt:  # while typer builds the command tree
        _interrupted()
        code = EXIT_INTERRUPTED
    except SystemExit as stop:
        # typer ends a Ctrl-C while it parses the arguments with a silent exit 130; a
        # command says so itself (_app.reports_input_errors)
        from anchorplan.frontends import _app

        if stop.code == EXIT_INTERRUPTED and not _app.interruption_reported:
            _interrupted()
        code = stop.code
    leave(code)


def leave(code: object) -> NoReturn:
    """End the process with ``code`` (a :class:`SystemExit` code) once the command has finished.

    What an interpreter's normal exit does for others runs first: the non-daemon threads are
    joined and the exit functions run (:mod:`atexit`: multiprocessing's, logging's, temporary
    folders'), then stdout and stderr are flushed. What is skipped is the teardown after that:
    freeing every module and object one by one, ≈ 0.25 s of a design run's 2–3 s (numba's and
    pandas' module graphs), with every file long written and closed.
    """
    import atexit
    import contextlib
    import threading

    from anchorplan.frontends._warm_writer import stop_unused

    stop_unused()  # started for a command line that typer refused, or that ended before writing
    with contextlib.suppress(Exception):
        threading._shutdown()  # type: ignore[attr-defined]  (what Py_Finalize calls first)
    atexit._run_exitfuncs()
    if code is None:
        status = 0
    elif isinstance(code, int):
        status = code
    else:  # SystemExit("message"): printed, exit 1, as Python does
        with contextlib.suppress(Exception):
            sys.stderr.write(f"{code}\n")
        status = 1
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):  # a closed pipe (``| head``): nothing left to say
            stream.flush()
    os._exit(status)


if __name__ == "__main__":  # python -m anchorplan.frontends.cli
    main()
