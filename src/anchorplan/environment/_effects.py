"""What the walls and obstacles on each anchor–tag path do to its range, as arrays (T, K)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathEffects:
    """Per anchor–tag pair effects of the materials the straight path crosses.

    Attributes
    ----------
    bias : (n_tags, n_anchors) array [m]
        ``Σ_crossed (bias + bias_per_metre · L)`` over every crossed wall and obstacle.
    sigma : (n_tags, n_anchors) array [m]
        ``sqrt(Σ_crossed sigma²)``: added to the device's σ in quadrature.
    attenuation : (n_tags, n_anchors) array [dB]
        ``Σ_crossed (attenuation + attenuation_per_metre · L)``.
    crossings : (n_tags, n_anchors) int array [-]
        Walls and obstacles crossed.
    condition_device : (n_tags, n_anchors) int array [-]
        Index into the environment's ``stand_in_devices`` of the device model the pair's ranges
        are drawn from instead of the scenario's; −1 where none. A pair crossing several stand-in
        materials takes the first crossed from the anchor.
    """

    bias: np.ndarray
    sigma: np.ndarray
    attenuation: np.ndarray
    crossings: np.ndarray
    condition_device: np.ndarray

    @classmethod
    def none(cls, n_tags: int, n_anchors: int) -> "PathEffects":
        """No effect on any of the ``n_tags × n_anchors`` pairs (every path clear)."""
        shape = (n_tags, n_anchors)
        return cls(
            bias=np.zeros(shape), sigma=np.zeros(shape), attenuation=np.zeros(shape),
            crossings=np.zeros(shape, dtype=np.int64), condition_device=np.full(shape, -1, dtype=np.int64),
        )

    @property
    def shape(self) -> tuple[int, int]:
        """(n_tags, n_anchors)."""
        return self.crossings.shape  # type: ignore[return-value]

    @property
    def is_clear(self) -> bool:
        """True when no path crosses anything: ranging then takes its plain (box) code path."""
        return not self.crossings.any()

    @property
    def line_of_sight(self) -> np.ndarray:
        """(n_tags, n_anchors) bool: the path crosses nothing."""
        return self.crossings == 0
