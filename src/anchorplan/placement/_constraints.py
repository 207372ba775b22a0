"""Options and constraints of the placement search: checked once, then asked per step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from anchorplan._errors import InputError


@dataclass(frozen=True)
class Constraints:
    """What a chosen set must satisfy.

    Attributes
    ----------
    n_anchors : int
    fixed : tuple of int
        Candidate indices every set keeps (first in every set).
    min_spacing : float [m]
    max_per_face : int or None
    distance : (n_candidates, n_candidates) array [m]
        Pairwise candidate distances.
    face_index : (n_candidates,) int array
        Index of each candidate's face label.
    """

    n_anchors: int
    fixed: tuple[int, ...]
    min_spacing: float
    max_per_face: int | None
    distance: np.ndarray
    face_index: np.ndarray

    def allowed(self, chosen: list[int]) -> np.ndarray:
        """(n_candidates,) bool: candidates that may join ``chosen`` (not in it, spaced, face room)."""
        mask = np.ones(len(self.face_index), dtype=bool)
        if chosen:
            mask[chosen] = False
            if self.min_spacing > 0:
                mask &= (self.distance[chosen] >= self.min_spacing).all(axis=0)
            if self.max_per_face is not None:
                counts = np.bincount(self.face_index[chosen], minlength=self.face_index.max() + 1)
                mask &= counts[self.face_index] < self.max_per_face
        return mask

    def feasible_rows(self, sets: np.ndarray) -> np.ndarray:
        """(n_sets,) bool: index sets (free anchors, already allowed beside the fixed ones)
        whose members keep the spacing and the per-face limit among themselves."""
        ok = np.ones(len(sets), dtype=bool)
        k = sets.shape[1]
        if self.min_spacing > 0:
            for i in range(k):
                for j in range(i + 1, k):
                    ok &= self.distance[sets[:, i], sets[:, j]] >= self.min_spacing
        if self.max_per_face is not None and k:
            faces = self.face_index[sets]
            fixed_faces = self.face_index[list(self.fixed)]
            for f in np.unique(faces):
                ok &= (faces == f).sum(axis=1) + (fixed_faces == f).sum() <= self.max_per_face
        return ok

    def refuse_infeasible(self) -> None:
        """Raise the :class:`InputError` that names the constraint leaving no feasible set."""
        if self.max_per_face is not None:
            capacity = np.minimum(np.bincount(self.face_index), self.max_per_face).sum()
            if capacity < self.n_anchors:
                raise InputError("options.max_per_face", self.max_per_face,
                                 f"allows only {capacity} anchors on the candidate faces, {self.n_anchors} needed")
        raise InputError("options.min_spacing", self.min_spacing,
                         f"leaves fewer than {self.n_anchors} candidate places that keep the spacing")


def check_options(candidates: np.ndarray, labels: np.ndarray, n_anchors: int, objective: str,
                  objectives: tuple[str, ...], thresholds: tuple[float, ...], finalists: int, restarts: int,
                  enumeration_limit: int, min_spacing: float, fixed, max_per_face: int | None) -> Constraints:
    """Check the search options (raises :class:`InputError` naming ``options.<field>``)."""
    if candidates.ndim != 2 or candidates.shape[1] != 3 or not np.isfinite(candidates).all():
        raise InputError("candidates", None, f"must be a finite (n_candidates, 3) array [m], got shape {candidates.shape}")
    if labels.shape != (len(candidates),):
        raise InputError("candidate_labels", None, f"must hold one face label per candidate ({len(candidates)})")
    if objective not in objectives:
        raise InputError("options.objective", objective, f"unknown objective; valid names are: {', '.join(objectives)}")
    if objective == "coverage" and not thresholds:
        raise InputError("options.threshold", None, "the coverage objective needs an error threshold [m]")
    if any(not (t > 0 and np.isfinite(t)) for t in thresholds):
        raise InputError("options.threshold", list(thresholds), "must be positive distances [m]")
    for name, value, low in (("finalists", finalists, 1), ("restarts", restarts, 0),
                             ("enumeration_limit", enumeration_limit, 0), ("n_anchors", n_anchors, 1)):
        if int(value) != value or value < low:
            raise InputError(f"options.{name}" if name != "n_anchors" else name, value, f"must be a whole number ≥ {low}")
    if not (min_spacing >= 0 and np.isfinite(min_spacing)):
        raise InputError("options.min_spacing", min_spacing, "must be a distance ≥ 0 m")
    if max_per_face is not None and (int(max_per_face) != max_per_face or max_per_face < 1):
        raise InputError("options.max_per_face", max_per_face, "must be a whole number ≥ 1")
    fixed_list = [int(i) for i in fixed]
    if any(i != f for i, f in zip(fixed_list, fixed)) or any(i < 0 or i >= len(candidates) for i in fixed_list):
        raise InputError("options.fixed", list(fixed), f"indices must be whole numbers in 0..{len(candidates) - 1}")
    if len(set(fixed_list)) != len(fixed_list):
        raise InputError("options.fixed", fixed_list, "holds an anchor twice")
    if len(fixed_list) > n_anchors:
        raise InputError("options.fixed", fixed_list, f"{len(fixed_list)} fixed anchors exceed the {n_anchors} to place")
    if len(candidates) < n_anchors:
        raise InputError("anchor_places", None, f"{len(candidates)} candidate places for {n_anchors} anchors")
    diff = candidates[:, None, :] - candidates[None, :, :]
    distance = np.sqrt(np.einsum("ijd,ijd->ij", diff, diff))
    _, face_index = np.unique(labels.astype(str), return_inverse=True)
    constraints = Constraints(int(n_anchors), tuple(fixed_list), float(min_spacing),
                              None if max_per_face is None else int(max_per_face), distance, face_index.reshape(-1))
    for i, k in enumerate(fixed_list):
        if not constraints.allowed(fixed_list[:i])[k]:
            field = "options.min_spacing" if min_spacing > 0 and i and (distance[k, fixed_list[:i]] < min_spacing).any() \
                else "options.max_per_face"
            raise InputError(field, min_spacing if field.endswith("spacing") else max_per_face,
                             f"the fixed anchors {fixed_list} break it themselves")
    return constraints
