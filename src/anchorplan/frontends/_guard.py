"""Outputs never overwrite inputs: the checks every writing command runs before any work.

A command that writes over its own input loses a user's measurements for good, so each
command lists what it reads and what it will write, and :func:`refuse_overwriting_inputs`
refuses, with one line naming the option, before anything runs.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any, Iterable, Mapping

from anchorplan._errors import InputError

#: Keys of scenario and experiment files whose string values name other files they read.
FILE_KEYS = ("file", "measurements", "trajectory")

#: Files that mark a folder as an anchorplan results folder, safe to replace whole.
RESULTS_MARKERS = ("summary.json", "scenario.yaml")


def referenced_files(path: str | Path) -> list[Path]:
    """The YAML file at ``path`` and every file it names (device files, measurement CSVs).

    Relative names start at the file's folder, as the loaders resolve them. A file that
    does not parse names nothing: its loader reports that on its own.
    """
    from anchorplan.models._loading import read_yaml

    path = Path(path)
    found = [path]
    try:
        data = read_yaml(path)
    except InputError:
        return found

    def walk(node: Any) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                if key in FILE_KEYS and isinstance(value, str):
                    named = Path(value)
                    found.append(named if named.is_absolute() else path.parent / named)
                else:
                    walk(value)
        elif isinstance(node, list):
            for item in node:
                walk(item)

    walk(data)
    return found


def _resolved(path: Path) -> Path:
    return Path(path).expanduser().resolve()


def refuse_overwriting_inputs(
    inputs: Iterable[str | Path],
    files: Mapping[str, Path] | None = None,
    folders: Mapping[str, Path] | None = None,
    scratch: Mapping[str, Path] | None = None,
) -> None:
    """Refuse outputs that would replace or delete an input.

    Parameters
    ----------
    inputs : iterable of paths
        Every file the command reads.
    files : mapping, optional
        Option name → file the command will write (replacing it if it exists).
    folders : mapping, optional
        Option name → folder the command will replace whole. It must not hold an input,
        and if it exists it must be empty or an earlier results folder (it has
        ``summary.json`` and ``scenario.yaml``): ``--out ~/Documents`` must never empty a
        user's folder.
    scratch : mapping, optional
        Option name → working folder the command fills and deletes (a checkpoint): it must
        not hold an input.

    Raises
    ------
    InputError
        Naming the option, the path and the input it would destroy.
    """
    sources = [_resolved(Path(p)) for p in inputs]
    for option, target in (files or {}).items():
        where = _resolved(target)
        for source in sources:
            if where == source:
                raise InputError(option, str(target), f"is an input of this command ({source}); "
                                 "writing there would destroy it — choose another output path")
        if where.is_dir():
            raise InputError(option, str(target), "is a directory; give a file path")
    for option, target in {**(folders or {}), **(scratch or {})}.items():
        where = _resolved(target)
        for source in sources:
            if where == source or where in source.parents:
                raise InputError(option, str(target), f"holds an input of this command ({source}); "
                                 "the folder is replaced or deleted whole — choose another results folder")
    for option, target in (folders or {}).items():
        where = _resolved(target)
        if where.exists() and not where.is_dir():
            raise InputError(option, str(target), "is a file, not a folder")
        if where.is_dir() and any(where.iterdir()) and not all((where / m).is_file() for m in RESULTS_MARKERS):
            raise InputError(option, str(target), "is a folder that is neither empty nor an anchorplan results "
                             "folder; it would be replaced whole — choose a new or empty folder")
    probed: set[Path] = set()  # a results folder and its checkpoint share a parent: one probe
    for option, target in {**(files or {}), **(folders or {}), **(scratch or {})}.items():
        _refuse_unwritable(option, target, probed)


def _refuse_unwritable(option: str, target: Path, probed: set[Path]) -> None:
    """Refuse an output whose folder cannot be written, before any work (not after an hour's run).

    Writers create the missing folders on the way and stage beside the target, so the test is
    a real one — a probe folder made and removed in the nearest existing ancestor of the target's
    folder — because permission bits alone do not tell (a read-only mount, ``/sys``, a full quota).
    Folders already in ``probed`` passed; the ones that pass here are added to it.
    """
    where = _resolved(target).parent
    while not where.exists() and where != where.parent:
        where = where.parent
    if where in probed:
        return
    if not where.is_dir():
        raise InputError(option, str(target), f"cannot be created: {where} is a file, not a folder")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".anchorplan-probe-", dir=where))
    except OSError as exc:
        raise InputError(option, str(target), f"cannot be written: {where} refuses new files "
                         f"({exc.strerror or exc}) — choose a writable location") from None
    probed.add(where)
