"""Static and dynamic validation on synthetic experiments where the truth is known."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.optimize import least_squares
from scipy import stats

import validation_synthetic as synthetic
from anchorplan.validation import fit_line, planar_least_squares, validate


def test_static_compatible_when_the_model_is_right(tmp_path):
    result = validate(synthetic.write_static(tmp_path))
    assert all(p.compatible for p in result.static.points)
    assert result.summary()["static"]["compatible_points"] == {"compatible": 6, "compared": 6}


def test_static_incompatible_when_sigma_is_wrong_by_three(tmp_path):
    result = validate(synthetic.write_static(tmp_path, model_sigma=3 * synthetic.SIGMA))
    assert sum(not p.compatible for p in result.static.points) >= 5
    # Position error scales with σ: the simulated mean error about triples.
    ratio = result.static.simulated.mean / result.static.measured.mean
    assert 2.3 < ratio < 3.7


def test_static_point_numbers_match_a_hand_computation(tmp_path):
    result = validate(synthetic.write_static(tmp_path))
    table = result.static.localizations
    k = result.experiment.comparison.coverage_factor
    for point in result.static.points:
        measured = table[(table["source"] == "measured") & (table["point"] == point.name)]["error"].to_numpy()
        assert point.measured.n == measured.size == 60
        assert point.measured.mean == pytest.approx(measured.mean())
        assert point.measured.uncertainty == pytest.approx(k * measured.std(ddof=1) / np.sqrt(measured.size))
        simulated = table[(table["source"] == "simulated") & (table["point"] == point.name)]
        realisation_means = simulated.groupby("realisation")["error"].mean().to_numpy()
        assert realisation_means.size == 20
        assert point.simulated.mean == pytest.approx(realisation_means.mean())
        assert point.simulated.uncertainty == pytest.approx(k * realisation_means.std(ddof=1))
        en = abs(point.measured.mean - point.simulated.mean) / np.hypot(point.measured.uncertainty, point.simulated.uncertainty)
        assert point.normalized_error == pytest.approx(en)
        # The measured error is the norm of estimate − truth (eq. 1).
        rows = table[(table["source"] == "measured") & (table["point"] == point.name)]
        truth = np.array(synthetic.STATIC_POINTS[point.name])
        assert np.allclose(np.linalg.norm(rows[["x", "y", "z"]].to_numpy() - truth, axis=1), rows["error"])


def test_planar_static_experiment_is_solved_and_scored_in_2d(tmp_path):
    result = validate(synthetic.write_static(tmp_path, tag_height=1.2))
    assert result.experiment.planar and "planar" in result.notes[0]
    table = result.static.localizations
    measured = table[table["source"] == "measured"]
    assert np.all(measured["z"] == 1.2)
    truth = np.array([synthetic.STATIC_POINTS[p][:2] for p in measured["point"]])
    assert np.allclose(np.linalg.norm(measured[["x", "y"]].to_numpy() - truth, axis=1), measured["error"])
    assert all(p.compatible for p in result.static.points)


def test_static_epochs_without_sample_column_pair_the_nth_ranges(tmp_path):
    with_sample = validate(synthetic.write_static(tmp_path, with_sample=True))
    without = validate(synthetic.write_static(tmp_path, with_sample=False))
    for a, b in zip(with_sample.static.points, without.static.points):
        assert a.measured.mean == pytest.approx(b.measured.mean)


def test_dynamic_compatible_when_the_model_is_right(tmp_path):
    result = validate(synthetic.write_dynamic(tmp_path))
    assert all(p.compatible for p in result.dynamic.paths)
    assert all(w.compatible for w in result.dynamic.waypoints)
    east = next(p for p in result.dynamic.paths if p.name == "east")
    # By the membership rule: epochs (mean time of a round = start + 3 ms) whose true position
    # projects onto the 16 m leg within the 0.5 m corridor, outside the stop 16.2-21.8 s —
    # the leg itself, the stop's ends and the first 0.5 m of the turn north.
    times = np.arange(0.05, 27.9, 0.1) + 0.003
    truth = synthetic.route_position(times)
    on_leg = (truth[:, 0] >= 2.0) & (truth[:, 0] <= 18.0) & (np.abs(truth[:, 1] - 2.0) <= 0.5)
    stopped = (times >= 16.2) & (times <= 21.8)
    assert east.measured.n == int((on_leg & ~stopped).sum())
    assert result.dynamic.waypoints[0].measured.n == int(stopped.sum()) == 56


def test_dynamic_incompatible_when_sigma_is_wrong_by_three(tmp_path):
    result = validate(synthetic.write_dynamic(tmp_path, model_sigma=3 * synthetic.SIGMA))
    assert not result.dynamic.waypoints[0].compatible
    assert result.dynamic.simulated.mean > 2.3 * result.dynamic.measured.mean


def test_dynamic_paths_detect_an_unmodelled_range_bias(tmp_path):
    biased = validate(synthetic.write_dynamic(tmp_path, offset=0.3))
    assert not any(p.compatible for p in biased.dynamic.paths)
    modelled = validate(synthetic.write_dynamic(tmp_path, offset=0.3, model_offset=0.3))
    assert all(p.compatible for p in modelled.dynamic.paths)


def test_dynamic_error_along_the_run_is_horizontal_for_a_planar_experiment(tmp_path):
    epochs = validate(synthetic.write_dynamic(tmp_path)).dynamic.epochs
    assert np.all(epochs["measured_z"] == 1.0)
    horizontal = np.hypot(epochs["measured_x"] - epochs["true_x"], epochs["measured_y"] - epochs["true_y"])
    assert np.allclose(horizontal, epochs["measured_error"])
    assert np.all(np.diff(epochs["time"]) > 0)


def test_line_fit_and_band_match_the_textbook_formulas():
    rng = np.random.default_rng(3)
    s = np.linspace(0, 10, 40)
    c = 0.1 + 0.02 * s + rng.normal(0, 0.05, s.size)
    fit = fit_line(s, c, 0.95, serial_correlation=False)
    assert (fit.autocorrelation, fit.n_effective) == (0.0, s.size)
    reference = stats.linregress(s, c)
    assert fit.slope == pytest.approx(reference.slope)
    assert fit.intercept == pytest.approx(reference.intercept)
    residual = c - (reference.intercept + reference.slope * s)
    s_hat = np.sqrt(residual @ residual / (s.size - 2))
    t = stats.t.ppf(0.975, s.size - 2)
    x0 = 7.5
    expected = t * s_hat * np.sqrt(1 / s.size + (x0 - s.mean()) ** 2 / ((s - s.mean()) ** 2).sum())
    assert fit.band(np.array([x0]))[0] == pytest.approx(expected)
    # Default: the same line, the band widened by the AR(1) effective sample size.
    corrected = fit_line(s, c, 0.95)
    assert corrected.slope == pytest.approx(fit.slope) and corrected.intercept == pytest.approx(fit.intercept)
    rho = np.clip((residual[:-1] @ residual[1:]) / (residual @ residual), 0.0, 0.99)
    n_eff = s.size * (1 - rho) / (1 + rho)
    assert corrected.autocorrelation == pytest.approx(rho)
    assert corrected.n_effective == pytest.approx(n_eff)
    t_eff = stats.t.ppf(0.975, max(n_eff - 2, 1))
    assert corrected.band(np.array([x0]))[0] == pytest.approx(expected / t * t_eff * np.sqrt(s.size / n_eff))


def _ar1(rng, rho, n, sigma=0.05, burn_in=200):
    """AR(1) noise e_i = ρ e_{i−1} + w_i, w ~ N(0, σ²), started in its stationary state."""
    w = rng.normal(0.0, sigma, n + burn_in)
    e = np.empty_like(w)
    e[0] = w[0] / np.sqrt(1 - rho**2)
    for i in range(1, w.size):
        e[i] = rho * e[i - 1] + w[i]
    return e[burn_in:]


def _band_coverage(rho, n, seeds, serial_correlation):
    """Share of seeds whose 95 % band covers the true line at the middle and both ends."""
    s = np.linspace(0.0, 20.0, n)
    where = np.array([s.mean(), s[0], s[-1]])
    truth = 0.1 + 0.02 * where
    covered, n_eff = np.zeros(where.size), []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        fit = fit_line(s, 0.1 + 0.02 * s + _ar1(rng, rho, n), 0.95, serial_correlation)
        covered += np.abs(fit.predict(where) - truth) <= fit.band(where)
        n_eff.append(fit.n_effective)
    return covered / seeds, float(np.mean(n_eff))


def test_corrected_band_covers_the_true_line_under_ar1_noise():
    coverage, n_eff = _band_coverage(0.7, 200, 800, serial_correlation=True)
    assert np.all(np.abs(coverage - 0.95) <= 0.03), coverage
    assert n_eff == pytest.approx(200 * 0.3 / 1.7, rel=0.2)
    uncorrected, _ = _band_coverage(0.7, 200, 800, serial_correlation=False)
    assert np.all(uncorrected < 0.75), uncorrected


def test_independent_noise_keeps_n_eff_close_to_n_and_nominal_coverage():
    coverage, n_eff = _band_coverage(0.0, 200, 800, serial_correlation=True)
    assert n_eff > 0.9 * 200
    assert np.all(np.abs(coverage - 0.95) <= 0.025), coverage


def test_autocorrelation_is_clipped():
    from anchorplan.validation._paths import lag1_autocorrelation
    assert lag1_autocorrelation(np.array([1.0, -1.0, 1.0, -1.0, 1.0])) == 0.0
    assert lag1_autocorrelation(np.ones(1000)) == 0.99


def test_planar_solver_finds_the_2d_minimum():
    rng = np.random.default_rng(4)
    anchors = np.array([[2.58, 0.87, 1.97], [2.58, -0.87, 1.97], [2.58, -0.87, 0.5], [0.69, 0.87, 0.5]])
    tags = np.column_stack([rng.uniform(-5, 40, 50), rng.uniform(-5, 5, 50), np.full(50, 1.1)])
    ranges = np.linalg.norm(tags[:, None] - anchors, axis=-1) + rng.normal(0, 0.03, (50, 4))
    start = tags + np.column_stack([rng.normal(0, 0.5, (50, 2)), np.zeros(50)])
    positions, converged = planar_least_squares(anchors, ranges, 1.1, start)
    assert converged.all() and np.all(positions[:, 2] == 1.1)
    for i in range(50):
        reference = least_squares(
            lambda p: np.linalg.norm(np.r_[p, 1.1] - anchors, axis=1) - ranges[i], positions[i, :2],
            xtol=1e-15, ftol=1e-15, gtol=1e-15,
        ).x
        assert np.allclose(positions[i, :2], reference, atol=1e-6)


def test_validation_is_reproducible(tmp_path):
    a = validate(synthetic.write_dynamic(tmp_path)).dynamic.epochs
    b = validate(synthetic.write_dynamic(tmp_path)).dynamic.epochs
    pd.testing.assert_frame_equal(a, b)


def test_path_verdict_with_ar1_errors_on_both_sides(monkeypatch):
    """Same true line, AR(1) cross-track errors measured and simulated: mostly compatible now."""
    from anchorplan.validation import _paths

    n = 200
    truth = np.column_stack([np.linspace(0.0, 20.0, n), np.zeros(n), np.ones(n)])
    start, end = np.array([0.0, 0.0, 1.0]), np.array([20.0, 0.0, 1.0])

    def share_compatible(seeds=150):
        compatible, n_eff = 0, []
        for seed in range(seeds):
            rng = np.random.default_rng(seed)
            measured, simulated = truth.copy(), truth.copy()
            measured[:, 1] += _ar1(rng, 0.7, n)
            simulated[:, 1] += _ar1(rng, 0.7, n)
            path = _paths.compare_path("p", start, end, measured, simulated, truth, 0.95)
            compatible += path.compatible
            n_eff.append(path.measured.n_effective)
        return compatible / seeds, float(np.mean(n_eff))

    share, n_eff = share_compatible()
    assert share > 0.8 and n_eff < 0.5 * n
    original = _paths.fit_line
    monkeypatch.setattr(_paths, "fit_line", lambda s, c, confidence: original(s, c, confidence, serial_correlation=False))
    share, n_eff = share_compatible()
    assert share < 0.5 and n_eff == n  # independent-residual bands are far too narrow


def test_dynamic_simulation_with_the_runs_latency_predicts_its_error(tmp_path):
    # ranges 0.3 s late at 1 m/s: each range short or long by radial speed × 0.3 s (up to 0.3 m)
    late = validate(synthetic.write_dynamic(tmp_path, latency=0.3)).dynamic
    modelled = validate(synthetic.write_dynamic(tmp_path, latency=0.3, model_motion={"latency": 0.3})).dynamic
    moving = late.epochs["waypoint"] == ""
    measured = late.epochs["measured_error"][moving].mean()
    assert late.epochs["simulated_error"][moving].mean() < 0.5 * measured
    assert modelled.epochs["simulated_error"][moving].mean() == pytest.approx(measured, rel=0.15)
    # the still stop is not delayed: both sides agree there with or without latency
    assert modelled.waypoints[0].compatible


def test_dynamic_simulation_without_motion_terms_is_unchanged_by_the_time_series_path(tmp_path):
    plain = validate(synthetic.write_dynamic(tmp_path)).dynamic.epochs
    zero = validate(synthetic.write_dynamic(tmp_path, model_motion={})).dynamic.epochs
    # motion terms all off: the same distribution, other draws (one track key, not one per epoch)
    assert zero["simulated_error"].mean() == pytest.approx(plain["simulated_error"].mean(), rel=0.1)


def test_dynamic_simulation_with_a_correlation_time_has_correlated_errors_along_the_run(tmp_path):
    def lag1(model_motion):
        epochs = validate(synthetic.write_dynamic(tmp_path, model_motion=model_motion)).dynamic.epochs
        moving = epochs[epochs["waypoint"] == ""]
        dx = (moving["simulated_x"] - moving["true_x"]).to_numpy()
        return np.corrcoef(dx[:-1], dx[1:])[0, 1]

    # epochs 0.1 s apart: range errors with ρ = exp(−0.1 / 1.0) = 0.90 carry into the positions
    assert abs(lag1({})) < 0.2
    assert lag1({"correlation_time": 1.0}) > 0.75
