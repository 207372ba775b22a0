"""Ranges of a moving tag: time series of epochs with latency, motion scatter, outliers and AR(1) errors.

A track is one tag's sequence of E epochs at times t_e [s] and true positions p_e [m]. For
anchor a_k the range stamped t_e is built as (terms of :class:`~anchorplan.models.MotionTerms`,
each off by default):

1. latency L: d_e = ‖p(t_e − L) − a_k‖, p(·) linear between the epochs (extended along the
   first / last segment beyond them) unless the caller gives the delayed positions;
2. the device's bias and accuracy term, as for static tags (``ranging._perturb``); in
   'per-measurement' mode with a correlation time the accuracy term is serially correlated
   too: Φ of an AR(1) standard normal, mapped through the accuracy distribution's quantile,
   so its marginal is unchanged;
3. Gaussian scatter σ_e = sqrt(σ(d_e)² + σ_m²·[v_e > v_still] + (σ_v v_e)²), times an AR(1)
   standard normal w_e = ρ_e w_(e−1) + sqrt(1 − ρ_e²) z_e, ρ_e = exp(−(t_e − t_(e−1))/τ),
   w_0 = z_0: every w_e is N(0, 1), lag-1 correlation ρ;
4. outliers: with probability p an excess, exponential of mean s (Weibull s (−ln(1 − u))^(1/k)
   with shape k ≠ 1) or uniform on [0, s], long (+),
   short (−) or either; independent per range, or (burst length b > 1) per anchor a Markov
   on/off chain along the epochs: u_e < θ_e is on, θ_0 = p, θ_e = 1 − 1/b after an on epoch and
   q = p / (b (1 − p)) after an off one. Tied to missing ranges (p_i given and the caller marks
   the epochs that lack another anchor's range): outliers of complete epochs are independent
   with p, and the chain runs through each stretch of incomplete epochs only, started in its
   stationary state (θ = p_i at the stretch's first epoch, then 1 − 1/b after on and
   q_i = p_i / (b (1 − p_i)) after off), so every incomplete epoch has share p_i and a burst
   ends with its stretch — on the DW1000 runs 113 of 139 bursts lie within one such stretch.
   The sign of 'both' is u_e < θ_e / 2 (given on, u_e/θ_e is uniform), so it needs no stream
   of its own.

Draws are counter-based (``ranging._streams``): track key × salt, counter e·K + k, so the
numbers do not depend on how tracks are chunked. With no motion terms, speed 0 and a track
of R epochs the ranges equal :func:`~anchorplan.ranging.perturb_ranges` with R repeats.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from anchorplan.models._device import OUTLIER_DISTRIBUTIONS, OUTLIER_SIGNS, DeviceModel, MotionTerms
from anchorplan.ranging._ideal import ideal_ranges
from anchorplan.ranging._perturb import BIAS_MODES, accuracy_arguments, accuracy_from_normal, accuracy_term
from anchorplan.ranging._streams import (
    ACCURACY_SERIES_SALT,
    BIAS_SALT,
    NOISE_SALT,
    OUTLIER_SALT,
    OUTLIER_SIZE_SALT,
    WALK_SALT,
    standard_normal,
    unit_uniform,
)


@njit(parallel=True, cache=True)
def _delayed_kernel(positions, times, latency):
    n_tracks, n_epochs, _ = positions.shape
    out = np.empty_like(positions)
    for t in prange(n_tracks):
        for e in range(n_epochs):
            if latency == 0.0 or n_epochs == 1:
                out[t, e] = positions[t, e]
                continue
            target = times[t, e] - latency
            j = e
            while j > 0 and times[t, j] > target:
                j -= 1
            j = min(j, n_epochs - 2)  # segment [j, j+1]; before the first epoch: the first one
            span = times[t, j + 1] - times[t, j]
            frac = 0.0 if span <= 0.0 else (target - times[t, j]) / span
            for c in range(3):
                out[t, e, c] = positions[t, j, c] + frac * (positions[t, j + 1, c] - positions[t, j, c])
    return out


@njit(cache=True)
def _walk_headings(keys, n_points, turn):
    out = np.empty((keys.size, n_points))
    for t in range(keys.size):
        key = keys[t] ^ WALK_SALT
        heading = 2.0 * np.pi * unit_uniform(key, np.uint64(0))
        for e in range(n_points):
            out[t, e] = heading
            heading += turn * standard_normal(key, np.uint64(e + 1))
    return out


@njit(parallel=True, cache=True)
def _motion_kernel(distances, times, speeds, keys, accuracy, offset, scale, edges, sigmas, per_pair, code,
                   samples, sigma_motion, sigma_speed, still, p_out, out_uniform, out_scale, tau,
                   out_sign=0, burst=1.0, out_shape=1.0, incomplete=None, p_incomplete=-1.0):
    n_tracks, n_epochs, n_anchors = distances.shape
    out = np.empty_like(distances)
    n_bins = sigmas.size
    for t in prange(n_tracks):
        bias_key = keys[t] ^ BIAS_SALT
        noise_key = keys[t] ^ NOISE_SALT
        series_key = keys[t] ^ ACCURACY_SERIES_SALT
        outlier_key = keys[t] ^ OUTLIER_SALT
        size_key = keys[t] ^ OUTLIER_SIZE_SALT
        noise = np.zeros(n_anchors)
        bias_state = np.zeros(n_anchors)
        on = np.zeros(n_anchors, dtype=np.bool_)
        stay = 1.0 - 1.0 / burst
        start = p_out / (burst * (1.0 - p_out)) if burst > 1.0 else p_out
        tied = incomplete is not None and p_incomplete >= 0.0
        p_inc = p_incomplete if tied else p_out
        start_inc = p_inc / (burst * (1.0 - p_inc)) if burst > 1.0 else p_inc
        any_outliers = p_out > 0.0 or p_inc > 0.0
        was_lacking = False
        for e in range(n_epochs):
            lacking = tied and incomplete[t, e]
            rho = 0.0
            if tau > 0.0 and e > 0:
                rho = math.exp(-(times[t, e] - times[t, e - 1]) / tau)
            innovation = math.sqrt(1.0 - rho * rho)
            speed = speeds[t, e]
            extra = (sigma_speed * speed) ** 2
            if speed > still:
                extra += sigma_motion * sigma_motion
            for k in range(n_anchors):
                d = distances[t, e, k]
                b = 0
                while b < n_bins - 1 and d >= edges[b + 1]:
                    b += 1
                sigma = sigmas[b]
                if extra > 0.0:
                    sigma = math.sqrt(sigma * sigma + extra)
                counter = np.uint64(e * n_anchors + k)
                centre = d + offset + scale * d
                if per_pair:
                    a_term = accuracy_term(bias_key, np.uint64(k), code, accuracy, samples)
                elif tau > 0.0:
                    z = standard_normal(series_key, counter)
                    bias_state[k] = z if e == 0 else rho * bias_state[k] + innovation * z
                    a_term = accuracy_from_normal(bias_state[k], code, accuracy, samples)
                else:
                    a_term = accuracy_term(bias_key, np.uint64(n_anchors) + counter, code, accuracy, samples)
                z = standard_normal(noise_key, counter)
                noise[k] = z if (e == 0 or tau == 0.0) else rho * noise[k] + innovation * z
                r = centre + a_term + sigma * noise[k]
                if any_outliers:
                    u_on = unit_uniform(outlier_key, counter)
                    if tied:
                        threshold = p_out
                        if lacking:
                            threshold = (stay if on[k] else start_inc) if burst > 1.0 and was_lacking else p_inc
                    else:
                        threshold = p_out
                        if burst > 1.0 and e > 0:
                            threshold = stay if on[k] else start
                    on[k] = u_on < threshold
                    if on[k]:
                        u = unit_uniform(size_key, counter)
                        if out_uniform:
                            excess = out_scale * u
                        elif out_shape == 1.0:
                            excess = -out_scale * math.log(1.0 - u)
                        else:
                            excess = out_scale * (-math.log(1.0 - u)) ** (1.0 / out_shape)
                        if out_sign == 1 or (out_sign == 2 and u_on < 0.5 * threshold):
                            excess = -excess
                        r += excess
                out[t, e, k] = r
            was_lacking = lacking
    return out


def _as_tracks(values: np.ndarray, n_tracks: int, n_epochs: int) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64)
    return np.ascontiguousarray(np.broadcast_to(array, (n_tracks, n_epochs)))


def track_speeds(positions: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Speed [m/s] at each epoch, (T, E), by finite differences along each track (0 for E = 1).

    Parameters
    ----------
    positions : (T, E, 3) array [m]
    times : (E,) or (T, E) array [s], increasing along each track
    """
    positions = np.asarray(positions, dtype=np.float64)
    n_tracks, n_epochs = positions.shape[:2]
    if n_epochs < 2:
        return np.zeros((n_tracks, n_epochs))
    t = _as_tracks(times, n_tracks, n_epochs)
    with np.errstate(invalid="ignore", divide="ignore"):
        velocity = np.gradient(positions, axis=1) / np.gradient(t, axis=1)[..., None]
    return np.nan_to_num(np.linalg.norm(velocity, axis=-1), nan=0.0, posinf=0.0)


