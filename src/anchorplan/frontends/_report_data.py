"""What ``report.html`` shows, read back from a results folder: one JSON-ready dict.

The report is built from the folder's files (``scenario.yaml``, ``summary.json``,
``combinations.csv``, ``errors.parquet``, ``layouts.csv``, ``placement_search.csv``), never from
the in-memory run, so ``anchorplan design`` and ``anchorplan report DIR`` give the same bytes.
Every number comes from :mod:`anchorplan.analysis`, the module the PNG, CSV and Markdown
writers read too.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml


from anchorplan import analysis
from anchorplan._json import plain
from anchorplan._errors import InputError
from anchorplan.models._scenario import Scenario
from anchorplan.pipeline._result import DesignResult

#: Files a results folder must hold for a report.
REQUIRED_FILES = ("scenario.yaml", "summary.json", "combinations.csv", "errors.parquet", "layouts.csv")

#: Columns the report's combinations table shows first (all columns are embedded).
TABLE_COLUMNS = ("combination", "arrangement", "n_anchors", "device", "repeats", "fusion", "solver")


@dataclass(frozen=True)
class ResultsFolder:
    """A results folder read back: the run (without its selections) and the files only it holds.

    Attributes
    ----------
    result : DesignResult
        Scenario, seed, tag positions [m], layouts [m], combinations, errors [m]; ``selections``
        is empty (the recommendation is in ``summary``).
    summary : dict
        ``summary.json``.
    scenario_text : str
        ``scenario.yaml`` as written (the scenario as resolved, with the seed).
    """

    result: DesignResult
    summary: dict[str, Any]
    scenario_text: str


_EXACT_FLOATS = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


def _read_csv(path: Path) -> pd.DataFrame:
    # pandas writes the shortest repr of each float; its parser reads that back exactly since 3.0
    # (before: only with float_precision="round_trip"). test_report checks the table bit for bit.
    return pd.read_csv(path, **_EXACT_FLOATS)


def _layouts(table: pd.DataFrame) -> tuple[dict, dict]:
    """``layouts.csv`` back into DesignResult's fixed and searched layout dicts [m]."""
    fixed, searched = {}, {}
    if "device" not in table.columns:
        table = table.assign(device=np.nan, repeats=np.nan)
    for key, part in table.groupby(["arrangement", "n_anchors", "device", "repeats"], sort=False, dropna=False):
        name, n, device, repeats = key
        anchors = part[["x", "y", "z"]].to_numpy(float)
        if isinstance(device, str):
            searched[(str(name), int(n), device, int(repeats))] = anchors
        else:
            fixed[(str(name), int(n))] = anchors
    return fixed, searched


def load_results(folder: str | Path) -> ResultsFolder:
    """Read a results folder written by ``anchorplan design``.

    Raises
    ------
    InputError
        When ``folder`` is not a results folder (a required file is missing).
    """
    folder = Path(folder)
    missing = [name for name in REQUIRED_FILES if not (folder / name).is_file()]
    if missing:
        raise InputError("RESULTS_DIR", str(folder), f"not a design results folder: missing {', '.join(missing)}")
    scenario_text = (folder / "scenario.yaml").read_text(encoding="utf-8")
    # written by yaml.safe_dump (results.write_results): libyaml's safe parser, where PyYAML has it,
    # reads it into the same objects ≈ 10 × faster than the pure-Python one
    scenario = Scenario.model_validate(yaml.load(scenario_text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)))  # noqa: S506
    summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    errors = pd.read_parquet(folder / "errors.parquet")
    first = errors[errors["combination"] == errors["combination"].iloc[0]].sort_values("tag")
    fixed, searched = _layouts(_read_csv(folder / "layouts.csv"))
    search = folder / "placement_search.csv"
    result = DesignResult(
        scenario=scenario, seed=int(summary["seed"]), tag_positions=first[["x", "y", "z"]].to_numpy(float),
        layouts=fixed, combinations=_read_csv(folder / "combinations.csv"), errors=errors, selections=(),
        warnings=tuple(summary.get("warnings", ())), searched_layouts=searched,
        placement_search=_read_csv(search) if search.is_file() else None,
    )
    return ResultsFolder(result, summary, scenario_text)


