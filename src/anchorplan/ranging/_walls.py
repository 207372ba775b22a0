"""Ranging through walls and obstacles: the added bias and σ of the materials a direct path
crosses, stand-in device models for calibrated NLOS conditions, and lost ranges.

The environment (``anchorplan.environment``) says, per anchor–tag pair, what the straight path
crosses (:class:`~anchorplan.environment.PathEffects`); this module turns that into ranges:

    r = r_device + b_walls + σ_walls · n,     n ~ N(0, 1) per measurement,

where ``r_device`` is the device's perturbed range (:func:`~anchorplan.ranging.perturb_ranges`),
drawn with a stand-in device where a crossed material names one, ``b_walls`` [m] the summed
bias of the crossed materials and ``σ_walls`` [m] their σ summed in quadrature, so the range's
repeatability becomes sqrt(σ_device² + σ_walls²). A pair is lost (NaN in every repeat) when its
ideal range exceeds the device's ``max_range`` or its attenuation the device's ``link_margin``.
Draws are counter-based (:data:`~anchorplan.ranging._streams.WALL_SALT`): the numbers of a tag
point do not depend on the chunk it is simulated in.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
from numba import njit, prange

from anchorplan.ranging._streams import WALL_SALT, standard_normal


@njit(parallel=True, cache=True)
def _walls_kernel(ranges, keys, bias, sigma, lost):
    n_tags, n_repeats, n_anchors = ranges.shape
    for t in prange(n_tags):
        wall_key = keys[t] ^ WALL_SALT
        for k in range(n_anchors):
            if lost[t, k]:
                for rep in range(n_repeats):
                    ranges[t, rep, k] = np.nan
                continue
            b, s = bias[t, k], sigma[t, k]
            if b == 0.0 and s == 0.0:
                continue  # a clear pair keeps the device's numbers exactly
            for rep in range(n_repeats):
                ranges[t, rep, k] += b + s * standard_normal(wall_key, np.uint64(rep * n_anchors + k))
    return ranges


def lost_pairs(ideal: np.ndarray, attenuation: np.ndarray, max_range: float | None,
               link_margin: float | None) -> np.ndarray:
    """Pairs that give no range: ideal range over ``max_range`` [m] or total attenuation of the
    direct path over ``link_margin`` [dB].

    Parameters
    ----------
    ideal : (n_tags, n_anchors) array [m]
    attenuation : (n_tags, n_anchors) array [dB]
    max_range : float or None [m]
    link_margin : float or None [dB]

    Returns
    -------
    (n_tags, n_anchors) bool array
    """
    lost = np.zeros(np.shape(ideal), dtype=bool)
    if max_range is not None:
        lost |= np.asarray(ideal) > max_range
    if link_margin is not None:
        lost |= np.asarray(attenuation) > link_margin
    return lost


def ranges_through_walls(
    ideal: np.ndarray,
    device,
    n_repeats: int,
    keys: np.ndarray,
    bias_mode: str,
    effects,
    perturb: Callable[..., np.ndarray],
    stand_ins: Sequence = (),
) -> np.ndarray:
    """Perturbed ranges of pairs whose direct paths may cross walls and obstacles.

    Parameters
    ----------
    ideal : (n_tags, n_anchors) array [m]
    device : DeviceModel
        The scenario's device; its ``max_range`` [m] and ``link_margin`` [dB] decide the lost pairs.
    n_repeats : int
    keys : (n_tags,) uint64 array
        The tag points' stream keys (:func:`~anchorplan.ranging.tag_keys`).
    bias_mode : str
    effects : PathEffects
        Per pair (n_tags, n_anchors): ``bias`` [m], ``sigma`` [m], ``attenuation`` [dB] and
        ``condition_device`` (index into ``stand_ins``, −1 for none).
    perturb : callable
        ``perturb(ideal, device, n_repeats, keys, bias_mode) -> (n_tags, n_repeats, n_anchors)``.
    stand_ins : sequence of DeviceModel
        Device models standing in for materials with a calibrated condition: a pair whose
        ``condition_device`` is j is drawn with ``stand_ins[j]`` (the same streams as the
        scenario's device, so only the model differs).

    Returns
    -------
    ranges : (n_tags, n_repeats, n_anchors) array [m]
        NaN where the pair is lost.
    """
    ranges = perturb(ideal, device, n_repeats, keys, bias_mode)
    condition = np.asarray(effects.condition_device)
    for j, stand_in in enumerate(stand_ins):
        mask = condition == j
        if mask.any():
            tags = np.flatnonzero(mask.any(axis=1))
            drawn = perturb(ideal[tags], stand_in, n_repeats, keys[tags], bias_mode)
            ranges[tags] = np.where(mask[tags][:, None, :], drawn, ranges[tags])
    lost = lost_pairs(ideal, effects.attenuation, device.max_range, device.link_margin)
    return _walls_kernel(
        np.ascontiguousarray(ranges, dtype=np.float64),
        np.ascontiguousarray(keys, dtype=np.uint64),
        np.ascontiguousarray(effects.bias, dtype=np.float64),
        np.ascontiguousarray(effects.sigma, dtype=np.float64),
        np.ascontiguousarray(lost),
    )
