"""Which accuracy distribution fits (calibration._accuracy_gof), on point means of known shape."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, stats

from anchorplan.calibration import RangeMeasurements, calibrate_device
from anchorplan.calibration._accuracy_gof import accuracy_goodness_of_fit, uniform_plus_normal_cdf


def test_uniform_plus_normal_cdf_equals_the_numerical_convolution():
    a, s = 0.1, 0.03
    for x in (-0.15, -0.05, 0.0, 0.07, 0.14):
        direct, _ = integrate.quad(lambda u: stats.norm.cdf((x - u) / s) / (2 * a), -a, a)
        assert uniform_plus_normal_cdf(np.array([x]), a, s)[0] == pytest.approx(direct, abs=1e-10)


def _points(kind: str, n: int, rng) -> np.ndarray:
    if kind == "uniform":
        return rng.uniform(-0.1, 0.1, n)
    if kind == "normal":
        return rng.normal(0.0, 0.1 / np.sqrt(3), n)
    # heavy tails: mostly tight, a tenth displaced by ±0.3 m (multipath at some setups)
    return np.where(rng.random(n) < 0.1, rng.choice([-0.3, 0.3], n), rng.normal(0.0, 0.02, n))


@pytest.mark.parametrize("kind", ["uniform", "normal", "empirical"])
def test_the_generating_distribution_is_named_in_most_trials(kind):
    rng = np.random.default_rng(7)
    hits = 0
    for _ in range(40):
        x = _points(kind, 300, rng)
        accuracy = float(np.sqrt(3 * np.mean(x**2)))
        hits += accuracy_goodness_of_fit(x, accuracy, 0.0).best == kind
    assert hits >= 34


def _ranges(point_bias: np.ndarray, repeats: int, seed: int) -> RangeMeasurements:
    rng = np.random.default_rng(seed)
    distance = np.repeat(rng.uniform(1.0, 39.0, point_bias.size), repeats)
    measured = distance + 0.05 + np.repeat(point_bias, repeats) + rng.normal(0.0, 0.03, distance.size)
    return RangeMeasurements.from_arrays(distance, measured)


def test_calibrate_writes_samples_that_reproduce_the_accuracy_term():
    rng = np.random.default_rng(3)
    result = calibrate_device(_ranges(rng.uniform(-0.08, 0.08, 200), 20, 4))
    fit = result.fits["all"]
    assert fit.accuracy_fit.best == "uniform"
    device = result.device()
    samples = np.asarray(device.accuracy_samples)
    assert samples.size == 200
    # shrunk by the repeatability left in the means: their variance is A²/3
    assert np.mean(samples**2) == pytest.approx(device.accuracy**2 / 3, rel=1e-3)
    empirical = device.model_copy(update={"accuracy_distribution": "empirical"})
    assert empirical.accuracy_distribution == "empirical"
    assert result.report("all")["accuracy_distribution"]["best"] == "uniform"


def test_calibrate_command_names_the_fitting_distribution(tmp_path):
    import pandas as pd
    from typer.testing import CliRunner

    from anchorplan.frontends.cli import app
    from anchorplan.models import load_device_file

    rng = np.random.default_rng(5)
    data = _ranges(rng.normal(0.0, 0.05, 150), 10, 6)
    csv = tmp_path / "ranges.csv"
    pd.DataFrame({"true_distance": data.true_distance, "range": data.range}).to_csv(csv, index=False)
    out = tmp_path / "dev.yaml"
    run = CliRunner().invoke(app, ["calibrate", str(csv), "--out", str(out), "--subsets", "2", "--no-figures"])
    assert run.exit_code == 0, run.output
    assert "accuracy distribution: normal fits best" in " ".join(run.output.split())
    device = load_device_file(out)
    assert device.accuracy_distribution == "uniform" and len(device.accuracy_samples) == 150
