"""Synthetic dynamic runs with known motion terms, drawn by the simulator's own motion kernel.

For the recovery checks of ``calibrate --dynamic`` (tests and
``benchmarks/dynamic_fit_recovery.py``): a tag circles a rectangle of four anchors at constant
speed, ranging every anchor at each epoch; :func:`~anchorplan.ranging.motion_ranges` draws the
ranges (latency, motion σ, outliers, AR(1) errors) from a device with known ``motion`` terms.
"""

from __future__ import annotations

import numpy as np

from anchorplan.calibration._dynamic_runs import RunRanges
from anchorplan.models._device import DeviceModel
from anchorplan.ranging import motion_ranges, tag_keys

ANCHORS = np.array([[0.0, 0.0, 2.0], [10.0, 0.0, 2.0], [10.0, 6.0, 1.0], [0.0, 6.0, 1.0]])
"""Anchors of the synthetic runs [m]."""
CENTRE = np.array([5.0, 3.0])
"""Centre of the tag's circle [m]."""
TRUTH_STEP = 0.01
"""Time step of the synthetic ground truth [s]."""


def _circle(times: np.ndarray, radius: float, speed: float, height: float) -> np.ndarray:
    angle = speed / radius * np.asarray(times, float)
    return np.stack([CENTRE[0] + radius * np.cos(angle), CENTRE[1] + radius * np.sin(angle),
                     np.full_like(angle, height)], axis=-1)


def synthetic_run(
    device: DeviceModel,
    *,
    duration: float = 120.0,
    interval: float = 0.1,
    speed: float = 1.0,
    radius: float = 12.0,
    height: float = 1.0,
    seed: int = 0,
) -> RunRanges:
    """A run of ``duration`` [s] drawn from ``device`` (its ``motion`` terms included).

    Parameters
    ----------
    device : DeviceModel
    duration : float [s]
    interval : float [s]
        Update interval: every anchor is ranged once per epoch.
    speed : float [m/s]
        Tag speed along a circle of ``radius`` [m] at ``height`` [m] about :data:`CENTRE`.
    seed : int
        The run's random stream (``tag_keys(seed, [0])``).

    Returns
    -------
    RunRanges
        Ranges sorted by time (anchor order within an epoch), truth every :data:`TRUTH_STEP` s
        from one latency before the first epoch.
    """
    latency = device.motion.latency if device.motion is not None else 0.0
    epochs = np.arange(0.0, duration, interval)
    truth_time = np.arange(-max(latency, 0.0) - 1.0, duration + 1.0, TRUTH_STEP)
    positions = _circle(epochs, radius, speed, height)
    delayed = _circle(epochs - latency, radius, speed, height)
    ranges = motion_ranges(ANCHORS, positions[None], epochs, device, tag_keys(np.uint64(seed), np.arange(1)),
                           "per-pair", speeds=np.full((1, epochs.size), speed), delayed=delayed[None])[0]
    n_anchors = ANCHORS.shape[0]
    return RunRanges(
        time=np.repeat(epochs, n_anchors), anchor=np.tile(np.arange(n_anchors), epochs.size),
        range=ranges.ravel(), anchors=ANCHORS.copy(), truth_time=truth_time,
        truth=_circle(truth_time, radius, speed, height),
    )
