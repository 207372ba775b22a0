"""The environment seam: what the pipeline asks of a place (inside, bounds, paths), and the box."""

from __future__ import annotations

import numpy as np

from anchorplan.environment._effects import PathEffects
from anchorplan.environment._materials import Material
from anchorplan.models._device import DeviceModel


class Environment:
    """Where tags are localized and anchors mounted, and what lies on each anchor–tag path.

    Subclasses give :attr:`bounds`, :meth:`contains` and, where something can be crossed,
    :attr:`materials` and :meth:`path_materials`.
    """

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) array [m]: minimum and maximum corners (the solver's box when bounded)."""
        raise NotImplementedError

    def contains(self, points: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
        """(n,) bool: whether each point (n, 3) [m] is inside (boundary included, within ``tolerance`` [m])."""
        raise NotImplementedError

    @property
    def materials(self) -> tuple[Material, ...]:
        """The materials paths may cross; the last axis of :meth:`path_lengths`."""
        return ()

    @property
    def stand_in_devices(self) -> tuple[DeviceModel, ...]:
        """Device models standing in for materials; :attr:`PathEffects.condition_device` indexes them."""
        return ()

    def path_materials(self, anchor_positions: np.ndarray, tag_positions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per material: path lengths (T, K, M) [m], crossings (T, K, M) int, first stand-in material (T, K) int (−1: none)."""
        n_tags, n_anchors = len(np.atleast_2d(tag_positions)), len(np.atleast_2d(anchor_positions))
        shape = (n_tags, n_anchors, len(self.materials))
        return np.zeros(shape), np.zeros(shape, np.int32), np.full(shape[:2], -1, np.int32)

    def path_lengths(self, anchor_positions: np.ndarray, tag_positions: np.ndarray) -> np.ndarray:
        """(n_tags, n_anchors, n_materials) [m]: length of each straight anchor–tag path inside each material.

        A wall counts where the path crosses its centre line (height-aware, openings excluded):
        thickness / |cos incidence| for a path through it; an obstacle where the path enters it.
        """
        return self.path_materials(anchor_positions, tag_positions)[0]

    def crossings(self, anchor_positions: np.ndarray, tag_positions: np.ndarray) -> np.ndarray:
        """(n_tags, n_anchors) int: walls and obstacles each path crosses."""
        return self.path_materials(anchor_positions, tag_positions)[1].sum(axis=-1)

    def path_effects(self, anchor_positions: np.ndarray, tag_positions: np.ndarray) -> PathEffects:
        """The bias [m], σ [m], attenuation [dB], crossings and stand-in device of every pair (T, K).

        ``bias = Σ_m (n_m · bias_m + L_m · bias_per_metre_m)``, ``sigma = sqrt(Σ_m n_m · sigma_m²)``,
        ``attenuation = Σ_m (n_m · attenuation_m + L_m · attenuation_per_metre_m)`` with ``n_m``
        crossings and ``L_m`` [m] of path in material ``m``.
        """
        n_tags, n_anchors = len(np.atleast_2d(tag_positions)), len(np.atleast_2d(anchor_positions))
        if not self.materials:
            return PathEffects.none(n_tags, n_anchors)
        lengths, counts, first = self.path_materials(anchor_positions, tag_positions)
        table = np.array([[m.bias, m.bias_per_metre, m.sigma, m.attenuation, m.attenuation_per_metre] for m in self.materials])
        counts_f = counts.astype(float)
        bias = counts_f @ table[:, 0] + lengths @ table[:, 1]
        sigma = np.sqrt(counts_f @ table[:, 2] ** 2)
        attenuation = counts_f @ table[:, 3] + lengths @ table[:, 4]
        device_of = np.full(len(self.materials) + 1, -1, np.int64)
        with_device = [i for i, m in enumerate(self.materials) if m.device is not None]
        device_of[with_device] = np.arange(len(with_device))
        return PathEffects(
            bias=bias, sigma=sigma, attenuation=attenuation,
            crossings=counts.sum(axis=-1, dtype=np.int64), condition_device=device_of[first],
        )


class BoxEnvironment(Environment):
    """An empty axis-aligned box: nothing on any path.

    Parameters
    ----------
    minimum, maximum : (3,) arrays [m]
        Corners with the smallest and largest coordinates.
    """

    def __init__(self, minimum: np.ndarray, maximum: np.ndarray) -> None:
        self.minimum = np.asarray(minimum, float).copy()
        self.maximum = np.asarray(maximum, float).copy()
        self.minimum.flags.writeable = self.maximum.flags.writeable = False

    @property
    def bounds(self) -> np.ndarray:
        return np.stack([self.minimum, self.maximum])

    def contains(self, points: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
        points = np.atleast_2d(np.asarray(points, float))
        return np.all((points >= self.minimum - tolerance) & (points <= self.maximum + tolerance), axis=1)

    def __repr__(self) -> str:
        return f"BoxEnvironment(minimum={self.minimum.tolist()}, maximum={self.maximum.tolist()})"