def _plain(values: np.ndarray) -> list:
    """An array as nested lists with NaN and ±inf as None (JSON has no NaN)."""
    array = np.asarray(values)
    if array.dtype.kind == "f":
        out = array.astype(object)
        out[~np.isfinite(array)] = None
        return out.tolist()
    if array.dtype.kind == "O":  # text columns: a missing cell reads back as NaN
        return [_cell(value) for value in array.tolist()]
    return array.tolist()


def plain_frame(data: pd.DataFrame) -> dict[str, list]:
    """A DataFrame as {column: values}, NaN as None: what the reports embed."""
    return {str(column): _plain(data[column].to_numpy()) for column in data.columns}


def _cell(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value.item() if isinstance(value, np.generic) else value


def report_data(folder: ResultsFolder) -> dict[str, Any]:
    """Everything ``report.html`` draws, as plain JSON-ready values [m, -, J, s]."""
    result, summary = folder.result, folder.summary
    scenario, table = result.scenario, result.combinations
    target = scenario.target
    thresholds = analysis.reported_thresholds(target)
    errors = result.errors.sort_values(["combination", "tag"], kind="stable")
    per_combination = dict(list(errors.groupby("combination", sort=False)["error"]))
    anchors = [result.anchors_of(str(row.arrangement), int(row.n_anchors), str(row.device), int(row.repeats)).tolist()
               for row in table.itertuples(index=False)]
    curves = analysis.ecdf_curves(result.errors)
    ecdf = {int(c): {"error": _plain(part["error"].to_numpy()), "F": _plain(part["F"].to_numpy())}
            for c, part in curves.groupby("combination", sort=False)}
    cdf = analysis.cdf_panels(table, thresholds)
    comparison = []
    for panel in analysis.comparison_panels(table):
        maps = []
        for x, y, data in panel.maps:
            n_x, n_y, codes, en = analysis.verdict_grid(data)
            maps.append({"x": x, "y": y, "n_x": _plain(n_x), "n_y": _plain(n_y), "verdict": _plain(codes.astype(int)), "E_n": _plain(en)})
        comparison.append({"context": analysis.context_label(panel.context), "maps": maps, "mean": plain_frame(panel.mean)})
    mean_by = [{"by": by, "panels": [{"context": analysis.context_label(context) or scenario.name, "data": plain_frame(data)}
                                     for context, data in groups]}
               for by, groups in analysis.mean_error_panels(table)]
    cdf_maps = []
    for panel in cdf:
        n, t, f = analysis.cdf_map_matrix(panel.data)
        cdf_maps.append({"arrangement": panel.arrangement, "label": panel.label, "n_anchors": _plain(n),
                         "thresholds": _plain(t), "F": _plain(f)})
    paper = None
    if analysis.is_paper_case_study(scenario):
        selection = analysis.paper_selection(table, scenario)
        threshold = analysis.PAPER_TABLE_THRESHOLD
        if selection is not None and f"F_{analysis.threshold_label(threshold)}" in table.columns:
            paper = {"threshold": threshold, "rows": plain_frame(analysis.paper_tables(*selection))}
    varying = analysis.varying_columns(table)
    return {
        "meta": {
            "scenario": scenario.name, "description": scenario.description.strip(), "seed": result.seed,
            "version": _version(), "n_tags": int(len(result.tag_positions)), "n_combinations": int(len(table)),
            "coverage": target.coverage, "confidence": target.confidence, "objective": scenario.energy.objective,
            "error_thresholds": list(target.error_thresholds), "thresholds": thresholds,
            "coverage_factor": analysis.COVERAGE_FACTOR, "varying": varying,
            "domain": scenario.environment.bounds.tolist(),
        },
        "recommendations": plain(summary["recommendations"]),
        "warnings": list(summary.get("warnings", ())),
        "scenario_yaml": folder.scenario_text,
        "combinations": {"columns": [str(c) for c in table.columns],
                         "rows": [[_cell(v) for v in row] for row in table.itertuples(index=False, name=None)],
                         "shown": _shown_columns(table, target.error_thresholds)},
        "tags": _plain(result.tag_positions),
        "errors": {int(c): _plain(e.to_numpy()) for c, e in per_combination.items()},
        "anchors": anchors,
        "ecdf": ecdf,
        "coverage_curves": [{"threshold": t, "data": plain_frame(analysis.coverage_curves(table, t))}
                            for t in target.error_thresholds],
        "comparison": comparison,
        "mean_by": mean_by,
        "cdf_maps": cdf_maps,
        "paper": paper,
        "heatmaps": heatmap_data(result, int(summary["recommendations"][0]["combination"])),
    }


def heatmap_data(result: DesignResult, recommended: int) -> dict[str, Any]:
    """The heat maps over the plan (:func:`anchorplan.analysis.heatmaps`) as JSON-ready grids.

    ``configurations``: one per map set (recommended first, then per arrangement) with its title
    and anchors (x, y) [m]; ``quantities``: per quantity its label, colour scale and one grid
    (x, y [m], z with None where there is no location; ``failed`` 1 where no tag height was
    localized) per configuration; ``plan``: the
    outline rings, walls, openings and obstacles (x, y) [m] to draw over them.
    """
    from anchorplan.frontends._heatmap_figures import configuration_label, scale_limits
    from anchorplan.frontends._plan import material_colours, plan_drawing

    threshold = result.scenario.target.error_thresholds[0]
    maps = analysis.heatmaps(result.errors, result.combinations, recommended, threshold)
    configurations, seen, quantities = [], set(), {}
    for heatmap in maps:
        row = heatmap.configuration
        key = (heatmap.recommended, str(row["arrangement"]))
        if key not in seen:
            seen.add(key)
            anchors = result.anchors_of(str(row["arrangement"]), int(row["n_anchors"]), str(row["device"]),
                                        int(row["repeats"]))
            label = configuration_label(row, recommended)
            configurations.append({"combination": int(row["combination"]), "anchors": _plain(anchors[:, :2]),
                                   "title": f"recommended: {label.removesuffix(' (recommended)')}" if heatmap.recommended
                                   else label})
        x, y, z = analysis.heatmap_grid(heatmap.data, heatmap.quantity)
        present = np.isfinite(analysis.heatmap_grid(heatmap.data.assign(_present=1.0), "_present")[2])
        failed = np.where(present & ~np.isfinite(z), 1.0, np.nan)
        entry = quantities.setdefault(heatmap.quantity, {"quantity": heatmap.quantity, "label": heatmap.label, "grids": []})
        entry["grids"].append({"x": _plain(x), "y": _plain(y), "z": _plain(z), "failed": _plain(failed)})
    for quantity, limits in scale_limits(maps).items():
        quantities[quantity]["limits"] = list(limits)
    plan = plan_drawing(result.scenario)
    colours = material_colours([m for _, _, m in plan.walls] + [m for _, m in plan.obstacles])
    return {
        "threshold": threshold, "configurations": configurations, "quantities": list(quantities.values()),
        "plan": {"outline": [_plain(ring) for ring in plan.outline],
                 "walls": [{"points": _plain(points), "thickness": thickness, "material": material,
                            "colour": colours[material]} for points, thickness, material in plan.walls],
                 "openings": [_plain(segment) for segment in plan.openings],
                 "obstacles": [{"points": _plain(points), "material": material, "colour": colours[material]}
                               for points, material in plan.obstacles],
                 "keep_out": [_plain(zone) for zone in plan.keep_out]},
    }


def _shown_columns(table: pd.DataFrame, error_thresholds: Any) -> list[str]:
    """The columns the report's table shows: the combination, F at the error thresholds, errors, cost."""
    shown = [c for c in TABLE_COLUMNS if c in table.columns]
    for t in error_thresholds:
        label = analysis.threshold_label(t)
        shown += [f"F_{label}", f"F_low_{label}", f"F_up_{label}"]
    shown += ["mean_error", "mean_error_expanded_uncertainty", "p95_error", "energy", "time", "n_nonconverged", "warnings"]
    return [c for c in dict.fromkeys(shown) if c in table.columns]


def _version() -> str:
    import anchorplan

    return anchorplan.__version__
