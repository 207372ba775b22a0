"""The paper-comparison.md report: this run beside the paper's Section V findings and Tables IV–V."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Sequence

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from anchorplan.pipeline._score import COPLANAR_TOLERANCE  # noqa: E402
from anchorplan.pipeline._paper_configurations import (  # noqa: E402
    PAPER_DEVICES,
    PAPER_TABLE_THRESHOLD,
    comparison_verdicts,
)
from anchorplan.pipeline._result import DesignResult, threshold_label  # noqa: E402

from anchorplan.analysis import (  # noqa: E402
    COVERAGE_FACTOR,
    by_anchors as _by_anchors,
    comparison_map_data,
    count_ranges,
    format_fraction,
    paper_tables,
    same_count_verdicts,
)
from anchorplan.analysis import is_paper_case_study as _is_paper_scenario  # noqa: E402
from anchorplan.analysis._paper import (  # noqa: E402,F401  (re-exported: the report's reference text)
    PAPER_CONFIGURATION_2_WINS,
    PAPER_DEVICE_COMPATIBILITY,
    PAPER_EXAMPLE_ANCHORS,
    PAPER_EXAMPLE_MEAN_ERROR,
    PAPER_FINDINGS,
    PAPER_FLAT_UP_TO,
)


def is_paper_case_study(result: DesignResult) -> bool:
    """Whether the run is the paper's Section V study (:func:`anchorplan.analysis.is_paper_case_study`)."""
    return _is_paper_scenario(result.scenario)


# --- the paper's case study: its findings and tables against this run ------------------------

def _spread_as_uncertainty(rows: pd.DataFrame) -> pd.DataFrame:
    """Rows whose U is replaced by the expanded spread k·s of single tag points (the wider alternative)."""
    return rows.assign(mean_error_expanded_uncertainty=COVERAGE_FACTOR * rows["std_error"])


def _markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return lines + [""]


def _arrangement_with_strategy(result: DesignResult, strategy: str) -> str | None:
    return next((a.name for a in result.scenario.arrangements if a.strategy == strategy), None)


def _mirrored_share(anchors: np.ndarray, true: np.ndarray, estimated: np.ndarray) -> float:
    """Share [-] of estimates on the other side of the anchors' best-fit plane than their tag point."""
    centre = anchors.mean(axis=0)
    normal = np.linalg.svd(anchors - centre)[2][-1]
    return float(np.mean(np.sign((true - centre) @ normal) != np.sign((estimated - centre) @ normal)))


@dataclass(frozen=True)
class _PaperRun:
    """What the side-by-side report reads from a run: the configurations, devices and one solver."""

    result: DesignResult
    subset: pd.DataFrame
    configuration_1: str
    configuration_2: str
    devices: tuple[tuple[str, str], ...]  # (the paper's column name, our device name)
    repeats: int

    def rows(self, arrangement: str, device: str) -> pd.DataFrame:
        """The rows of one arrangement and device, by N (empty where the run has none)."""
        found = self._groups.get((arrangement, device))
        return found if found is not None else _by_anchors(self.subset.iloc[:0])

    @cached_property
    def _groups(self) -> dict[tuple[str, str], pd.DataFrame]:
        # one pass over the rows: the sections ask for the same few groups ≈ 30 times
        return {key: _by_anchors(group) for key, group in self.subset.groupby(["arrangement", "device"], sort=False)}

    def per_device(self, arrangement: str) -> dict[str, pd.DataFrame]:
        return {paper: self.rows(arrangement, device) for paper, device in self.devices}