def delayed_positions(positions: np.ndarray, times: np.ndarray, latency: float) -> np.ndarray:
    """True positions p(t_e − L) [m], (T, E, 3), linear between a track's epochs.

    Before the first epoch the first segment is extended backwards (a straight track stays
    exact); a track of one epoch stays where it is.
    """
    positions = np.ascontiguousarray(positions, dtype=np.float64)
    n_tracks, n_epochs = positions.shape[:2]
    return _delayed_kernel(positions, _as_tracks(times, n_tracks, n_epochs), float(latency))


def motion_ranges(
    anchor_positions: np.ndarray,
    positions: np.ndarray,
    times: np.ndarray,
    device: DeviceModel,
    keys: np.ndarray,
    bias_mode: str = "per-pair",
    speeds: np.ndarray | None = None,
    delayed: np.ndarray | None = None,
    incomplete: np.ndarray | None = None,
) -> np.ndarray:
    """Simulated ranges of moving tags, one per track, epoch and anchor.

    Parameters
    ----------
    anchor_positions : (K, 3) array [m]
    positions : (T, E, 3) array [m]
        True position of each track at each epoch.
    times : (E,) or (T, E) array [s]
        Epoch times, non-decreasing along each track.
    device : DeviceModel
        Bias, accuracy term, σ per distance bin [m]; ``device.motion`` (None: no motion terms).
    keys : (T,) uint64 array
        Random-stream key of each track (:func:`~anchorplan.ranging.tag_keys`).
    bias_mode : {"per-pair", "per-measurement"}
        ``"per-pair"``: one accuracy draw per (track, anchor), shared by the epochs;
        ``"per-measurement"``: one per epoch, AR(1)-correlated when ``correlation_time`` > 0.
    speeds : (T, E) array [m/s], optional
        Tag speed at each epoch; default :func:`track_speeds`.
    delayed : (T, E, 3) array [m], optional
        True positions at t_e − latency when the caller has a finer trajectory than the
        epochs; default :func:`delayed_positions`.
    incomplete : (T, E) or (E,) bool array, optional
        Epochs that lack another anchor's range (a measured run's): their outlier probability
        is ``motion.outlier_probability_incomplete`` where set; default none.

    Returns
    -------
    ranges : (T, E, K) array [m]
    """
    if bias_mode not in BIAS_MODES:
        from anchorplan._errors import UnknownNameError

        raise UnknownNameError("bias mode", bias_mode, list(BIAS_MODES))
    positions = np.asarray(positions, dtype=np.float64)
    if positions.ndim != 3 or positions.shape[2] != 3:
        raise ValueError(f"positions must have shape (T, E, 3), got {positions.shape}")
    n_tracks, n_epochs = positions.shape[:2]
    keys = np.ascontiguousarray(keys, dtype=np.uint64)
    if keys.shape != (n_tracks,):
        raise ValueError(f"keys must have shape ({n_tracks},), got {keys.shape}")
    terms = device.motion if device.motion is not None else MotionTerms()
    t = _as_tracks(times, n_tracks, n_epochs)
    if delayed is None:
        delayed = delayed_positions(positions, t, terms.latency)
    anchors = np.asarray(anchor_positions, dtype=np.float64)
    distances = ideal_ranges(anchors, np.asarray(delayed, dtype=np.float64).reshape(-1, 3))
    distances = np.ascontiguousarray(distances.reshape(n_tracks, n_epochs, anchors.shape[0]))
    v = track_speeds(positions, t) if speeds is None else _as_tracks(speeds, n_tracks, n_epochs)
    lacking = None
    if incomplete is not None and terms.outlier_probability_incomplete is not None:
        lacking = np.ascontiguousarray(np.broadcast_to(np.asarray(incomplete, dtype=np.bool_), (n_tracks, n_epochs)))
    return _motion_kernel(
        distances, t, v, keys,
        float(device.accuracy), float(device.bias_offset), float(device.bias_scale),
        np.asarray(device.sigma_bin_edges, dtype=np.float64), np.asarray(device.sigma, dtype=np.float64),
        bias_mode == "per-pair", *accuracy_arguments(device),
        float(terms.sigma_in_motion), float(terms.sigma_per_speed), float(terms.stationary_speed),
        float(terms.outlier_probability), OUTLIER_DISTRIBUTIONS.index(terms.outlier_distribution) == 1,
        float(terms.outlier_scale), float(terms.correlation_time),
        OUTLIER_SIGNS.index(terms.outlier_sign), float(terms.outlier_burst_length), float(terms.outlier_shape),
        lacking, -1.0 if terms.outlier_probability_incomplete is None else float(terms.outlier_probability_incomplete),
    )


