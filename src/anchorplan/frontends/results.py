"""Result files of a design run: YAML, JSON, CSV, Parquet and PNG, written all-or-nothing.

A results folder is filled in a hidden staging folder beside it and swapped in whole, so the
folder at ``--out`` is always a complete old or a complete new one, whatever kills the run.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import json
import os
import re
import secrets
import shutil
import sys
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
import pandas as pd
import yaml

from anchorplan._fault import fault_point
from anchorplan._json import plain
from anchorplan._results_writer import register_results_writer
from anchorplan.pipeline._result import DesignResult


def layouts_table(result: DesignResult) -> pd.DataFrame:
    """Every anchor of every (arrangement, N), one row each [m].

    Searched arrangements, whose placement depends on the device and repeats, add rows with
    ``device`` and ``repeats`` columns (empty for the fixed arrangements).
    """
    rows = [
        {"arrangement": name, "n_anchors": n, "anchor": f"A{k + 1}", "x": p[0], "y": p[1], "z": p[2]}
        for (name, n), anchors in result.layouts.items()
        for k, p in enumerate(anchors)
    ]
    rows += [
        {"arrangement": name, "n_anchors": n, "anchor": f"A{k + 1}", "x": p[0], "y": p[1], "z": p[2],
         "device": device, "repeats": repeats}
        for (name, n, device, repeats), anchors in result.searched_layouts.items()
        for k, p in enumerate(anchors)
    ]
    return pd.DataFrame(rows)


#: Names of the hidden working folders beside a results folder ``<name>``:
#: ``.<name>.<kind>-<pid>-<token>``, kind ``staging`` (being filled), ``old`` (the previous
#: folder, complete, retired during a portable swap) or ``trash`` (being deleted).
_WORK_KINDS = ("staging", "old", "trash")
_RENAME_EXCHANGE = 2  # linux/fs.h
_AT_FDCWD = -100


def _work_folder(folder: Path, kind: str) -> Path:
    return folder.with_name(f".{folder.name}.{kind}-{os.getpid()}-{secrets.token_hex(4)}")


def _work_folders(folder: Path) -> list[tuple[str, int, Path]]:
    """(kind, owner pid, path) of every working folder beside ``folder``, any run's."""
    pattern = re.compile(re.escape(f".{folder.name}.") + rf"({'|'.join(_WORK_KINDS)})-(\d+)-([0-9a-f]+)")
    found = []
    for entry in folder.parent.iterdir() if folder.parent.is_dir() else ():
        match = pattern.fullmatch(entry.name)
        if match and entry.is_dir() and not entry.is_symlink():
            found.append((match[1], int(match[2]), entry))
    return found


def _alive(pid: int) -> bool:
    """Whether process ``pid`` still runs (a zombie counts as alive until its parent reaps it)."""
    if pid == os.getpid():
        return True
    if os.name == "nt":
        import ctypes

        kernel = ctypes.windll.kernel32  # type: ignore[attr-defined]
        handle = kernel.OpenProcess(0x1000, False, pid)  # PROCESS_QUERY_LIMITED_INFORMATION
        if not handle:
            return ctypes.GetLastError() == 5  # access denied: it exists
        code = ctypes.c_ulong()
        kernel.GetExitCodeProcess(handle, ctypes.byref(code))
        kernel.CloseHandle(handle)
        return code.value == 259  # STILL_ACTIVE
    try:
        os.kill(pid, 0)  # signal 0: existence check only, nothing is sent
    except ProcessLookupError:
        return False
    except OSError:
        return True  # exists, owned by someone else
    return True


def _discard(path: Path, folder: Path, swapping: bool = False) -> None:
    """Delete a working folder; renamed to ``trash`` first so that a half-deleted folder is
    never mistaken for a complete retired one."""
    trash = _work_folder(folder, "trash")
    os.rename(path, trash)
    if swapping:
        fault_point("swap")
    shutil.rmtree(trash, ignore_errors=True)


def repair_folder(folder: str | Path) -> Path:
    """Clean what killed runs left beside ``folder``; bring ``folder`` back if it went missing.

    Working folders of runs that still run are left alone (their pid is in the name). If
    ``folder`` is missing and a dead run retired it during a swap, the newest retired copy
    (complete by construction) is renamed back. Everything else of dead runs is deleted,
    as is the ``.<name>.old`` folder of earlier versions once ``folder`` exists again.
    """
    folder = _target(folder)
    dead = [(kind, path) for kind, pid, path in _work_folders(folder) if not _alive(pid)]
    legacy = folder.with_name(f".{folder.name}.old")
    if legacy.is_dir() and not legacy.is_symlink():
        dead.append(("old", legacy))
    if not os.path.lexists(folder):
        retired = sorted((path for kind, path in dead if kind == "old"), key=lambda p: p.stat().st_mtime)
        if retired:
            os.rename(retired[-1], folder)
            dead = [(kind, path) for kind, path in dead if path != retired[-1]]
    for _, path in dead:
        _discard(path, folder)
    return folder