def _finding_sections(run: _PaperRun) -> list[str]:
    """The paper's four findings of Section V-B, each with what this run measured."""
    c1, c2, k = run.configuration_1, run.configuration_2, f"{COVERAGE_FACTOR:g}"
    lines = [
        "## The paper's four findings (Section V-B) and what this run measured",
        "",
        "With U the uncertainty of the mean, a few hundredths of a metre here, small differences are already "
        "significant. The paper's error bars are the \"expanded standard deviation\"; the columns marked "
        f"\"if U = {k}·s\" repeat the test with that spread of single tag points in place of U, to show how much "
        "of a map's yellow depends on that choice.",
        "",
        f"### 1. {PAPER_FINDINGS[0]}",
        "",
    ]
    body = []
    for paper, device in run.devices:
        narrow = same_count_verdicts(run.rows(c2, device), run.rows(c1, device))
        wide = same_count_verdicts(_spread_as_uncertainty(run.rows(c2, device)), _spread_as_uncertainty(run.rows(c1, device)))
        at = lambda data, code: count_ranges(data.loc[data["verdict"] == code, "n_anchors"])  # noqa: E731
        body.append([paper, PAPER_CONFIGURATION_2_WINS[paper], at(narrow, 1), at(narrow, 0), at(narrow, -1), at(wide, 1), at(wide, 0)])
    lines += _markdown_table(["device", "paper: configuration 2 better at N", f"measured: {c2} better at N", "compatible at N",
                              f"{c1} better at N", f"if U = {k}·s: {c2} better at N", "compatible at N"], body)

    lines += [f"### 2. {PAPER_FINDINGS[1]}", ""]
    body = []
    for paper, device in run.devices:
        part = run.rows(c1, device)
        mean, u, n = (part[c].to_numpy() for c in ("mean_error", "mean_error_expanded_uncertainty", "n_anchors"))
        rises = n[1:][np.diff(mean) >= 0]
        # x = N − 1 anchors, y = N anchors: +1 where the step to N makes the error worse beyond U
        significant = n[1:][np.diag(comparison_verdicts(mean[:-1], u[:-1], mean[1:], u[1:])[1]) == 1]
        reached = n[mean <= PAPER_EXAMPLE_MEAN_ERROR]
        body.append([paper, ", ".join(f"{m:.3f}" for m in mean), "yes" if rises.size == 0 else "no",
                     count_ranges(rises), count_ranges(significant), str(reached[0]) if reached.size else "not reached"])
    lines += _markdown_table(["device", f"{c1} mean error at N = {count_ranges(n)} [m]", "decreases at every step",
                              "rises at N", "rises beyond U at N",
                              f"fewest N with mean ≤ {PAPER_EXAMPLE_MEAN_ERROR:g} m (paper: {PAPER_EXAMPLE_ANCHORS})"], body)

    lines += [f"### 3. {PAPER_FINDINGS[2]}", ""]
    body = []
    for paper, device in run.devices:
        part = run.rows(c2, device)
        n = part["n_anchors"].to_numpy()
        cells = [paper, f"{part['mean_error'].iloc[0]:.3f} ± {part['mean_error_expanded_uncertainty'].iloc[0]:.3f}"]
        for candidate in (part, _spread_as_uncertainty(part)):
            data = comparison_map_data(candidate, candidate.iloc[[0]])
            compatible = data.loc[data["verdict"] == 0, "n_anchors_x"].to_numpy()
            failing = n[~np.isin(n, compatible)]
            cells += [count_ranges(compatible), str((failing.min() - 1) if failing.size else n.max())]
        limit = PAPER_FLAT_UP_TO[paper]
        flat = part.loc[part["n_anchors"] <= limit, "mean_error"]
        body.append(cells[:4] + [str(limit)] + cells[4:] + [f"{flat.min():.3f} … {flat.max():.3f}"])
    lines += _markdown_table(["device", f"{c2} mean error ± U at N = {n.min()} [m]", f"N compatible with N = {n.min()}",
                              "compatible up to N", "paper: up to N", f"if U = {k}·s: compatible at N", "up to N",
                              f"mean error from N = {n.min()} to the paper's limit [m]"], body)

    lines += [f"### 4. {PAPER_FINDINGS[3]}", ""]
    names = dict(run.devices)
    body = []
    for arrangement, key in ((c1, "configuration-1"), (c2, "configuration-2")):
        per_device = run.per_device(arrangement)
        n = per_device[run.devices[0][0]]["n_anchors"].to_numpy()
        means = pd.DataFrame({paper: part["mean_error"].to_numpy() for paper, part in per_device.items()}, index=n)

        def compatible(a: str, b: str) -> str:
            if a not in names or b not in names:
                return "—"
            verdicts = same_count_verdicts(per_device[a], per_device[b])
            return count_ranges(verdicts.loc[verdicts["verdict"] == 0, "n_anchors"])

        worst = means.index[means.idxmax(axis=1) == "Ubisense"] if "Ubisense" in names else []
        printed = PAPER_DEVICE_COMPATIBILITY[key]
        body.append([arrangement, count_ranges(worst), printed["DecaWave–BeSpoon"], compatible("DecaWave", "BeSpoon"),
                     printed["Ubisense–others"], compatible("Ubisense", "DecaWave"), compatible("Ubisense", "BeSpoon")])
    lines += _markdown_table(["arrangement", "Ubisense has the highest mean error at N", "paper: DecaWave, BeSpoon compatible at N",
                              "measured", "paper: Ubisense compatible with both at N",
                              "measured: Ubisense, DecaWave compatible at N", "Ubisense, BeSpoon compatible at N"], body)
    return lines


