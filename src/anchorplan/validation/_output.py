"""Result files of a validation: ``validation.json`` and the CSV tables behind every figure."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from anchorplan._json import plain
from anchorplan.validation._validate import ValidationResult


def write_validation_files(result: ValidationResult, folder: str | Path) -> list[Path]:
    """Write ``validation.json`` and the CSV tables into ``folder``.

    Files: static — ``static_points.csv`` (Fig. 6), ``static_localizations.csv``; dynamic —
    ``waypoints.csv`` (Fig. 9), ``paths.csv`` and ``path_fits.csv`` / ``path_points.csv``
    (Fig. 8), ``epochs.csv`` (error against time, trajectories).

    Returns
    -------
    list of Path
        The files written.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    target = folder / "validation.json"
    target.write_text(json.dumps(plain(result.summary()), indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    written.append(target)
    tables = {}
    if result.static is not None:
        tables["static_points.csv"] = result.static.points_table()
        tables["static_localizations.csv"] = result.static.localizations
    if result.dynamic is not None:
        d = result.dynamic
        tables["epochs.csv"] = d.epochs
        if d.waypoints:
            tables["waypoints.csv"] = d.waypoints_table()
        if d.paths:
            tables["paths.csv"] = d.paths_table()
            tables["path_fits.csv"] = d.path_grid
            tables["path_points.csv"] = d.path_points
    for name, table in tables.items():
        target = folder / name
        table.to_csv(target, index=False, float_format="%.6g")
        written.append(target)
    return written
