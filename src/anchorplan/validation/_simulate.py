"""The simulated side: the same setup drawn through the device model and solved the same way.

Random streams: the experiment's seed spawns one key per purpose (``STREAMS``); each tag
item (a point realisation, or an epoch) then has its own key, as in a design run, so the
numbers do not depend on batching.
"""

from __future__ import annotations

import numpy as np

from anchorplan.models._device import DeviceModel
from anchorplan.ranging import combination_keys, delayed_positions, ideal_ranges, motion_ranges, perturb_ranges, tag_keys
from anchorplan.validation._solve import SolverSetup, position_errors, solve_epochs

STREAMS = ("points", "epochs")


def stream_key(seed: int, purpose: str) -> np.uint64:
    """Key of the random stream for ``purpose`` (one of ``STREAMS``)."""
    return combination_keys(seed, len(STREAMS))[STREAMS.index(purpose)]


def simulate_point_errors(
    setup: SolverSetup,
    device: DeviceModel,
    positions: np.ndarray,
    repeats: np.ndarray,
    realisations: int,
    bias_mode: str,
    key: np.uint64,
) -> np.ndarray:
    """Errors of repeated localizations at fixed points, for several accuracy draws.

    Parameters
    ----------
    setup : SolverSetup
    device : DeviceModel
    positions : (T, 3) array [m]
        True points (z = tag height in a planar experiment).
    repeats : (T,) int array
        Localizations per realisation at each point.
    realisations : int
        Independent experiments B at each point (fresh per-pair accuracy draws).
    bias_mode : str
    key : uint64
        Random stream.

    Returns
    -------
    (T, B, R_max) array [m]
        Error of each localization; NaN past a point's own repeat count.
    """
    points = np.asarray(positions, float)
    n_points = points.shape[0]
    r_max = int(np.max(repeats))
    items = np.repeat(points, realisations, axis=0)  # point-major: item = point · B + b
    ranges = perturb_ranges(ideal_ranges(setup.anchors, items), device, r_max, tag_keys(key, np.arange(items.shape[0])), bias_mode)
    used = np.arange(r_max)[None, :] < np.repeat(np.asarray(repeats), realisations)[:, None]
    ranges = np.where(used[..., None], ranges, np.nan)
    estimates = solve_epochs(setup, ranges)
    errors = position_errors(items[:, None, :], estimates, setup.tag_height is not None)
    return errors.reshape(n_points, realisations, r_max)


def simulate_epoch_positions(
    setup: SolverSetup,
    device: DeviceModel,
    truth: np.ndarray,
    available: np.ndarray | None,
    bias_mode: str,
    key: np.uint64,
    time: np.ndarray | None = None,
    trajectory=None,
    realisations: int = 1,
) -> np.ndarray:
    """R simulated runs, one localization per epoch each, with the anchors that epoch had.

    Without motion terms (``device.motion`` None) every epoch of every run is an independent
    static draw: run r, epoch e has key ``tag_keys(key, [r·E + e])``. With them each run is one
    time series (``ranging.motion_ranges``, track r keyed ``tag_keys(key, [r])``): latency,
    motion σ, outliers and AR(1) errors along ``time``; 'per-pair' then draws the accuracy term
    once per anchor for the whole run, 'per-measurement' per epoch (serially correlated with the
    correlation time); epochs where ``available`` lacks an anchor draw outliers with
    ``motion.outlier_probability_incomplete`` where the device sets it. Run 0 is what a single
    realisation draws, and a run's numbers do not depend on R.

    Parameters
    ----------
    truth : (E, 3) array [m]
        True position of each epoch (z = tag height in a planar experiment).
    available : (E, K) bool array or None
        Anchors ranged in each measured epoch (None: all).
    time : (E,) array [s], optional
        Epoch times, increasing; needed with motion terms.
    trajectory : validation Trajectory, optional
        Ground truth finer than the epochs: the delayed positions p(t − latency) are taken from
        it (in a planar experiment z is the epochs' own, the tag height).
    realisations : int
        Independent simulated runs R [-].

    Returns
    -------
    (R, E, 3) array [m]
        NaN where the epoch has too few anchors.
    """
    points = np.asarray(truth, float)
    n_epochs = points.shape[0]
    if device.motion is not None and time is not None and n_epochs > 0:
        incomplete = None if available is None else ~np.all(available, axis=1)
        ranges = _series_ranges(setup, device, points, np.asarray(time, float), trajectory, bias_mode, key, realisations,
                                incomplete)
    else:
        items = np.tile(points, (realisations, 1))  # run-major: item = r · E + e
        keys = tag_keys(key, np.arange(realisations * n_epochs))
        ranges = perturb_ranges(ideal_ranges(setup.anchors, items), device, 1, keys, bias_mode)[:, 0, :]
        ranges = ranges.reshape(realisations, n_epochs, -1)
    if available is not None:
        ranges = np.where(available[None], ranges, np.nan)
    return solve_epochs(setup, ranges.reshape(realisations * n_epochs, -1)).reshape(realisations, n_epochs, 3)


def _series_ranges(setup: SolverSetup, device: DeviceModel, points: np.ndarray, time: np.ndarray, trajectory,
                   bias_mode: str, key: np.uint64, realisations: int, incomplete: np.ndarray | None = None) -> np.ndarray:
    """(R, E, K) ranges of R runs, each one track of the motion model along the same epochs;
    ``incomplete`` (E,) the measured epochs that lack an anchor's range (their outlier probability)."""
    delayed = None
    if trajectory is not None:
        assert device.motion is not None
        delayed = trajectory.at(time - device.motion.latency)
        outside = ~np.all(np.isfinite(delayed), axis=1)
        if setup.tag_height is not None:
            delayed[:, 2] = points[:, 2]
        # before the record starts: the epochs' own interpolation (the first segment extended)
        if outside.any():
            delayed[outside] = delayed_positions(points[None], time, device.motion.latency)[0][outside]
        delayed = np.broadcast_to(delayed, (realisations,) + delayed.shape)
    tracks = np.broadcast_to(points, (realisations,) + points.shape)
    return motion_ranges(setup.anchors, tracks, time, device, tag_keys(key, np.arange(realisations)), bias_mode,
                         delayed=delayed, incomplete=incomplete)
