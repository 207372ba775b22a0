"""Searched arrangements in the design run: finalists planned per group, confirmed by Monte-Carlo."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import anchorplan as ap
from anchorplan.pipeline import enumerate_combinations, score_layout
from anchorplan.pipeline._optimized import ScreenedPlacement
from anchorplan.pipeline._strategies import farthest_point_order


def three_spreads(n_anchors, candidates, domain, *, context, **options):
    """A search stand-in for the plumbing: three farthest-point layouts from different seeds
    (not a placement method; the real search is tested in tests/placement)."""
    rng = np.random.default_rng(context.seed)
    found = []
    for rank in range(3):
        pool = candidates.positions[rng.permutation(len(candidates))]
        anchors = pool[farthest_point_order(pool, n_anchors)]
        found.append(ScreenedPlacement(anchors, rank, float(rank), 0.1 * (rank + 1),
                                       {t: 0.5 for t in context.error_thresholds}))
    return found


three_spreads.searches = True


@pytest.fixture
def searched_scenario(tiny_data):
    import copy

    tiny_data = copy.deepcopy(tiny_data)
    tiny_data["arrangements"] = [{"strategy": "even-fill"}, {"strategy": "three", "label": "searched"}]
    return ap.Scenario.model_validate(tiny_data)


def test_each_searched_group_plans_one_task_per_finalist(searched_scenario):
    chain = ap.DesignChain(strategies={"three": three_spreads})
    plan = chain.plan(searched_scenario)
    groups, _ = enumerate_combinations(searched_scenario)
    fixed = [g for g in groups if g.arrangement == "even-fill"]
    assert len(plan.tasks) == len(fixed) + 3 * (len(groups) - len(fixed))
    assert [s.group for s in plan.searches] == [g.index for g in groups if g.arrangement == "searched"]
    for search in plan.searches:
        keys = {plan.tasks[t].key for t in search.tasks}
        assert len(keys) == 1  # common random numbers among finalists
        assert [plan.tasks[t].finalist for t in search.tasks] == [0, 1, 2]


def test_the_kept_finalist_is_the_best_simulated_and_its_row_is_its_score(searched_scenario):
    result = ap.design(searched_scenario, strategies={"three": three_spreads})
    table = result.placement_search
    assert len(table) == 3 * 4 and table.groupby(["n_anchors", "device"])["kept"].sum().eq(1).all()
    groups, _ = enumerate_combinations(searched_scenario)
    for group in (g for g in groups if g.arrangement == "searched"):
        part = table[(table["n_anchors"] == group.n_anchors) & (table["device"] == group.device.name)]
        best = part.sort_values(["F_0.3", "mean_error", "rank"], ascending=[False, True, True]).iloc[0]
        assert bool(best["kept"])
        anchors = result.anchors_of("searched", group.n_anchors, group.device.name, group.n_repeats)
        score = score_layout(searched_scenario, anchors, device=group.device.name, stream=group.index)
        row = result.combinations.iloc[group.index]
        assert row["arrangement"] == "searched" and score.mean_error == row["mean_error"] == best["mean_error"]
    best = result.best
    np.testing.assert_array_equal(best.anchor_positions, result.anchors_of(best.arrangement, best.n_anchors,
                                                                           best.device, best.n_repeats))


def test_fixed_arrangements_are_unchanged_by_a_searched_one_after_them(tiny_scenario, searched_scenario):
    alone = ap.design(tiny_scenario)
    both = ap.design(searched_scenario, strategies={"three": three_spreads})
    pd.testing.assert_frame_equal(both.combinations.iloc[: len(alone.combinations)].reset_index(drop=True),
                                  alone.combinations)


def test_searched_results_are_written(searched_scenario, tmp_path):
    result = ap.design(searched_scenario, strategies={"three": three_spreads})
    folder = result.save(tmp_path / "out")
    layouts = pd.read_csv(folder / "layouts.csv")
    searched = layouts[layouts["arrangement"] == "searched"]
    assert len(searched) == sum(n for n in (4, 5)) * 2 and set(searched["device"]) == {"decawave-trek1000", "ubisense"}
    assert layouts.loc[layouts["arrangement"] == "even-fill", "device"].isna().all()
    assert (folder / "placement_search.csv").is_file() and (folder / "placement_screen.png").is_file()
    assert (folder / "layout_searched_ubisense.png").is_file()
    import json

    summary = json.loads((folder / "summary.json").read_text())
    assert summary["placement_search"]["n_finalists"] == 12
