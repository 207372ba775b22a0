"""Monte-Carlo confirmation of searched placements: which finalist each group keeps.

Every finalist of a searched group was simulated with the group's random stream (common
random numbers: the same uniform and Gaussian draws per tag, repeat and anchor slot), so
their differences are the placements', not sampling noise. The kept finalist has the highest
simulated F at the scenario's first error threshold, then the lowest simulated mean error,
then the better screen rank; its outcome becomes the group's.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from anchorplan.pipeline._evaluate import GroupOutcome
from anchorplan.pipeline._plan import DesignPlan
from anchorplan.pipeline._score import score_errors, threshold_label
from anchorplan.statistics import localization_errors

SearchedKey = tuple[str, int, str, int]
"""(arrangement label, N, device name, repeats) of a searched layout."""


def confirm_finalists(plan: DesignPlan, task_outcomes: Sequence[GroupOutcome]
                      ) -> tuple[list[GroupOutcome], dict[SearchedKey, np.ndarray], pd.DataFrame | None]:
    """Group outcomes (one per ranging group), the kept searched layouts, and the finalists table.

    Parameters
    ----------
    plan : DesignPlan
    task_outcomes : sequence of GroupOutcome
        One per task of ``plan``, in task order.

    Returns
    -------
    group_outcomes : list of GroupOutcome
        One per ranging group, in group order.
    searched_layouts : dict
        (arrangement, N, device, repeats) → the kept placement (N, 3) [m].
    finalists : DataFrame or None
        One row per finalist (None without searched arrangements): its group, screen rank and
        objective, predicted and simulated mean error and F at every error threshold, whether
        it was kept, and its anchors as ``x1 y1 z1; x2 …`` [m].
    """
    by_group: dict[int, GroupOutcome] = {}
    for task, outcome in zip(plan.tasks, task_outcomes):
        if task.finalist is None:
            by_group[task.group] = outcome
    if not plan.searches:
        return [by_group[g.index] for g in plan.groups], {}, None
    target = plan.scenario.target
    thresholds = list(target.error_thresholds)
    first = plan.tasks[plan.searches[0].tasks[0]].outcome_keys[0]
    layouts: dict[SearchedKey, np.ndarray] = {}
    rows = []
    for search in plan.searches:
        group = plan.groups[search.group]
        scores = []
        for finalist, task_index in zip(search.finalists, search.tasks):
            outcome = task_outcomes[task_index]
            errors = localization_errors(plan.tag_positions, outcome.positions[first])
            scores.append(score_errors(errors, thresholds, target))
        label = threshold_label(thresholds[0])
        keep = min(range(len(scores)), key=lambda i: (-scores[i][f"F_{label}"], scores[i]["mean_error"], i))
        by_group[group.index] = task_outcomes[search.tasks[keep]]
        layouts[(group.arrangement, group.n_anchors, group.device.name, group.n_repeats)] = \
            np.asarray(search.finalists[keep].positions, float)
        for i, (finalist, score) in enumerate(zip(search.finalists, scores)):
            row = {"arrangement": group.arrangement, "n_anchors": group.n_anchors, "device": group.device.name,
                   "repeats": group.n_repeats, "rank": finalist.rank, "kept": i == keep, "found_by": finalist.found_by,
                   "objective": finalist.objective, "predicted_mean_error": finalist.predicted_mean_error,
                   "mean_error": score["mean_error"]}
            for t in thresholds:
                row[f"predicted_F_{threshold_label(t)}"] = finalist.predicted_fraction.get(t, np.nan)
                row[f"F_{threshold_label(t)}"] = score[f"F_{threshold_label(t)}"]
            row["anchors"] = "; ".join(" ".join(f"{v:.6g}" for v in p) for p in finalist.positions)
            rows.append(row)
    return [by_group[g.index] for g in plan.groups], layouts, pd.DataFrame(rows)


def screen_agreement(finalists: pd.DataFrame) -> dict[str, float]:
    """How well the screen ranked the finalists it sent to Monte-Carlo.

    Returns Spearman's rank correlation of predicted against simulated mean error over all
    finalists (``spearman_mean_error``), the same within each group averaged over the groups
    with ≥ 3 finalists (``spearman_within_groups``), and the mean absolute difference of
    predicted and simulated F at the first threshold (``mean_abs_F_difference``).
    """
    from scipy.stats import spearmanr

    out: dict[str, float] = {"n_finalists": int(len(finalists))}
    if len(finalists) >= 3:
        out["spearman_mean_error"] = float(spearmanr(finalists["predicted_mean_error"], finalists["mean_error"]).statistic)
    within = []
    for _, part in finalists.groupby(["arrangement", "n_anchors", "device", "repeats"], sort=False):
        if len(part) >= 3 and part["mean_error"].nunique() > 1 and part["predicted_mean_error"].nunique() > 1:
            within.append(spearmanr(part["predicted_mean_error"], part["mean_error"]).statistic)
    if within:
        out["spearman_within_groups"] = float(np.mean(within))
    predicted = [c for c in finalists.columns if c.startswith("predicted_F_")]
    if predicted:
        column = predicted[0]
        out["mean_abs_F_difference"] = float((finalists[column] - finalists[column.removeprefix("predicted_")]).abs().mean())
    return out
