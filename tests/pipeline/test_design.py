"""The design pipeline: determinism, chunk independence, and agreement with hand-called steps."""

import numpy as np
import pandas as pd
import pytest

import anchorplan as ap
from anchorplan.pipeline import anchor_layouts, enumerate_combinations, tag_positions
from anchorplan.ranging import combination_keys, tag_keys


def test_same_seed_same_numbers_and_other_seed_differs(tiny_scenario):
    first = ap.design(tiny_scenario)
    second = ap.design(tiny_scenario)
    pd.testing.assert_frame_equal(first.combinations, second.combinations)
    pd.testing.assert_frame_equal(first.errors, second.errors)
    other = ap.design(tiny_scenario, seed=12)
    assert not np.allclose(first.errors["error"], other.errors["error"])


@pytest.mark.parametrize("chunk_size", [1, 37, 500, 10**7])
def test_chunk_size_never_changes_results(tiny_scenario, chunk_size):
    reference = ap.design(tiny_scenario)
    chunked = ap.design(tiny_scenario, chunk_size=chunk_size)
    np.testing.assert_array_equal(chunked.errors["error"].to_numpy(), reference.errors["error"].to_numpy())


@pytest.mark.parametrize("solver", sorted(ap.SOLVERS))
def test_pipeline_agrees_with_hand_called_steps(tiny_data, solver):
    tiny_data["simulation"]["solvers"] = [solver]
    scenario = ap.Scenario.model_validate(tiny_data)
    result = ap.design(scenario)
    tags = tag_positions(scenario)
    layouts = anchor_layouts(scenario)
    groups, combinations = enumerate_combinations(scenario)
    keys = combination_keys(np.random.SeedSequence(scenario.seed), len(groups))
    for combo in combinations:
        group = combo.group
        anchors = layouts[(group.arrangement, group.n_anchors)]
        ideal = ap.ideal_ranges(anchors, tags)
        ranges = ap.perturb_ranges(ideal, group.device, group.n_repeats, tag_keys(keys[group.index], np.arange(len(tags))))
        positions = ap.locate(anchors, ranges, solver=solver, initial="linear")
        by_hand = ap.localization_errors(tags, positions.mean(axis=1))
        from_pipeline = result.errors.loc[result.errors["combination"] == combo.index, "error"].to_numpy()
        np.testing.assert_allclose(from_pipeline, by_hand, rtol=0, atol=1e-12)
        row = result.combinations.iloc[combo.index]
        assert row["F_0.3"] == pytest.approx(float(ap.ecdf(by_hand, [0.3])[0]))
        assert row["mean_error"] == pytest.approx(by_hand.mean())


def test_mean_range_fusion_averages_ranges_then_solves(tiny_data):
    tiny_data["simulation"]["fusion"] = ["mean-range"]
    scenario = ap.Scenario.model_validate(tiny_data)
    result = ap.design(scenario)
    tags = tag_positions(scenario)
    anchors = anchor_layouts(scenario)[("even-fill", 4)]
    groups, _ = enumerate_combinations(scenario)
    key = combination_keys(np.random.SeedSequence(11), len(groups))[0]
    ranges = ap.perturb_ranges(ap.ideal_ranges(anchors, tags), groups[0].device, 10, tag_keys(key, np.arange(len(tags))))
    expected = ap.localization_errors(tags, ap.locate(anchors, ranges.mean(axis=1), initial="linear"))
    np.testing.assert_allclose(result.errors.loc[result.errors["combination"] == 0, "error"], expected, atol=1e-12)
    assert result.combinations.loc[0, "n_solves"] == len(tags)


def test_solvers_and_fusions_share_the_same_ranges(tiny_data):
    tiny_data["simulation"]["solvers"] = ["levenberg-marquardt", "gauss-newton"]
    result = ap.design(ap.Scenario.model_validate(tiny_data))
    table = result.combinations
    assert len(table) == 2 * 2 * 2  # N × devices × solvers
    lm, gn = table[table.solver == "levenberg-marquardt"], table[table.solver == "gauss-newton"]
    # on a well-posed 5-anchor layout both least-squares solvers find the same minimum
    np.testing.assert_allclose(lm[lm.n_anchors == 5]["mean_error"].to_numpy(), gn[gn.n_anchors == 5]["mean_error"].to_numpy(), rtol=1e-6)


def test_result_recommendation_follows_eq_3_and_4(tiny_scenario):
    result = ap.design(tiny_scenario)
    table = result.combinations
    qualified = table[table["F_0.3"] >= 0.9]
    best = result.best
    if len(qualified):
        assert best.n_anchors == qualified["n_anchors"].min()
        same = qualified[qualified.n_anchors == best.n_anchors]
        assert best.fraction == same["F_0.3"].max()
    else:
        assert best.n_anchors == table["n_anchors"].max()
    np.testing.assert_array_equal(best.anchor_positions, result.layouts[(best.arrangement, best.n_anchors)])


def test_checkpoint_resume_gives_identical_results(tiny_scenario, tmp_path):
    reference = ap.design(tiny_scenario)
    calls = []
    ap.design(tiny_scenario, checkpoint_dir=tmp_path, progress=lambda d, t: calls.append(d))
    saved = list(tmp_path.rglob("group-*.npz"))
    assert len(saved) == 4
    saved[0].unlink()  # as if interrupted before the last group finished
    resumed = ap.design(tiny_scenario, checkpoint_dir=tmp_path)
    pd.testing.assert_frame_equal(resumed.combinations, reference.combinations)
    assert calls[-1] == int(reference.combinations["n_solves"].sum())


