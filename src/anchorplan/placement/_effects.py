"""Per anchor–tag pair inputs of the screen from the site: NLOS bias, added σ, usable or lost.

The screen does not compute them: whoever knows the environment (walls, obstacles, range
limits) gives them as arrays, one value per (tag point, candidate place). Zero bias, zero σ and
every pair usable is the empty room: the screen then gives exactly the numbers it gives without
effects.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorplan._errors import InputError


@dataclass(frozen=True)
class PairEffects:
    """What the path between each anchor place and each tag point adds to its ranges.

    Attributes
    ----------
    bias : (n_tags, n_anchors) array [m]
        Added range of the pair (NLOS: Σ over the crossed materials), the same for every repeat:
        it adds to the device's affine bias β = bias_offset + bias_scale · d.
    sigma : (n_tags, n_anchors) array [m]
        Added standard deviation of each measurement of the pair, in quadrature with the device's
        σ(d): the pair's measurement variance is σ(d)² + sigma².
    usable : (n_tags, n_anchors) bool array
        False where the pair gives no range (beyond the device's maximum range, or attenuation
        over its link margin): that anchor tells that tag nothing.
    """

    bias: np.ndarray
    sigma: np.ndarray
    usable: np.ndarray

    @classmethod
    def none(cls, n_tags: int, n_anchors: int) -> PairEffects:
        """The effects of an empty room: zero bias, zero added σ, every pair usable."""
        return cls(np.zeros((n_tags, n_anchors)), np.zeros((n_tags, n_anchors)),
                   np.ones((n_tags, n_anchors), dtype=bool))

    def columns(self, keep: np.ndarray) -> PairEffects:
        """The effects of the anchors ``keep`` selects (a bool mask or indices of the anchor axis)."""
        return PairEffects(self.bias[:, keep], self.sigma[:, keep], self.usable[:, keep])


def check_effects(effects, n_tags: int, n_anchors: int, field: str = "pair_effects") -> PairEffects:
    """``effects`` (anything with ``bias``, ``sigma``, ``usable``) as checked, contiguous arrays.

    Raises :class:`InputError` naming ``<field>.<name>`` for a wrong shape, a non-finite bias or
    σ of a usable pair, or a negative σ. Unusable pairs may hold any value (inf, NaN).
    """
    usable = np.asarray(getattr(effects, "usable", None))
    if usable.shape != (n_tags, n_anchors) or usable.dtype != bool:
        raise InputError(f"{field}.usable", None,
                         f"must be an (n_tags, n_anchors) = ({n_tags}, {n_anchors}) bool array, got "
                         f"{usable.dtype} {usable.shape}")
    arrays = {}
    for name in ("bias", "sigma"):
        try:
            values = np.asarray(getattr(effects, name, None), dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{field}.{name}", None, "must be an array of numbers [m]") from None
        if values.shape != (n_tags, n_anchors):
            raise InputError(f"{field}.{name}", None,
                             f"must be an (n_tags, n_anchors) = ({n_tags}, {n_anchors}) array [m], got {values.shape}")
        if not np.isfinite(values[usable]).all():
            raise InputError(f"{field}.{name}", None, "must be finite for every usable pair")
        # Lost pairs carry no information: their values never reach the formulas.
        arrays[name] = np.ascontiguousarray(np.where(usable, values, 0.0))
    if (arrays["sigma"] < 0).any():
        raise InputError(f"{field}.sigma", float(arrays["sigma"].min()), "must be ≥ 0 m")
    return PairEffects(arrays["bias"], arrays["sigma"], np.ascontiguousarray(usable))
