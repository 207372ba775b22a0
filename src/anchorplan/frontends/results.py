"""Result files of a design run: YAML, JSON, CSV, Parquet and PNG, written all-or-nothing."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd
import yaml

from anchorplan._results_writer import register_results_writer
from anchorplan.pipeline._result import DesignResult


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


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


def replace_folder(folder: str | Path, fill: Callable[[Path], None]) -> Path:
    """Fill a fresh temporary folder with ``fill`` and, only if it succeeds, move it to ``folder``.

    An existing ``folder`` is replaced only when the new one is complete; on any failure the
    temporary folder is removed and ``folder`` is left as it was.
    """
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        fill(staging)
        if folder.exists():
            retired = folder.with_name(f".{folder.name}.old")
            if retired.exists():
                shutil.rmtree(retired)
            folder.rename(retired)
            staging.rename(folder)
            shutil.rmtree(retired)
        else:
            staging.rename(folder)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return folder


def run_side_by_side(tasks: list[Callable[[], object]]) -> None:
    """Run independent file-writing tasks side by side (forked processes) where the platform can fork.

    Rendering figures and the report is most of the time a design run spends after simulating;
    the tasks only write files into the staging folder, so a forked child needs nothing sent back.
    A failing child fails the whole write (and so leaves the old results folder in place).
    """
    import multiprocessing
    import os

    if len(tasks) < 2 or (os.cpu_count() or 1) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        for task in tasks:
            task()
        return
    context = multiprocessing.get_context("fork")
    children = [context.Process(target=task) for task in tasks[1:]]
    for child in children:
        child.start()
    try:
        tasks[0]()
    finally:
        for child in children:
            child.join()
    failed = [child.exitcode for child in children if child.exitcode != 0]
    if failed:
        raise RuntimeError(f"writing figures failed in a worker process (exit code {failed[0]})")


@register_results_writer
def write_results(result: DesignResult, folder: str | Path, figures: bool = True,
                  extra: Callable[[DesignResult, Path], None] | None = None, report: bool = True) -> Path:
    """Write a design run's results folder.

    Contents: ``scenario.yaml`` (as resolved, every default filled in, with the seed),
    ``summary.json`` (the recommendation per threshold and why), ``combinations.csv`` (one row
    per combination), ``errors.parquet`` (one row per combination × tag point), ``layouts.csv``
    (every anchor of every arrangement and N), ``placement_search.csv`` (with a searched
    arrangement: every Monte-Carlo-confirmed finalist, screened against simulated) and the PNG
    figures, and ``report.html`` (:func:`anchorplan.frontends.report.write_report`, built from
    the files just written, so ``anchorplan report`` rebuilds the same file).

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
        resolved = result.scenario.model_dump(mode="json")
        resolved["seed"] = result.seed
        (staging / "scenario.yaml").write_text(yaml.safe_dump(resolved, sort_keys=False, allow_unicode=True))
        (staging / "summary.json").write_text(json.dumps(result.summary(), indent=2, default=_json_default))
        result.combinations.to_csv(staging / "combinations.csv", index=False)
        result.errors.to_parquet(staging / "errors.parquet", index=False)
        layouts_table(result).to_csv(staging / "layouts.csv", index=False)
        if result.placement_search is not None:
            result.placement_search.to_csv(staging / "placement_search.csv", index=False)
        from anchorplan.frontends.comparisons import write_comparisons

        tasks = [lambda: write_comparisons(result, staging, figures=figures)]
        if figures:  # matplotlib is imported only here: a run without figures never loads it
            from anchorplan.frontends.figures import save_design_figures

            tasks.append(lambda: save_design_figures(result, staging))
        if report:
            # built from the files written above only, so it can run beside the figures
            from anchorplan.frontends.report import write_report

            tasks.append(lambda: write_report(staging))
        run_side_by_side(tasks)
        if extra is not None:
            extra(result, staging)

    return replace_folder(folder, fill)