def tag_tracks(tag_positions: np.ndarray, motion, n_epochs: int, latency: float, keys: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tracks of moving tags in a design: one per tag point, centred on it.

    Epoch e is at t_e = e / f (f = ``motion.update_rate`` [Hz]); the tag moves at ``motion.speed``
    v [m/s] with heading h_e [rad] in the x–y plane between epochs e and e + 1: constant
    (``motion.heading``) for 'straight', h_0 ~ U(0, 2π) and h_(e+1) = h_e + N(0, turn²) for
    'random-walk' (keyed by the tag, so tracks do not depend on chunking). The points
    q_e = Σ_(j<e) (v/f)(cos h_j, sin h_j, 0) are shifted so that their mean is the tag point.

    Parameters
    ----------
    tag_positions : (T, 3) array [m]
    motion : TagMotion
    n_epochs : int
        Epochs E per track (the repeats).
    latency : float
        Range latency L [s]; before the first epoch the first segment is extended.
    keys : (T,) uint64 array
        The tags' random-stream keys.

    Returns
    -------
    positions : (T, E, 3) array [m]
        True position at each epoch.
    delayed : (T, E, 3) array [m]
        True position at t_e − L.
    times : (E,) array [s]
    """
    tags = np.asarray(tag_positions, dtype=np.float64)
    n_tags = tags.shape[0]
    step = motion.speed / motion.update_rate
    if motion.path == "straight":
        headings = np.full((n_tags, n_epochs + 1), np.radians(motion.heading))
    else:
        headings = _walk_headings(np.ascontiguousarray(keys, dtype=np.uint64), n_epochs + 1, np.radians(motion.turn))
    steps = np.stack([np.cos(headings), np.sin(headings), np.zeros_like(headings)], axis=-1) * step
    # one point past the last epoch gives every epoch a segment to be delayed along
    points = np.concatenate([np.zeros((n_tags, 1, 3)), np.cumsum(steps[:, :-1], axis=1)], axis=1)
    times = np.arange(n_epochs + 1) / motion.update_rate
    delayed = delayed_positions(points, times, latency)[:, :n_epochs]
    points = points[:, :n_epochs]
    # a track standing still stays exactly on its tag point (speed 0 = the static numbers)
    shift = tags[:, None, :] - points.mean(axis=1, keepdims=True) if step > 0.0 else tags[:, None, :]
    return points + shift, delayed + shift, times[:n_epochs]


def track_ranges(anchor_positions: np.ndarray, tag_positions: np.ndarray, device: DeviceModel, n_epochs: int,
                 keys: np.ndarray, bias_mode: str, motion) -> np.ndarray:
    """Ranges (T, E, K) [m] of tags moving along :func:`tag_tracks` (a design with ``motion:``)."""
    latency = device.motion.latency if device.motion is not None else 0.0
    positions, delayed, times = tag_tracks(tag_positions, motion, n_epochs, latency, keys)
    speeds = np.full(positions.shape[:2], float(motion.speed))
    return motion_ranges(anchor_positions, positions, times, device, keys, bias_mode, speeds, delayed)
