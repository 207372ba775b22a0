"""The documented result of a design run."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from anchorplan.models._scenario import Scenario
from anchorplan.pipeline._score import threshold_label
from anchorplan.pipeline._select import Selection

__all__ = ["DesignResult", "Recommendation", "threshold_label"]


@dataclass(frozen=True)
class Recommendation:
    """The combination k* returned as optimal for one error threshold.

    Attributes
    ----------
    threshold : float
        ε_th [m].
    combination : int
        Row of :attr:`DesignResult.combinations`.
    arrangement, device, fusion, solver : str
    n_anchors, n_repeats : int
    anchor_positions : (n_anchors, 3) array [m]
    fraction, fraction_low, fraction_up : float
        F(ε_th) and its confidence limits [-].
    mean_error, p95_error : float
        Mean and 95th-percentile localization error over the tag points [m].
    energy : float
        Energy of one localization [J].
    time : float
        Duration of one localization [s].
    target_met : bool
    reason : str
    """

    threshold: float
    combination: int
    arrangement: str
    n_anchors: int
    device: str
    n_repeats: int
    fusion: str
    solver: str
    anchor_positions: np.ndarray
    fraction: float
    fraction_low: float
    fraction_up: float
    mean_error: float
    p95_error: float
    energy: float
    time: float
    target_met: bool
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form."""
        out = {k: getattr(self, k) for k in self.__dataclass_fields__}
        out["anchor_positions"] = np.asarray(self.anchor_positions).round(6).tolist()
        return out


@dataclass(frozen=True)
class DesignResult:
    """Everything a design run produced.

    Attributes
    ----------
    scenario : Scenario
        The scenario as resolved (defaults filled in).
    seed : int
        Entropy of the run's SeedSequence: rerun with it to get identical numbers.
    tag_positions : (n_tags, 3) array [m]
    layouts : dict
        (arrangement label, N) → anchor positions (N, 3) [m].
    combinations : pandas.DataFrame
        One row per combination: its parameters, F at every threshold with limits, error
        statistics [m], energy [J], time [s], solver diagnostics and geometry warnings.
    errors : pandas.DataFrame
        One row per (combination, tag point): true and estimated position [m], error [m].
    selections : tuple of Selection
        Eq. (3)–(4) for each error threshold, in the scenario's order.
    warnings : tuple of str
        Weak geometry, ranges beyond the device's σ table, non-converged solves.
    searched_layouts : dict
        For searched arrangements (``optimized``), whose placement depends on the device and
        repeats: (arrangement, N, device, repeats) → the kept placement (N, 3) [m].
    placement_search : pandas.DataFrame or None
        One row per Monte-Carlo-confirmed finalist of a search (screened against simulated
        mean error and F); None without searched arrangements.
    """

    scenario: Scenario
    seed: int
    tag_positions: np.ndarray
    layouts: dict[tuple[str, int], np.ndarray]
    combinations: pd.DataFrame
    errors: pd.DataFrame
    selections: tuple[Selection, ...]
    warnings: tuple[str, ...] = field(default=())
    searched_layouts: dict[tuple[str, int, str, int], np.ndarray] = field(default_factory=dict)
    placement_search: pd.DataFrame | None = None

    def anchors_of(self, arrangement: str, n_anchors: int, device: str, n_repeats: int) -> np.ndarray:
        """Anchor positions (N, 3) [m] of one combination's layout."""
        shared = self.layouts.get((arrangement, n_anchors))
        if shared is not None:
            return shared
        return self.searched_layouts[(arrangement, n_anchors, device, n_repeats)]

    def recommendation(self, threshold_index: int = 0) -> Recommendation:
        """The optimal combination for the scenario's ``threshold_index``-th error threshold."""
        selection = self.selections[threshold_index]
        row = self.combinations.iloc[selection.chosen]
        label = threshold_label(selection.threshold)
        return Recommendation(
            threshold=selection.threshold,
            combination=int(row["combination"]),
            arrangement=str(row["arrangement"]),
            n_anchors=int(row["n_anchors"]),
            device=str(row["device"]),
            n_repeats=int(row["repeats"]),
            fusion=str(row["fusion"]),
            solver=str(row["solver"]),
            anchor_positions=self.anchors_of(str(row["arrangement"]), int(row["n_anchors"]), str(row["device"]),
                                             int(row["repeats"])),
            fraction=float(row[f"F_{label}"]),
            fraction_low=float(row[f"F_low_{label}"]),
            fraction_up=float(row[f"F_up_{label}"]),
            mean_error=float(row["mean_error"]),
            p95_error=float(row["p95_error"]),
            energy=float(row["energy"]),
            time=float(row["time"]),
            target_met=selection.target_met,
            reason=selection.reason,
        )

    @property
    def best(self) -> Recommendation:
        """The optimal combination for the first error threshold."""
        return self.recommendation(0)

    def summary(self) -> dict[str, Any]:
        """What ``summary.json`` holds."""
        return {
            "scenario": self.scenario.name,
            "seed": self.seed,
            "n_tags": int(len(self.tag_positions)),
            "n_combinations": int(len(self.combinations)),
            "coverage": self.scenario.target.coverage,
            "objective": self.scenario.energy.objective,
            "recommendations": [self.recommendation(i).to_dict() for i in range(len(self.selections))],
            "candidates": [list(s.candidates) for s in self.selections],
            "warnings": list(self.warnings),
            **({"placement_search": self.screen_agreement()} if self.placement_search is not None else {}),
        }

    def screen_agreement(self) -> dict[str, float]:
        """How the analytic screen's predictions compare with the Monte-Carlo of its finalists
        (see :func:`anchorplan.pipeline._confirm.screen_agreement`)."""
        from anchorplan.pipeline._confirm import screen_agreement

        if self.placement_search is None:
            return {}
        return screen_agreement(self.placement_search)

    def save(self, folder: str | Path, figures: bool = True, report: bool = True) -> Path:
        """Write the results folder (see :func:`anchorplan.write_results`)."""
        from anchorplan._results_writer import write_results_folder

        return write_results_folder(self, folder, figures=figures, report=report)