def _target(folder: str | Path) -> Path:
    """The folder to replace: through a symbolic link to its target (the link stays a link)."""
    folder = Path(folder)
    return folder.resolve() if folder.is_symlink() else Path(os.path.abspath(folder))


def _exchange(a: Path, b: Path) -> bool:
    """Swap two directories in one atomic step (Linux ``renameat2(RENAME_EXCHANGE)``).

    False where the system or the file system cannot (other platforms, old C libraries,
    NFS): the caller then takes the portable way.
    """
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = (ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint)
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))


@contextlib.contextmanager
def staging_folder(folder: str | Path) -> Iterator[Path]:
    """A fresh hidden folder beside ``folder`` to fill, gone when the block ends.

    Named after this process, so another run's :func:`repair_folder` leaves it alone while
    this process lives and deletes it once a kill left it behind. Whatever is still in it
    at the end of the block (all of it if the block failed) is deleted.
    """
    folder = _target(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = _work_folder(folder, "staging")
    staging.mkdir()
    try:
        yield staging
    finally:
        # after swap_in nothing is left at this name (renamed to `folder`, or to trash)
        shutil.rmtree(staging, ignore_errors=True)


def swap_in(staging: Path, folder: str | Path) -> None:
    """Put the complete folder ``staging`` at ``folder``, retiring what was there.

    At every instant ``folder`` is the old folder or the new one. With
    ``renameat2(RENAME_EXCHANGE)`` that holds for every path on disk; on the portable way
    there is one moment with no ``folder`` (old folder retired as ``.<name>.old-…``, new one
    still staged), and :func:`repair_folder` in the next run renames the old one back.
    Fault points (``ANCHORPLAN_FAULT=swap:N``): 1 before the swap; exchange: 2 swapped (the
    old folder at the staging name), 3 the old folder renamed to trash; portable: 2 old
    folder retired, 3 new folder in place, 4 old folder renamed to trash.
    """
    folder = _target(folder)
    fault_point("swap")
    if not os.path.lexists(folder):
        os.rename(staging, folder)
    elif _exchange(staging, folder):
        fault_point("swap")
        _discard(staging, folder, swapping=True)
    else:
        retired = _work_folder(folder, "old")
        os.rename(folder, retired)
        fault_point("swap")
        try:
            os.rename(staging, folder)
        except BaseException:
            if not os.path.lexists(folder):
                os.rename(retired, folder)
            raise
        fault_point("swap")
        _discard(retired, folder, swapping=True)


def replace_folder(folder: str | Path, fill: Callable[[Path], None]) -> Path:
    """Fill a fresh staging folder with ``fill`` and, only if it succeeds, swap it in at ``folder``.

    ``folder`` is always the complete old folder or the complete new one, even if the
    process is killed at any instant (see :func:`swap_in`); a failing ``fill`` leaves it
    as it was. What killed earlier runs left beside it is cleaned first
    (:func:`repair_folder`), so a successful run leaves no hidden folder behind.
    """
    target = repair_folder(folder)
    with staging_folder(target) as staging:
        fill(staging)
        swap_in(staging, target)
    return Path(folder)


def _quiet_on_ctrl_c(task: Callable[[], object]) -> None:
    """A forked writer: Ctrl-C reaches the whole process group, but only the parent answers
    it (one line); a child would print a traceback of its own. SIGTERM, which its parent sends
    to stop it, ends it at once (not a handler copied from a warm writer), and is unblocked
    (:func:`side_by_side` forks with it blocked)."""
    import gc
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
    # a short-lived child: the cyclic collector would scan matplotlib's artists (reference
    # cycles, all alive until the figure is written) again and again and free nothing worth
    # having (≈ 0.1 s of CPU per group of figures); the process ends after the task
    gc.freeze()
    gc.disable()
    task()


@dataclasses.dataclass(frozen=True)
class WriterTask:
    """A call ``module.function(*args, **kwargs)`` that writes files, named rather than held.

    It pickles (so a warm writer process can run it) and imports ``module`` only where it
    runs, so the process that plans the writing need not import matplotlib.
    """

    module: str
    function: str
    args: tuple = ()
    kwargs: dict = dataclasses.field(default_factory=dict)

    def __call__(self) -> object:
        import importlib

        return getattr(importlib.import_module(self.module), self.function)(*self.args, **self.kwargs)


@contextlib.contextmanager
def side_by_side(tasks: list[Callable[[], object]]) -> Iterator[None]:
    """Run independent file-writing tasks in other processes while the block runs here; wait at its end.

    Rendering figures is most of the time a design run spends after simulating; the tasks only
    write files into the staging folder, so a forked child needs nothing sent back, and the
    command writes its own files (the tables, the report) meanwhile. A failing task fails the
    whole write (and so leaves the old results folder in place); an error or Ctrl-C in the
    block stops every task first (the staging folder is deleted next). Where the command
    started a warm writer (:mod:`anchorplan.frontends._warm_writer`, matplotlib already
    imported) and the tasks pickle, they run there; else each in a process forked from this
    one. Where the platform cannot fork, or inside a daemonic process (a
    ``multiprocessing.Pool`` worker, where a user may save results from a parallel sweep, and
    no child may be started), the tasks run here, one after another, before the block.
    """
    import multiprocessing
    import signal

    from anchorplan.frontends._warm_writer import can_fork_writers, take_warm_writer

    warm = take_warm_writer()
    if warm is not None:
        if tasks and warm.start(tasks):
            try:
                yield
            except BaseException:
                warm.stop()
                raise
            warm.wait()
            return
        warm.stop()  # no-op if start() already stopped it
    if not tasks or not can_fork_writers():
        for task in tasks:
            task()
        yield
        return
    context = multiprocessing.get_context("fork")
    children = [context.Process(target=_quiet_on_ctrl_c, args=(task,)) for task in tasks]
    started: list[multiprocessing.process.BaseProcess] = []
    try:
        # a warm writer stopped now (SIGTERM) stops the children it knows of: blocked until
        # every one is started and known, so that none is forked and then missed
        blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
        try:
            for child in children:
                child.start()
                started.append(child)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        yield
        for child in started:
            child.join()
    except BaseException:
        # Ctrl-C or a failure (a fork refused, say), here or while waiting: the staging folder
        # is discarded next, so every child is stopped (and waited for) first, or it would
        # write into a deleted folder
        for child in started:
            child.terminate()
        for child in started:
            child.join()
        raise
    failed = [child.exitcode for child in children if child.exitcode != 0]
    if failed:
        raise RuntimeError(f"writing figures failed in a worker process (exit code {failed[0]})")


def run_side_by_side(tasks: list[Callable[[], object]]) -> None:
    """Run ``tasks`` side by side and wait for them: the first here, the others as
    :func:`side_by_side` runs them (in the warm writer, or forked)."""
    if tasks:
        with side_by_side(tasks[1:]):
            tasks[0]()


@register_results_writer
def write_results(result: DesignResult, folder: str | Path, figures: bool = True,
                  extra: Callable[[DesignResult, Path], None] | None = None, report: bool = True) -> Path:
    """Write a design run's results folder.

    Contents: ``scenario.yaml`` (as resolved, every default filled in, with the seed),
    ``summary.json`` (the recommendation per threshold and why), ``combinations.csv`` (one row
    per combination), ``errors.parquet`` (one row per combination × tag point), ``layouts.csv``
    (every anchor of every arrangement and N), ``placement_search.csv`` (with a searched
    arrangement: every Monte-Carlo-confirmed finalist, screened against simulated), the heat
    maps over the plan (``heatmap_*.csv``, with figures ``heatmap_*.png`` and ``site_plan.png``:
    :func:`anchorplan.frontends._heatmap_figures.write_heatmaps`) and the PNG figures, and
    ``report.html`` (:func:`anchorplan.frontends.report.write_report`, built from the files
    just written, so ``anchorplan report`` rebuilds the same file).

    Parameters
    ----------
    figures : bool
        Write the PNG figures.
    report : bool
        Write ``report.html``.
    extra : callable, optional
        ``extra(result, staging_folder)`` writes further files into the same atomic folder.
    """

    def fill(staging: Path) -> None:
        # named, not imported: a warm writer (matplotlib imported there) runs them, and this
        # process never imports matplotlib; a run without figures never loads it anywhere.
        # They need the result only, so they start first and draw while the tables are written.
        # the comparisons in two halves, so that no writer draws much longer than the others
        tasks = [WriterTask("anchorplan.frontends.comparisons", "write_comparison_panels", (result, staging), {"figures": figures}),
                 WriterTask("anchorplan.frontends.comparisons", "write_comparison_maps", (result, staging), {"figures": figures}),
                 WriterTask("anchorplan.frontends._heatmap_figures", "write_heatmaps", (result, staging), {"figures": figures})]
        if figures:
            tasks.append(WriterTask("anchorplan.frontends.figures", "save_design_figures", (result, staging)))
        with side_by_side(tasks):
            resolved = result.scenario.model_dump(mode="json")
            resolved["seed"] = result.seed
            (staging / "scenario.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False, allow_unicode=True))
            # NaN (every tag of a combination failed) is written as null: summary.json stays valid JSON
            (staging / "summary.json").write_text(json.dumps(plain(result.summary()), indent=2, allow_nan=False))
            result.combinations.to_csv(staging / "combinations.csv", index=False)
            result.errors.to_parquet(staging / "errors.parquet", index=False)
            layouts_table(result).to_csv(staging / "layouts.csv", index=False)
            if result.placement_search is not None:
                result.placement_search.to_csv(staging / "placement_search.csv", index=False)
            if report:
                # built from the files just written only (so ``anchorplan report`` rebuilds the same file)
                from anchorplan.frontends.report import write_report

                write_report(staging)
        if extra is not None:
            extra(result, staging)

    return replace_folder(folder, fill)
