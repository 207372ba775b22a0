"""Motion terms fitted to runs drawn by the simulator's own motion kernel, and ``calibrate --dynamic``."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from anchorplan.calibration._dynamic import fit_motion
from anchorplan.calibration._dynamic_device import motion_device, motion_terms
from anchorplan.calibration._dynamic_runs import combine_runs, residuals
from anchorplan.calibration._dynamic_synthetic import ANCHORS, synthetic_run
from anchorplan.frontends.cli import app
from anchorplan.models._device import DeviceModel, MotionTerms, load_device_file

TRUTH = dict(latency=0.15, sigma_in_motion=0.05, outlier_probability=0.01, outlier_scale=1.0, correlation_time=1.0)


def _device(**motion) -> DeviceModel:
    return DeviceModel(name="synthetic", accuracy=0.05, sigma_bin_edges=(0.0, 50.0), sigma=(0.03,), bias_offset=0.05,
                       bias_scale=0.005, motion=MotionTerms(**(motion or TRUTH)))


def test_residuals_at_the_true_latency_have_no_radial_speed_term():
    # Without random terms the residual at the true latency is exactly zero; at latency 0 it is
    # −(1 + bias_scale) × (d(t) − d(t − L)) ≈ −(1 + bias_scale) · L · radial speed.
    device = DeviceModel(name="exact", accuracy=0.0, sigma_bin_edges=(0.0, 50.0), sigma=(0.0,), bias_offset=0.05,
                         bias_scale=0.005, motion=MotionTerms(latency=0.2))
    run = synthetic_run(device, duration=20.0)
    assert np.max(np.abs(residuals(run, device, 0.2)[0])) < 1e-4  # truth sampled every 10 ms
    d_now, d_then = run.distances(np.array([0.0, 0.2]))
    assert residuals(run, device, 0.0)[0] == pytest.approx(-(1.005) * (d_now - d_then), abs=1e-4)


def test_fit_recovers_the_kernel_terms_within_their_intervals():
    """The fast CI version of benchmarks/dynamic_fit_recovery.py (100 trials of 120 s there):
    24 seeded runs of 60 s, 30 replicates each; every term's 95 % interval covers the truth
    in at least 19 of the 24 (a true 95 % interval fails that with P = 0.001, a 70 % one
    passes it with P = 0.23; latency is at 20 of 24 here, 94–95 % in the benchmark), none is
    degenerate or wider than 5 × the value (4 × at 120 s, × √2 at half the length), and the
    intervals are centred on their estimates (latency: symmetric)."""
    covered = dict.fromkeys(TRUTH, 0)
    for seed in range(24):
        fit = fit_motion(synthetic_run(_device(), duration=60.0, seed=seed), _device(), n_replicates=30, tails="positive",
                         seed=seed)
        estimates = {"latency": fit.latency, "sigma_in_motion": fit.sigma_in_motion,
                     "outlier_probability": fit.outlier_probability, "outlier_scale": fit.positive_scale,
                     "correlation_time": fit.correlation_time}
        for name, estimate in estimates.items():
            width = estimate.high - estimate.low
            assert 0 < width < 5 * TRUTH[name], (seed, name, estimate)
            assert estimate.low < estimate.value < estimate.high
            covered[name] += estimate.low <= TRUTH[name] <= estimate.high
        assert fit.latency.value - fit.latency.low == pytest.approx(fit.latency.high - fit.latency.value)
        assert fit.mean.value == pytest.approx(0.0, abs=0.03)  # the static bias line is the kernel's
        assert fit.update_interval == pytest.approx(0.1)
    assert all(n >= 19 for n in covered.values()), covered


def test_latency_off_means_a_latency_near_zero():
    device = _device(sigma_in_motion=0.05)
    fit = fit_motion(synthetic_run(device, duration=60.0, seed=1), device, n_replicates=0, tails="none")
    assert abs(fit.latency.value) < 0.01
    assert fit.outlier_probability.value == 0.0
    assert fit.correlation_time.value < 0.05  # independent epochs: ρ₁ ≈ 0
    assert np.isnan(fit.latency.low)  # no replicates, no interval


def test_combined_runs_keep_their_own_anchors_and_clock():
    a, b = (synthetic_run(_device(), duration=10.0, seed=s) for s in (0, 1))
    both = combine_runs([a, b], (-0.2, 0.5))
    assert both.anchors.shape == (8, 3) and set(np.unique(both.anchor)) == set(range(8))
    assert np.all(np.diff(both.time) >= 0)
    second = both.anchor >= 4
    # The second run's ranges, shifted in time, still see their own truth at their own anchors.
    np.testing.assert_allclose(both.select(second).distances(0.0)[0],
                               b.select((b.time - 0.5 >= b.truth_time[0]) & (b.time + 0.2 <= b.truth_time[-1])).distances(0.0)[0])
    np.testing.assert_array_equal(both.select(second).anchor_run, [0, 0, 0, 0, 1, 1, 1, 1])


def test_a_run_offset_shared_by_its_anchors_is_not_anchor_spread():
    # Two runs drawn alike, the second with every range 0.2 m longer: the spread of the anchors'
    # means is the within-run one, as for each run alone, not the 0.1 m the shift would add.
    a, b = (synthetic_run(_device(), duration=30.0, seed=s) for s in (3, 4))
    shifted = type(b)(b.time, b.anchor, b.range + 0.2, b.anchors, b.truth_time, b.truth)
    alone = [fit_motion(r, _device(), n_replicates=0).anchor_spread.value for r in (a, b)]
    both = fit_motion([a, shifted], _device(), n_replicates=0).anchor_spread.value
    assert both == pytest.approx(np.sqrt(np.mean(np.square(alone))), rel=0.1)
    assert both < 0.06


def test_weibull_outliers_are_fitted_with_their_shape_and_reach_the_device_file():
    truth = dict(TRUTH, outlier_probability=0.03, outlier_scale=2.0, outlier_shape=2.0)
    device = _device(**truth)
    fit = fit_motion(synthetic_run(device, duration=120.0, seed=5), device, n_replicates=30, tails="positive",
                     outlier_shape=True)
    assert fit.positive_shape.low <= 2.0 <= fit.positive_shape.high
    assert fit.positive_shape.low > 1.0  # an exponential (k = 1) is ruled out
    assert fit.positive_scale.low <= 2.0 <= fit.positive_scale.high
    assert fit.outlier_probability.low <= 0.03 <= fit.outlier_probability.high
    assert motion_terms(fit).outlier_shape == pytest.approx(fit.positive_shape.value)
    exponential = fit_motion(synthetic_run(device, duration=120.0, seed=5), device, n_replicates=0, tails="positive")
    assert exponential.positive_shape.value == 1.0 and motion_terms(exponential).outlier_shape == 1.0


def test_device_file_terms():
    fit = fit_motion(synthetic_run(_device(), duration=60.0, seed=2), _device(), n_replicates=0)
    terms = motion_terms(fit)
    tail = fit.dominant_tail()
    assert tail == "positive"  # the kernel's outliers are long ranges
    assert terms.outlier_probability == pytest.approx(fit.positive_probability.value)
    assert terms.outlier_scale == pytest.approx(fit.positive_scale.value)
    assert terms.latency == pytest.approx(max(fit.latency.value, 0.0))
    assert terms.correlation_time == pytest.approx(fit.correlation_time.value)
    static = _device()
    fitted = motion_device(fit, static, "fitted")
    assert fitted.bias_offset == pytest.approx(static.bias_offset + fit.mean.value)
    # A ← √3 × spread of the anchors' means; σ per bin ← the independent scatter in motion
    # (one bin here), the motion σ then not added a second time.
    assert fitted.accuracy == pytest.approx(np.sqrt(3) * fit.anchor_spread.value)
    assert fitted.sigma == pytest.approx((max(fit.independent_bins[0][3], 0.03),))
    assert fitted.sigma[0] == pytest.approx(fit.sigma_independent.value, rel=1e-9)
    assert fitted.motion.sigma_in_motion == 0.0
    # The kernel drew σ = √(0.03² + 0.05²) independent per anchor, no common part.
    assert fit.sigma_independent.value == pytest.approx(np.hypot(0.03, 0.05), rel=0.1)
    assert fit.sigma_common.value < 0.01
    assert fitted.calibration["motion"]["latency"]["value"] == pytest.approx(fit.latency.value)
    assert fitted.calibration["motion"]["static_accuracy"] == static.accuracy


def _write_experiment(folder, device: DeviceModel, seed: int = 0):
    run = synthetic_run(device, duration=40.0, seed=seed)
    pd.DataFrame({"time": run.truth_time, "x": run.truth[:, 0], "y": run.truth[:, 1], "z": run.truth[:, 2]}).to_csv(
        folder / "truth.csv", index=False)
    pd.DataFrame({"time": run.time, "anchor": [f"A{k}" for k in run.anchor], "range": run.range}).to_csv(
        folder / "ranges.csv", index=False)
    static = device.model_dump(mode="json")
    static.pop("motion", None)
    (folder / "static.yaml").write_text(yaml.safe_dump(static))
    experiment = {
        "name": "synthetic-run", "anchors": {f"A{k}": a.tolist() for k, a in enumerate(ANCHORS)},
        "device": {"file": "static.yaml"}, "dynamic": {"trajectory": "truth.csv", "measurements": "ranges.csv"},
    }
    (folder / "experiment.yaml").write_text(yaml.safe_dump(experiment))
    return folder / "experiment.yaml"


def test_cli_writes_a_device_file_usable_everywhere(tmp_path):
    experiment = _write_experiment(tmp_path, _device())
    out = tmp_path / "fitted.yaml"
    result = CliRunner().invoke(app, ["calibrate", "--dynamic", str(experiment), "--out", str(out), "--replicates", "10"])
    assert result.exit_code == 0, result.output
    device = load_device_file(out)
    assert device.motion is not None and device.motion.latency == pytest.approx(0.15, abs=0.05)
    assert (tmp_path / "fitted-run-length.csv").is_file()
    assert "latency" in result.output and "how much of a run is enough" in result.output


def test_cli_outlier_options_give_the_library_fit(tmp_path):
    # --weibull-outliers / --incomplete-outliers are fit_motion's outlier_shape / outlier_incomplete
    from anchorplan.calibration._dynamic_runs import run_ranges_from_experiment
    from anchorplan.validation import load_experiment

    experiment = _write_experiment(tmp_path, _device(**{**TRUTH, "outlier_probability": 0.02}))
    out = tmp_path / "fitted.yaml"
    result = CliRunner().invoke(app, ["calibrate", "--dynamic", str(experiment), "--out", str(out), "--replicates", "5",
                                      "--weibull-outliers", "--incomplete-outliers"])
    assert result.exit_code == 0, result.output
    loaded = load_experiment(str(experiment))
    fit = fit_motion([run_ranges_from_experiment(loaded)], loaded.device, n_replicates=5, outlier_shape=True,
                     outlier_incomplete=True)
    assert "tail shape k" in result.output and "probability incomplete" in result.output
    fitted = load_device_file(out).motion
    assert fitted == motion_device(fit, loaded.device, "fitted").motion
    assert fitted.outlier_shape != 1.0  # (no epoch of this synthetic run lacks a range: no split in the file)
    plain = tmp_path / "plain.yaml"
    assert CliRunner().invoke(app, ["calibrate", "--dynamic", str(experiment), "--out", str(plain), "--replicates", "5"]).exit_code == 0
    plain_fit = fit_motion([run_ranges_from_experiment(loaded)], loaded.device, n_replicates=5)
    assert load_device_file(plain).motion == motion_device(plain_fit, loaded.device, "plain").motion
    assert load_device_file(plain).motion.outlier_shape == 1.0


@pytest.mark.parametrize("option, value", [("--tails", "sideways"), ("--replicates", "-1"), ("--min-speed", "0"),
                                           ("--confidence", "1.5")])
def test_cli_refuses_bad_options_and_writes_nothing(tmp_path, option, value):
    experiment = _write_experiment(tmp_path, _device())
    out = tmp_path / "fitted.yaml"
    result = CliRunner().invoke(app, ["calibrate", "--dynamic", str(experiment), "--out", str(out), option, value])
    assert result.exit_code == 2
    assert option in result.output
    assert not out.exists()


def test_static_mode_takes_one_file(tmp_path):
    result = CliRunner().invoke(app, ["calibrate", "a.csv", "b.csv", "--out", str(tmp_path / "d.yaml")])
    assert result.exit_code == 2 and "exactly one" in result.output


def test_distance_bins_without_ranges_borrow_from_the_nearest_bin_with_enough():
    # The synthetic tag stays 3–20 m from the anchors: bins 0–2 m and 30–100 m hold no ranges.
    device = DeviceModel(name="binned", accuracy=0.05, sigma_bin_edges=(0.0, 2.0, 10.0, 30.0, 100.0),
                         sigma=(0.03, 0.03, 0.03, 0.03), motion=MotionTerms(**TRUTH))
    fit = fit_motion(synthetic_run(device, duration=60.0, seed=3), device, n_replicates=0)
    (_, _, n0, v0), (_, _, n1, v1), (_, _, n2, v2), (_, _, n3, v3) = fit.independent_bins
    assert n0 == 0 and n3 == 0 and n1 > 200 and n2 > 200
    assert v0 == v1 and v3 == v2
    # The kernel's σ does not depend on distance: both bins near √(0.03² + 0.05²).
    assert v1 == pytest.approx(np.hypot(0.03, 0.05), rel=0.15) and v2 == pytest.approx(np.hypot(0.03, 0.05), rel=0.15)


def test_outlier_probability_split_by_the_epochs_completeness_reaches_the_device_file():
    run = synthetic_run(_device(), duration=60.0, seed=6)
    epoch = np.round(run.time / 0.1).astype(int)
    keep = ~((run.anchor == 0) & (epoch % 4 == 0))  # every 4th epoch lacks anchor 0
    fit = fit_motion(run.select(keep), _device(), n_replicates=0, tails="positive", outlier_incomplete=True)
    p_c, p_i = fit.by_epochs["positive_probability_complete"].value, fit.by_epochs["positive_probability_incomplete"].value
    # the kernel's outliers do not depend on the epochs: both near the true 1 %
    assert p_c == pytest.approx(0.01, abs=0.006) and p_i == pytest.approx(0.01, abs=0.01)
    terms = motion_terms(fit)
    assert terms.outlier_probability == pytest.approx(p_c) and terms.outlier_probability_incomplete == pytest.approx(p_i)
    assert motion_terms(fit_motion(run.select(keep), _device(), n_replicates=0, tails="positive")).outlier_probability_incomplete is None
