"""Several simulated runs of a dynamic experiment (``simulation.run_realisations``)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

import validation_synthetic as synthetic
from anchorplan.validation import validate
from anchorplan.validation._paths import RunsLineFit, fit_runs


@pytest.mark.parametrize("motion", [None, {"correlation_time": 0.5}])
def test_run_zero_is_the_single_run_and_the_statistics_pool_the_runs(tmp_path, motion):
    one = validate(synthetic.write_dynamic(tmp_path, model_motion=motion))
    four = validate(synthetic.write_dynamic(tmp_path, model_motion=motion, runs=4))
    # run 0 of four is the one-run result, draw for draw (each run keyed by its own index)
    pd.testing.assert_frame_equal(one.dynamic.epochs, four.dynamic.epochs)
    assert "run_realisations" not in one.summary()["simulation"] and one.dynamic.simulated_runs is None
    runs = four.dynamic.simulated_runs
    assert len(runs["mean_error"]) == 4
    assert runs["mean_error"][0] == pytest.approx(one.dynamic.simulated_summary["mean_error"], rel=1e-12)
    assert len(set(runs["mean_error"])) == 4  # the runs are different draws
    # every epoch is solved in every run, so the pooled mean is the runs' average
    assert four.dynamic.simulated_summary["n_failed"] == 0
    assert four.dynamic.simulated_summary["mean_error"] == pytest.approx(np.mean(runs["mean_error"]), rel=1e-12)
    assert four.dynamic.simulated_summary["n_points"] == 4 * one.dynamic.simulated_summary["n_points"]
    assert four.summary()["simulation"]["run_realisations"] == 4
    assert four.summary()["dynamic"]["simulated_runs"] == runs


def test_paths_of_several_runs_compare_with_the_runs_prediction_interval(tmp_path):
    result = validate(synthetic.write_dynamic(tmp_path, model_motion={"correlation_time": 0.5}, runs=5)).dynamic
    for path in result.paths:
        fit = path.simulated
        assert isinstance(fit, RunsLineFit) and fit.runs == 5
        # E_n is the gap over the simulated band alone: a run's own noise is in the runs' spread
        gap = np.abs(path.measured.predict(path.grid) - fit.predict(path.grid))
        np.testing.assert_allclose(path.normalized_error, gap / fit.band(path.grid))
        assert path.compatible == bool(path.normalized_error.max() <= 1.0)


def test_runs_line_fit_by_hand():
    s = np.tile(np.linspace(0.0, 10.0, 21), (3, 1))
    intercepts, slopes = np.array([0.1, -0.2, 0.4]), np.array([0.01, 0.0, -0.02])
    rng = np.random.default_rng(3)
    c = intercepts[:, None] + slopes[:, None] * s + rng.normal(0.0, 1e-3, s.shape)
    fit = fit_runs(s, c, 0.95)
    assert fit.runs == 3
    assert fit.intercepts == pytest.approx(tuple(intercepts), abs=2e-3)
    assert fit.intercept == pytest.approx(np.mean(fit.intercepts)) and fit.slope == pytest.approx(np.mean(fit.slopes))
    at = np.array([0.0, 5.0, 10.0])
    lines = np.array(fit.intercepts)[:, None] + np.array(fit.slopes)[:, None] * at
    expected = stats.t.ppf(0.975, 2) * lines.std(axis=0, ddof=1) * np.sqrt(1 + 1 / 3)
    np.testing.assert_allclose(fit.band(at), expected)
    # one run: the plain fit; runs that cannot be fitted are left out, fewer than two: no fit
    assert not isinstance(fit_runs(s[:1], c[:1], 0.95), RunsLineFit)
    assert fit_runs(np.vstack([s[:1], np.zeros((1, 21))]), c[:2], 0.95) is None