def _table_sections(run: _PaperRun) -> list[str]:
    """Tables IV–V as printed beside this run's values."""
    label = threshold_label(PAPER_TABLE_THRESHOLD)
    lines = [f"## Tables IV–V: F (F_low, F_up) [%] at ε_th = {PAPER_TABLE_THRESHOLD:g} m, the paper's beside ours", ""]
    if f"F_{label}" not in run.subset.columns:
        return lines + [f"This run did not report F at {PAPER_TABLE_THRESHOLD:g} m (add it to target.cdf_thresholds).", ""]
    configurations = (("IV", run.configuration_1, "configuration-1"), ("V", run.configuration_2, "configuration-2"))
    tables = paper_tables(run.subset, configurations, run.devices)
    for number, arrangement, _ in configurations:
        part = tables[tables["table"] == number]
        body = []
        for n, rows in part.groupby("n_anchors", sort=False):
            cells = [str(n)]
            for row in rows.itertuples(index=False):
                printed = (row.paper_F, row.paper_F_low, row.paper_F_up)
                cells += [format_fraction(*printed) if np.isfinite(row.paper_F) else "—",
                          format_fraction(row.F, row.F_low, row.F_up)]
            body.append(cells)
        header = ["N"] + [f"{paper} {who}" for paper, _ in run.devices for who in ("paper", "ours")]
        lines += [f"Table {number} ({arrangement}):", ""] + _markdown_table(header, body)
    return lines


def _weak_geometry_section(run: _PaperRun) -> list[str]:
    """What the solver did with the fewest anchors of each configuration, from the fused estimates."""
    result, scenario = run.result, run.result.scenario
    lines = [
        "## Weak geometries: what the solver did with them",
        "",
        "The fewest anchors of each configuration, from the fused estimate of every tag point (`errors.parquet`). "
        "Configuration 1 with 4 anchors has them all on one wall: a tag and its mirror image behind that wall give "
        "the same ranges. The last column counts estimates that landed on the wrong side of the anchors' plane "
        "(mirror solutions); the error components show which coordinate the geometry leaves poorly determined.",
        "",
    ]
    n = min(scenario.anchors.values)
    body = []
    for arrangement in (run.configuration_1, run.configuration_2):
        anchors = result.layouts[(arrangement, n)]
        for paper, device in run.devices:
            row = run.rows(arrangement, device).iloc[0]
            part = result.errors[result.errors["combination"] == row["combination"]]
            true = part[["x", "y", "z"]].to_numpy()
            estimated = part[["x_estimated", "y_estimated", "z_estimated"]].to_numpy()
            components = np.nanmean(np.abs(estimated - true), axis=0)
            outside = ~scenario.environment.contains(np.where(np.isfinite(estimated), estimated, np.inf))
            planar = row["anchor_planarity"] < COPLANAR_TOLERANCE
            body.append([arrangement, str(n), paper, f"{row['anchor_planarity']:.3f}", ", ".join(f"{c:.3f}" for c in components),
                         f"{100 * outside.mean():.1f}", f"{100 * _mirrored_share(anchors, true, estimated):.1f}" if planar else "—"])
    return lines + _markdown_table(["arrangement", "N", "device", "anchor planarity [m] (0: one plane)",
                                    "mean abs(ε_x), abs(ε_y), abs(ε_z) [m]", "estimates outside the room [%]",
                                    "estimates behind the anchors' plane [%]"], body)


