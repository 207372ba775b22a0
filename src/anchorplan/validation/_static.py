"""Static validation (paper Sec. IV-C-1, Fig. 6): mean error per known tag point."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from anchorplan.calibration._invalid import DroppedRanges
from anchorplan.validation._experiment import Experiment
from anchorplan.validation._limits import check_size
from anchorplan.validation._measured import StaticEpochs, read_static_measurements
from anchorplan.validation._points import (
    ErrorStatistics,
    PointComparison,
    compare_point,
    comparison_table,
    measured_statistics,
    simulated_statistics,
)
from anchorplan.validation._simulate import simulate_point_errors, stream_key
from anchorplan.validation._solve import SolverSetup, position_errors, solve_epochs


@dataclass(frozen=True)
class StaticValidation:
    """Per-point comparison of a static experiment.

    Attributes
    ----------
    points : tuple of PointComparison
        One per tag point, in the experiment's order.
    measured : ErrorStatistics or None
        Over every measured localization (None for a prediction).
    simulated : ErrorStatistics
        Over every simulated localization.
    localizations : pandas.DataFrame
        One row per localization: source, point, epoch (measured) or realisation/repeat
        (simulated), estimated x, y, z [m] (measured only), error [m].
    dropped : DroppedRanges or None
        Invalid measured ranges left out (``drop_invalid``); None when not asked for.
    """

    points: tuple[PointComparison, ...]
    measured: ErrorStatistics | None
    simulated: ErrorStatistics
    localizations: pd.DataFrame
    dropped: DroppedRanges | None = None

    def points_table(self) -> pd.DataFrame:
        """The numbers behind Fig. 6: one row per point."""
        return comparison_table(self.points, "point", spread=True)


def _true_points(experiment: Experiment) -> np.ndarray:
    assert experiment.static is not None
    points = np.array(list(experiment.static.points.values()), float)
    if experiment.tag_height is not None:
        points[:, 2] = experiment.tag_height
    return points


def validate_static(experiment: Experiment, setup: SolverSetup, *, drop_invalid: bool = False) -> StaticValidation:
    """Solve the measured epochs, simulate the same points, compare point by point.

    ``drop_invalid`` leaves invalid measured ranges out, counted (see ``calibration._invalid``).
    """
    static = experiment.static
    assert static is not None
    names = list(static.points)
    truth = _true_points(experiment)
    k = experiment.comparison.coverage_factor
    sim = experiment.simulation
    epochs: StaticEpochs | None = None
    measured_errors: list[np.ndarray] | None = None
    frames = []
    dropped = None
    if static.measurements is not None:
        epochs = read_static_measurements(static.measurements, names, list(experiment.anchors), drop_invalid=drop_invalid)
        dropped = epochs.dropped
        estimates = solve_epochs(setup, epochs.ranges)
        errors = position_errors(truth[epochs.point_index], estimates, experiment.planar)
        measured_errors = [errors[epochs.point_index == i] for i in range(len(names))]
        repeats = np.array([max(1, e.size) for e in measured_errors])
        frames.append(pd.DataFrame({
            "source": "measured",
            "point": np.array(names, dtype=object)[epochs.point_index],
            "epoch": pd.Series(epochs.point_index).groupby(epochs.point_index).cumcount().to_numpy(),
            "realisation": 0,
            "x": estimates[:, 0], "y": estimates[:, 1], "z": estimates[:, 2],
            "error": errors,
        }))
    else:
        repeats = np.full(len(names), sim.repeats)
    most = int(repeats.max())
    knob = ("simulation.bias_realisations", sim.bias_realisations) if epochs is not None else ("simulation.repeats", sim.repeats)
    check_size(
        *knob, float(len(names)) * sim.bias_realisations * most,
        f"{len(names)} points × {sim.bias_realisations} realisations × {most} repeats"
        + (" (the most measured epochs at a point)" if epochs is not None else ""),
    )
    simulated_errors = simulate_point_errors(
        setup, experiment.device, truth, repeats, sim.bias_realisations, sim.bias_mode, stream_key(sim.seed, "points")
    )
    comparisons = tuple(
        compare_point(
            names[i], truth[i], None if measured_errors is None else measured_errors[i],
            simulated_errors[i], k, int(repeats[i]),
        )
        for i in range(len(names))
    )
    t, b, r = np.meshgrid(np.arange(len(names)), np.arange(sim.bias_realisations), np.arange(simulated_errors.shape[2]), indexing="ij")
    used = r < repeats[t]
    frames.append(pd.DataFrame({
        "source": "simulated",
        "point": np.array(names, dtype=object)[t[used]],
        "epoch": r[used],
        "realisation": b[used],
        "x": np.nan, "y": np.nan, "z": np.nan,
        "error": simulated_errors[used],
    }))
    localizations = pd.concat(frames, ignore_index=True)
    measured_overall = None if measured_errors is None else measured_statistics(np.concatenate(measured_errors), k)
    # Every realisation holds the same localizations, so (B, n_total) is rectangular.
    per_realisation = np.swapaxes(simulated_errors, 0, 1)[np.swapaxes(used, 0, 1)].reshape(sim.bias_realisations, -1)
    simulated_overall = simulated_statistics(per_realisation, k)
    return StaticValidation(comparisons, measured_overall, simulated_overall, localizations, dropped)
