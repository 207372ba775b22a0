"""Entry point of the ``anchorplan`` command: collects the command modules."""

from __future__ import annotations

import importlib
import importlib.util

from anchorplan.frontends import _cli_design  # noqa: F401  (registers design, example, devices)
from anchorplan.frontends import _cli_report  # noqa: F401  (registers report)
from anchorplan.frontends._app import app

# calibrate / validate (measured data) live in their own module
if importlib.util.find_spec("anchorplan.frontends._cli_measure") is not None:
    importlib.import_module("anchorplan.frontends._cli_measure")


def main() -> None:
    """Run the CLI."""
    app()