def test_callable_steps_replace_registered_ones(tiny_data):
    calls = {"solver": 0}

    def centroid_solver(anchor_positions, ranges, initial, bounds):
        calls["solver"] += 1
        return np.broadcast_to(anchor_positions.mean(axis=0), (len(ranges), 3)).copy()

    tiny_data["simulation"]["solvers"] = ["centroid"]
    result = ap.design(ap.Scenario.model_validate(tiny_data), solvers={"centroid": centroid_solver})
    assert calls["solver"] > 0
    tags = tag_positions(ap.Scenario.model_validate(tiny_data))
    anchors = result.layouts[("even-fill", 4)]
    np.testing.assert_allclose(result.errors.loc[result.errors.combination == 0, "error"],
                               np.linalg.norm(tags - anchors.mean(axis=0), axis=1))


def test_coplanar_layout_is_flagged(tiny_data):
    layout = [[0, 0, 1.5], [8, 0, 1.5], [8, 6, 1.5], [0, 6, 1.5]]
    tiny_data["arrangements"] = [{"strategy": "explicit", "options": {"layouts": {4: layout, 5: layout + [[4, 0, 2.5]]}}}]
    result = ap.design(ap.Scenario.model_validate(tiny_data))
    flagged = result.combinations.set_index("n_anchors")["warnings"]
    assert "coplanar" in flagged[4].iloc[0]
    assert "coplanar" not in flagged[5].iloc[0]
    assert any("coplanar" in w for w in result.warnings)


def test_solver_options_reach_the_solver(tiny_data):
    tiny_data["simulation"]["solver_options"] = {"levenberg-marquardt": {"max_iterations": 1}}
    limited = ap.design(ap.Scenario.model_validate(tiny_data))
    assert limited.combinations["n_nonconverged"].sum() > 0  # one iteration cannot meet the stopping rule
    tiny_data["simulation"]["solver_options"] = {"levenberg-marquardt": {"no_such_option": 1}}
    with pytest.raises(ap.InputError, match="simulation.solver_options.levenberg-marquardt"):
        ap.design(ap.Scenario.model_validate(tiny_data))
    tiny_data["simulation"]["solver_options"] = {"nelder-mead": {"xatol": 1e-3}}
    with pytest.raises(ap.InputError, match="not one of the run's solvers"):
        ap.design(ap.Scenario.model_validate(tiny_data))


@pytest.mark.parametrize("damage", ["truncate", "garbage", "other-group"])
def test_a_corrupt_checkpoint_group_is_recomputed_with_a_warning(tiny_scenario, tmp_path, damage):
    reference = ap.design(tiny_scenario)
    ap.design(tiny_scenario, checkpoint_dir=tmp_path)
    saved = sorted(tmp_path.rglob("group-*.npz"))
    if damage == "truncate":
        saved[1].write_bytes(saved[1].read_bytes()[:100])
    elif damage == "garbage":
        saved[1].write_bytes(b"\x00not a zip file")
    else:  # a valid file with another group's contents (a different fusion key set)
        np.savez(saved[1], beyond=np.array(0.0), key_0=np.array(["x", "y"]), positions_0=np.zeros((2, 3)),
                 counts_0=np.array([1, 0]))
    resumed = ap.design(tiny_scenario, checkpoint_dir=tmp_path)
    pd.testing.assert_frame_equal(resumed.combinations, reference.combinations)
    assert any(w.startswith(f"checkpoint file {saved[1].name}") for w in resumed.warnings)


@pytest.mark.parametrize("solver", ["levenberg-marquardt", "gauss-newton", "nelder-mead"])
def test_score_layout_equals_the_design_row_of_that_group(tiny_data, solver):
    from anchorplan.pipeline import score_layout

    tiny_data["simulation"]["solvers"] = [solver]
    scenario = ap.Scenario.model_validate(tiny_data)
    result = ap.design(scenario)
    groups, _ = enumerate_combinations(scenario)
    for group in groups:
        row = result.combinations.iloc[group.index]
        score = score_layout(scenario, result.layouts[(group.arrangement, group.n_anchors)],
                             device=group.device.name, n_repeats=group.n_repeats, stream=group.index)
        assert score.mean_error == row["mean_error"] and score.p95_error == row["p95_error"]
        assert score.at(0.3) == (row["F_0.3"], row["F_low_0.3"], row["F_up_0.3"])
        block = result.errors[result.errors["combination"] == row["combination"]]
        np.testing.assert_array_equal(score.errors, block["error"].to_numpy())


def test_executor_is_a_replaceable_step(tiny_scenario):
    from anchorplan.pipeline import SerialExecutor

    seen = []

    class Recording(SerialExecutor):
        def run(self, tasks, on_progress=None, on_done=None):
            seen.extend(t.index for t in tasks)
            return list(reversed(super().run(list(reversed(tasks)), on_progress, on_done)))

    reference = ap.design(tiny_scenario)
    reordered = ap.design(tiny_scenario, executor=Recording())
    pd.testing.assert_frame_equal(reordered.combinations, reference.combinations)
    assert seen == list(range(4))


def test_planned_tasks_pickle(tiny_scenario):
    import pickle

    plan = ap.DesignChain().plan(tiny_scenario)
    again = pickle.loads(pickle.dumps(plan.tasks))
    from anchorplan.pipeline._tasks import run_task

    first = run_task(again[0]).positions
    np.testing.assert_array_equal(first[("mean-position", "levenberg-marquardt")],
                                  run_task(plan.tasks[0]).positions[("mean-position", "levenberg-marquardt")])
