"""examples/nlos_check.py on the copied DW1000 static slice (tests/data/README.md): the NLOS
condition as a stand-in material reproduces the held-out NLOS − LOS mean range error."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[2]
SLICE = ROOT / "tests" / "data" / "dw1000_static_slice.csv"


@pytest.fixture(scope="module")
def nlos_check():
    spec = importlib.util.spec_from_file_location("nlos_check", ROOT / "examples" / "nlos_check.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


def test_held_out_split_is_half_the_setups_measured_in_both_conditions(nlos_check):
    table = pd.read_csv(SLICE)
    calibration, held_out = nlos_check.split_setups(table, seed=0)
    setups = lambda t: set(map(tuple, t[["anchor", "true_distance"]].drop_duplicates().to_numpy()))
    assert not setups(calibration) & setups(held_out)
    assert len(setups(calibration)) == len(setups(held_out)) == len(setups(table)) // 2
    assert set(calibration["condition"]) == set(held_out["condition"]) == {"LOS", "NLOS"}


def test_simulated_difference_lies_in_the_measured_interval(nlos_check):
    check = nlos_check.nlos_check(pd.read_csv(SLICE), seed=0, realisations=100)
    assert check.n_held_out == 6 and check.low < check.measured < check.high
    assert check.within


def test_simulated_difference_is_the_difference_of_the_fitted_bias_lines(nlos_check):
    # the accuracy term is zero-mean: over many draws Δ → mean_g (β_NLOS(d_g) − β_LOS(d_g))
    table = pd.read_csv(SLICE)
    _, held_out = nlos_check.split_setups(table, seed=0)
    fitted = _fit(nlos_check, table)
    distances = held_out["true_distance"].drop_duplicates().to_numpy()
    expected = np.mean(fitted.device("NLOS").biased(distances) - fitted.device("LOS").biased(distances))
    simulated = nlos_check.simulated_difference(held_out, fitted.device("LOS"), fitted.device("NLOS"), 400, 0)
    accuracy = max(fitted.device("LOS").accuracy, fitted.device("NLOS").accuracy)
    assert simulated == pytest.approx(expected, abs=3 * accuracy / np.sqrt(3 * 400 * len(distances)) + 1e-3)


def _fit(module, table):
    import tempfile

    calibration, _ = module.split_setups(table, seed=0)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "calibration.csv"
        calibration.to_csv(path, index=False)
        return module.calibrate_device(path, name="dw1000-static", seed=0)