def _difference_section(run: _PaperRun) -> list[str]:
    """Why the numbers differ, as far as the paper's text tells, with this run's device figures."""
    scenario = run.result.scenario
    lines = [
        "## Why our numbers differ from the paper's, as far as its text tells",
        "",
        "- Anchor coordinates: the paper prints none (Figs. 11–12 are schematics). Ours follow the text and are "
        "listed with their reasons in docs/case-study.md and in `layouts.csv`; a weaker placement (e.g. all four "
        "configuration-2 anchors at one height) changes N = 4 completely.",
        "- Ranging σ: the paper takes them from Ruiz & Granja without printing them; our presets are approximate "
        "(`anchorplan devices`). With the bias drawn once per anchor–tag pair, averaging the repeats removes σ but "
        "not A, so the devices differ here mostly by their accuracy A:",
    ]
    used = set(run.subset["device"])
    for device in (d for d in scenario.devices if d.name in used):
        sigma = np.asarray(device.sigma, float)
        lines.append(f"  - {device.name}: A = {device.accuracy:g} m, bias std A/√3 = {device.accuracy / np.sqrt(3):.3f} m; "
                     f"σ = {sigma.min():g} … {sigma.max():g} m, σ_max/√{run.repeats} = {sigma.max() / np.sqrt(run.repeats):.4f} m.")
    return lines + [
        "- Whether the paper's r_bias is drawn per pair or per measurement is not stated; per measurement would "
        "make every error smaller, not larger (`simulation.bias_mode`).",
        "- Tag points: \"216 equally distributed\" does not say whether the grid includes the walls; ours are cell "
        "centres (docs/case-study.md), which keeps every tag off the walls and off the anchors.",
        f"- Solver start and stopping: the paper's Nelder–Mead start is not given; ours is `{scenario.simulation.start}`. "
        "From the anchors' centroid, four coplanar anchors leave the start on their plane, where the cost has no "
        "gradient across it (docs/case-study.md, weak geometries).",
        "",
    ]


def paper_comparison_markdown(result: DesignResult) -> str:
    """``paper-comparison.md``: the paper's four findings and Tables IV–V beside what this run measured.

    Reads the first repeats, fusion and solver of the scenario, the arrangements whose strategies are
    ``configuration-1`` and ``configuration-2``, and the device presets standing for the paper's three kits.
    """
    scenario, table = result.scenario, result.combinations
    sim = scenario.simulation
    subset = table[(table["repeats"] == sim.repeats[0]) & (table["fusion"] == sim.fusion[0]) & (table["solver"] == sim.solvers[0])]
    lines = [
        f"# {scenario.name}: this run beside the paper's Section V",
        "",
        f"Seed {result.seed}; {len(result.tag_positions)} tag points; N = {count_ranges(scenario.anchors.values)}; "
        f"{sim.repeats[0]} repeats ({sim.fusion[0]}); solver {sim.solvers[0]} (start: {sim.start}, "
        f"bounded: {str(sim.bounded).lower()}); bias {sim.bias_mode}. Compatibility: E_n = |m₁ − m₂| / √(U₁² + U₂²) ≤ 1 "
        f"with U = {COVERAGE_FACTOR:g}·s/√n the expanded uncertainty of each mean error over the tag points "
        "(docs/case-study.md). Figures and CSV: `comparisons/`. Nothing here was tuned to match the paper.",
        "",
    ]
    configuration_1 = _arrangement_with_strategy(result, "configuration-1")
    configuration_2 = _arrangement_with_strategy(result, "configuration-2")
    devices = tuple((paper, preset) for paper, preset in PAPER_DEVICES.items() if preset in set(subset["device"]))
    if configuration_1 is None or configuration_2 is None or not devices:
        return "\n".join(lines + ["This run lacks configuration 1, configuration 2 or the paper's devices: no side-by-side report.", ""])
    run = _PaperRun(result, subset, configuration_1, configuration_2, devices, sim.repeats[0])
    sections = _finding_sections(run) + _table_sections(run) + _weak_geometry_section(run) + _difference_section(run)
    return "\n".join(lines + sections)
