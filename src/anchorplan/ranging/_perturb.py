"""Perturbation of ideal ranges (paper Fig. 3, Fig. 2 step 5), vectorised and compiled."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit, prange

from anchorplan.models._device import ACCURACY_DISTRIBUTIONS, DeviceModel
from anchorplan.ranging._streams import BIAS_SALT, NOISE_SALT, standard_normal, unit_uniform

BiasMode = Literal["per-pair", "per-measurement"]
BIAS_MODES: tuple[str, ...] = ("per-pair", "per-measurement")
_SQRT3 = math.sqrt(3.0)


@njit(cache=True, inline="always")
def _accuracy_quantile(u, code, accuracy, samples):
    """Accuracy term [m] at uniform quantile u ∈ [0, 1): uniform ± A or empirical resampling."""
    if code == 0:
        return accuracy * (2.0 * u - 1.0)
    return samples[min(int(u * samples.size), samples.size - 1)]


@njit(cache=True, inline="always")
def accuracy_term(key, counter, code, accuracy, samples):
    """Draw ``counter`` of the accuracy term [m] (code: index in ``ACCURACY_DISTRIBUTIONS``).

    uniform: A(2u − 1); normal: (A/√3)·z, the uniform's variance A²/3; empirical: a sample
    picked uniformly from ``samples``.
    """
    if code == 1:
        return accuracy / _SQRT3 * standard_normal(key, counter)
    return _accuracy_quantile(unit_uniform(key, counter), code, accuracy, samples)


@njit(cache=True, inline="always")
def accuracy_from_normal(w, code, accuracy, samples):
    """Accuracy term [m] from a standard-normal w through u = Φ(w): the same marginal as
    :func:`accuracy_term`, for a serially correlated (AR(1)) w."""
    if code == 1:
        return accuracy / _SQRT3 * w
    u = 0.5 * (1.0 + math.erf(w / math.sqrt(2.0)))
    return _accuracy_quantile(min(u, 1.0 - 1e-16), code, accuracy, samples)


def accuracy_arguments(device: DeviceModel) -> tuple[int, np.ndarray]:
    """(distribution code, samples [m]) of the device's accuracy term, for the kernels."""
    samples = device.accuracy_samples if device.accuracy_samples else (0.0,)
    return ACCURACY_DISTRIBUTIONS.index(device.accuracy_distribution), np.asarray(samples, dtype=np.float64)


@njit(parallel=True, cache=True)
def _perturb_kernel(ideal, keys, n_repeats, accuracy, offset, scale, edges, sigmas, per_pair, code, samples):
    n_tags, n_anchors = ideal.shape
    out = np.empty((n_tags, n_repeats, n_anchors))
    n_bins = sigmas.size
    for t in prange(n_tags):
        bias_key = keys[t] ^ BIAS_SALT
        noise_key = keys[t] ^ NOISE_SALT
        for k in range(n_anchors):
            r = ideal[t, k]
            b = 0
            while b < n_bins - 1 and r >= edges[b + 1]:
                b += 1
            sigma = sigmas[b]
            centre = r + offset + scale * r
            pair_bias = centre + accuracy_term(bias_key, np.uint64(k), code, accuracy, samples)
            for rep in range(n_repeats):
                counter = np.uint64(rep * n_anchors + k)
                if per_pair:
                    r_bias = pair_bias
                else:
                    r_bias = centre + accuracy_term(bias_key, np.uint64(n_anchors) + counter, code, accuracy, samples)
                out[t, rep, k] = r_bias + sigma * standard_normal(noise_key, counter)
    return out


def perturb_ranges(
    ideal: np.ndarray,
    device: DeviceModel,
    n_repeats: int,
    keys: np.ndarray,
    bias_mode: BiasMode = "per-pair",
) -> np.ndarray:
    """Perturbed ranges for every tag point, repeat and anchor.

    r_bias ~ U(biased(r_ideal) - A, biased(r_ideal) + A), then r_pert ~ N(r_bias, σ(r_ideal)²).
    With ``device.accuracy_distribution`` 'normal' the accuracy term is N(0, A²/3) instead, with
    'empirical' a resampled ``device.accuracy_samples`` value [m].

    Parameters
    ----------
    ideal : (n_tags, n_anchors) array [m]
        Ideal ranges.
    device : DeviceModel
        Accuracy A [m], σ per distance bin [m], affine bias.
    n_repeats : int
        Repeated measurements per anchor–tag ranging.
    keys : (n_tags,) uint64 array
        Random-stream key of each tag point's work item (:func:`tag_keys`).
    bias_mode : {"per-pair", "per-measurement"}
        ``"per-pair"``: r_bias drawn once per anchor–tag pair and shared by its repeats (a
        systematic error of that geometry); ``"per-measurement"``: drawn afresh per repeat.

    Returns
    -------
    ranges : (n_tags, n_repeats, n_anchors) array [m]
    """
    if bias_mode not in BIAS_MODES:
        from anchorplan._errors import UnknownNameError

        raise UnknownNameError("bias mode", bias_mode, list(BIAS_MODES))
    ideal = np.ascontiguousarray(ideal, dtype=np.float64)
    keys = np.ascontiguousarray(keys, dtype=np.uint64)
    if keys.shape != ideal.shape[:1]:
        raise ValueError(f"keys must have shape ({ideal.shape[0]},), got {keys.shape}")
    return _perturb_kernel(
        ideal,
        keys,
        int(n_repeats),
        float(device.accuracy),
        float(device.bias_offset),
        float(device.bias_scale),
        np.asarray(device.sigma_bin_edges, dtype=np.float64),
        np.asarray(device.sigma, dtype=np.float64),
        bias_mode == "per-pair",
        *accuracy_arguments(device),
    )
