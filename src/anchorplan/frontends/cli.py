"""Entry point of the ``anchorplan`` command: collects the command modules.

Ctrl-C at any moment — while Python imports the commands, while a command reads and checks
its input, while it computes — ends the command with one line on stderr and exit code 130
(128 + SIGINT, what shells expect), never a traceback.
"""

from __future__ import annotations

import sys

EXIT_INTERRUPTED = 130  # _app.EXIT_INTERRUPTED; defined here too, for before _app is imported


def _interrupted() -> None:
    # plain write, not rich: this may run before rich is imported, or while it is importing
    sys.stderr.write("interrupted\n")
    sys.stderr.flush()


try:
    import importlib
    import importlib.util

    from anchorplan.frontends import _app, _cli_design  # noqa: F401  (_cli_design registers design, example, devices)
    from anchorplan.frontends import _cli_report  # noqa: F401  (registers report)
    from anchorplan.frontends._app import app

    # calibrate / validate (measured data) live in their own module
    if importlib.util.find_spec("anchorplan.frontends._cli_measure") is not None:
        importlib.import_module("anchorplan.frontends._cli_measure")
except KeyboardInterrupt:
    _interrupted()
    raise SystemExit(EXIT_INTERRUPTED) from None


def main() -> None:
    """Run the CLI."""
    try:
        app()
    except KeyboardInterrupt:  # while typer builds the command tree
        _interrupted()
        raise SystemExit(EXIT_INTERRUPTED) from None
    except SystemExit as stop:
        # typer ends a Ctrl-C while it parses the arguments with a silent exit 130; a
        # command says so itself (_app.reports_input_errors)
        if stop.code == EXIT_INTERRUPTED and not _app.interruption_reported:
            _interrupted()
        raise


if __name__ == "__main__":  # python -m anchorplan.frontends.cli
    main()
