"""From outcomes to the result: one scored row per combination, then eq. (3)–(4)."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from anchorplan.pipeline._confirm import confirm_finalists
from anchorplan.pipeline._evaluate import GroupOutcome
from anchorplan.pipeline._plan import DesignPlan, site_environment
from anchorplan.pipeline._result import DesignResult
from anchorplan.pipeline._score import anchor_visibility, combination_row, layout_geometry, threshold_label
from anchorplan.pipeline._select import select_combination

OBJECTIVE_NAMES = {"anchors": "number of anchors", "energy": "energy [J]", "time": "time [s]"}
OBJECTIVE_COLUMNS = {"anchors": "n_anchors", "energy": "energy", "time": "time"}


def assemble_result(plan: DesignPlan, task_outcomes: Sequence[GroupOutcome]) -> DesignResult:
    """Keep one finalist per searched group, score every combination from its group's outcome
    and select (eq. 3–4).

    Parameters
    ----------
    plan : DesignPlan
    task_outcomes : sequence of GroupOutcome
        One per task of the plan, in task order.
    """
    scenario, tags = plan.scenario, plan.tag_positions
    outcomes, searched_layouts, finalists = confirm_finalists(plan, task_outcomes)
    all_layouts: dict[tuple, np.ndarray] = {**plan.layouts, **searched_layouts}
    geometry = {key: layout_geometry(anchors, tags) for key, anchors in all_layouts.items()}
    environment = site_environment(scenario)
    visibility: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
    rows, error_blocks, warnings = [], [], []
    for combo in plan.combinations:
        group = combo.group
        layout = (group.arrangement, group.n_anchors)
        if layout not in plan.layouts:
            layout = (group.arrangement, group.n_anchors, group.device.name, group.n_repeats)
        parameters = {
            "combination": combo.index, "arrangement": group.arrangement, "n_anchors": group.n_anchors,
            "device": group.device.name, "repeats": group.n_repeats, "fusion": combo.fusion, "solver": combo.solver,
        }
        seen = None
        if environment is not None:
            if (layout, group.device.name) not in visibility:
                visibility[(layout, group.device.name)] = anchor_visibility(environment, all_layouts[layout], tags,
                                                                            group.device)
            seen = visibility[(layout, group.device.name)]
        row, errors, notes = combination_row(scenario, parameters, tags, all_layouts[layout], group.device,
                                             outcomes[group.index], (combo.fusion, combo.solver), geometry[layout],
                                             seen)
        rows.append(row)
        warnings.extend(f"{group.arrangement}, N={group.n_anchors}, {group.device.name}, {group.n_repeats} repeats, "
                        f"{combo.fusion}, {combo.solver}: {note}" for note in notes)
        estimated = outcomes[group.index].positions[(combo.fusion, combo.solver)]
        block = {
            "combination": combo.index,
            "tag": np.arange(len(tags)),
            "x": tags[:, 0], "y": tags[:, 1], "z": tags[:, 2],
            "x_estimated": estimated[:, 0], "y_estimated": estimated[:, 1], "z_estimated": estimated[:, 2],
            "error": errors,
        }
        if seen is not None:  # box results keep their columns (byte-identical tables)
            block["n_anchors_los"], block["n_anchors_in_range"] = seen
        error_blocks.append(pd.DataFrame(block))
    table = pd.DataFrame(rows)
    target, objective = scenario.target, scenario.energy.objective
    selections = tuple(
        select_combination(
            table[f"F_{threshold_label(t)}"].to_numpy(), table[OBJECTIVE_COLUMNS[objective]].to_numpy(float),
            table["n_anchors"].to_numpy(), target.coverage, t, OBJECTIVE_NAMES[objective],
        )
        for t in target.error_thresholds
    )
    return DesignResult(
        scenario=scenario,
        seed=plan.seed,
        tag_positions=tags,
        layouts=plan.layouts,
        combinations=table,
        errors=pd.concat(error_blocks, ignore_index=True),
        selections=selections,
        warnings=tuple(warnings),
        searched_layouts=searched_layouts,
        placement_search=finalists,
    )
