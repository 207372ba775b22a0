"""The seam between a design result and the code that writes its results folder.

:meth:`DesignResult.save` lives in the pipeline, the writer (tables, figures, report) in the
front-ends; the pipeline must not import front-ends, so the writer registers itself here when
its module is imported and ``save`` looks it up. ``import anchorplan`` imports nothing until a
name is used, so when no writer is registered yet the default one
(:mod:`anchorplan.frontends.results`) is imported here, on first use.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable

_WRITER: list[Callable[..., Path]] = []


def register_results_writer(writer: Callable[..., Path]) -> Callable[..., Path]:
    """Make ``writer(result, folder, **options)`` the one :meth:`DesignResult.save` calls; returns it."""
    _WRITER[:] = [writer]
    return writer


def write_results_folder(result: Any, folder: str | Path, **options: Any) -> Path:
    """Write ``result``'s folder with the registered writer (see :func:`anchorplan.write_results`)."""
    if not _WRITER:
        import importlib

        importlib.import_module("anchorplan.frontends.results")  # registers write_results
    return _WRITER[0](result, folder, **options)
