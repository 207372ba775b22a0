"""Start points for the iterative solvers, and the anchors' best-fit plane.

The linear start is the classical linear least-squares trilateration. Writing the tag as
``p = ā + q`` with ``ā`` the anchors' centroid and ``c_k = a_k − ā``, each range gives
``‖q‖² − 2 c_kᵀq + ‖c_k‖² = r_k²``; subtracting the mean equation removes ``‖q‖²`` and
leaves the linear system ``−2 C q = r² − ‖c‖² − mean(r² − ‖c‖²)``. Because ``Σ_k c_k = 0``
the pseudo-inverse ``C⁺`` annihilates the mean terms, so the whole batch is one matrix
product ``q = −½ (r² − ‖c‖²) C⁺ᵀ`` with ``C⁺`` computed once from the anchors (evaluated
row by row in a compiled loop, so a start does not depend on the batch it came in).

A NaN range masks its anchor: a problem's linear and centroid starts are computed from its
usable anchors only, exactly as if the masked ones were deleted. The linear start finds the
patterns of usable anchors (``usable_patterns`` of the rows with a NaN), computes ``C⁺`` once per
pattern and solves all rows in one parallel pass (each row reads its pattern's ``C⁺``); the
centroid start is one batched call per pattern (``by_usable_pattern``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike

from anchorplan._errors import UnknownNameError
from anchorplan.positioning._mask import by_usable_pattern, has_nan, usable_patterns
from anchorplan.positioning._validate import as_anchor_positions, as_bounds, as_ranges

START_METHODS: tuple[str, ...] = ("linear", "centroid", "origin", "nearest-anchor")
COPLANAR_TOLERANCE = 1e-9
"""Default ``flatness`` at or below which anchors count as coplanar (collinear likewise)."""


class AnchorPlane(NamedTuple):
    """Principal axes of the centred anchor matrix.

    Attributes
    ----------
    centroid : (3,) array [m]
        Mean anchor position ``ā``.
    axes : (3, 3) array
        Rows are unit directions, by decreasing spread; ``axes[2]`` is the best-fit plane normal.
    spreads : (3,) array [m]
        Singular values of ``A − ā`` (decreasing).
    """

    centroid: np.ndarray
    axes: np.ndarray
    spreads: np.ndarray


def anchor_plane(anchor_positions: ArrayLike) -> AnchorPlane:
    """Best-fit plane of the anchors (SVD of the centred anchor matrix).

    Parameters
    ----------
    anchor_positions : (n_anchors, 3) array [m]

    Returns
    -------
    AnchorPlane
        Centroid [m], principal directions (normal last) and singular values [m].
    """
    anchors = as_anchor_positions(anchor_positions)
    centroid = anchors.mean(axis=0)
    _, spreads, axes = np.linalg.svd(anchors - centroid, full_matrices=False)
    return AnchorPlane(centroid, axes, spreads)


def anchor_flatness(anchor_positions: ArrayLike) -> float:
    """Smallest over largest singular value of the centred anchor matrix.

    0 for coplanar (or collinear) anchors, up to 1 for anchors spread evenly in 3-D. A small
    value means the position along the plane normal is weakly observable and the mirror image
    across the plane is a competing local minimum.

    Parameters
    ----------
    anchor_positions : (n_anchors, 3) array [m]

    Returns
    -------
    float
        ``s_min / s_max`` (dimensionless); 0 when all anchors coincide.
    """
    spreads = anchor_plane(anchor_positions).spreads
    return float(spreads[2] / spreads[0]) if spreads[0] > 0 else 0.0


def anchors_are_coplanar(anchor_positions: ArrayLike, tolerance: float = COPLANAR_TOLERANCE) -> bool:
    """Whether the anchors lie in one plane (collinear included), up to ``tolerance``.

    Parameters
    ----------
    anchor_positions : (n_anchors, 3) array [m]
    tolerance : float
        Largest ``anchor_flatness`` still counted as coplanar (dimensionless).

    Returns
    -------
    bool
    """
    return anchor_flatness(anchor_positions) <= tolerance


def _side_sign(direction: np.ndarray, centroid: np.ndarray, bounds: np.ndarray | None) -> float:
    """+1 or −1: which side of the anchors along ``direction`` the tag is assumed to be on."""
    target = bounds.mean(axis=0) if bounds is not None else np.zeros(3)
    offset = float(direction @ (target - centroid))
    scale = 1e-12 * (1.0 + float(np.abs(target).max()) + float(np.abs(centroid).max()))
    if abs(offset) > scale:
        return 1.0 if offset > 0 else -1.0
    # Target in the plane: take the side the direction's dominant component points to (+z for
    # floor anchors, into the room for a wall at x = 0).
    return 1.0 if direction[np.argmax(np.abs(direction))] > 0 else -1.0


class _LinearRule(NamedTuple):
    """What the linear start needs of one anchor set (see ``_linear_rule``)."""

    mode: int
    pseudo_inverse: np.ndarray
    squared_centred: np.ndarray
    mean_squared_centred: float
    centroid: np.ndarray
    direction: np.ndarray


_NO_ANCHORS, _CENTROID, _SOLVE, _SOLVE_AND_FILL = 0, 1, 2, 3
"""Linear-start modes of an anchor set: NaN (no usable anchor), the centroid (rank 0), the
trilateration with all directions resolved, or resolved in fewer and the rest filled."""


def _linear_rule(anchors: np.ndarray, bounds: np.ndarray | None, rank_tolerance: float) -> _LinearRule:
    """``C⁺``, ``‖c_k‖²`` [m²], their mean, ``ā`` [m] and the fill direction of anchors (K', 3) [m]."""
    n_anchors = anchors.shape[0]
    if n_anchors == 0:
        return _LinearRule(_NO_ANCHORS, np.zeros((3, 0)), np.zeros(0), 0.0, np.full(3, np.nan), np.zeros(3))
    if n_anchors < 3:
        # one or two usable anchors fix no point (a row the solvers then report unlocalizable);
        # their centroid is the start, as for anchors that all coincide
        return _LinearRule(_CENTROID, np.zeros((3, n_anchors)), np.zeros(n_anchors), 0.0, anchors.mean(axis=0),
                           np.zeros(3))
    plane = anchor_plane(anchors)
    centred = anchors - plane.centroid
    rank = int(np.sum(plane.spreads > rank_tolerance * plane.spreads[0])) if plane.spreads[0] > 0 else 0
    if rank == 0:
        return _LinearRule(_CENTROID, np.zeros((3, n_anchors)), np.zeros(n_anchors), 0.0, plane.centroid, np.zeros(3))
    kept_axes = plane.axes[:rank]
    # C⁺ = V S⁻² Vᵀ Cᵀ restricted to the resolved directions; it depends only on the anchors.
    pseudo_inverse = kept_axes.T @ ((kept_axes @ centred.T) / plane.spreads[:rank, None] ** 2)
    direction = np.zeros(3)
    if rank == 2:
        direction = plane.axes[2]
    elif rank == 1:
        target = bounds.mean(axis=0) if bounds is not None else np.zeros(3)
        across = (target - plane.centroid) - ((target - plane.centroid) @ plane.axes[0]) * plane.axes[0]
        norm = np.linalg.norm(across)
        direction = across / norm if norm > 1e-12 * (1.0 + np.abs(target).max()) else plane.axes[1]
    if rank < 3:
        direction = _side_sign(direction, plane.centroid, bounds) * direction
    squared_centred = np.einsum("ij,ij->i", centred, centred)
    # Summed in index order, as a sequential loop would: the start must not depend on how the
    # anchor set's mean is computed (numpy's pairwise sum differs in the last bits from K = 8).
    total = 0.0
    for value in squared_centred.tolist():
        total += value
    return _LinearRule(_SOLVE if rank == 3 else _SOLVE_AND_FILL, pseudo_inverse, squared_centred,
                       total / n_anchors, plane.centroid, direction)


@njit(parallel=True, cache=True)
def _linear_start_kernel(ranges, rule_of_row, mode, pseudo_inverse, squared_centred, mean_squared_centred,
                         centroid, direction, out):
    """Row by row (a start never depends on its batch): q = −½ C⁺ (r² − ‖c‖²) over its usable anchors.

    Row i follows rule ``rule_of_row[i]`` (one per usable-anchor pattern; ``pseudo_inverse``
    ``(P, 3, K)`` and ``squared_centred`` ``(P, K)`` with the pattern's anchors in their columns),
    so every row of the batch, whatever its mask, is one parallel pass; a NaN range is skipped,
    which is the same arithmetic, in the same order, as the solve with its anchor deleted.
    """
    n_anchors = ranges.shape[1]
    for i in prange(ranges.shape[0]):
        p = rule_of_row[i]
        if mode[p] == _NO_ANCHORS or mode[p] == _CENTROID:
            out[i, 0] = centroid[p, 0]
            out[i, 1] = centroid[p, 1]
            out[i, 2] = centroid[p, 2]
            continue
        q0 = 0.0
        q1 = 0.0
        q2 = 0.0
        mean_squared_range = 0.0
        usable = 0
        for k in range(n_anchors):
            if ranges[i, k] != ranges[i, k]:
                continue
            usable += 1
            squared = ranges[i, k] * ranges[i, k]
            mean_squared_range += squared
            b = -0.5 * (squared - squared_centred[p, k])
            q0 += pseudo_inverse[p, 0, k] * b
            q1 += pseudo_inverse[p, 1, k] * b
            q2 += pseudo_inverse[p, 2, k] * b
        if mode[p] == _SOLVE_AND_FILL:
            # Averaging the range equations gives ‖q‖² = mean(r²) − mean(‖c‖²); the unresolved
            # component takes whatever length that leaves.
            missing = mean_squared_range / usable - mean_squared_centred[p] - (q0 * q0 + q1 * q1 + q2 * q2)
            height = np.sqrt(max(missing, 0.0))
            q0 += height * direction[p, 0]
            q1 += height * direction[p, 1]
            q2 += height * direction[p, 2]
        out[i, 0] = centroid[p, 0] + q0
        out[i, 1] = centroid[p, 1] + q1
        out[i, 2] = centroid[p, 2] + q2


def _linear_start(
    anchors: np.ndarray, ranges: np.ndarray, bounds: np.ndarray | None, rank_tolerance: float
) -> np.ndarray:
    """Linear starts of all rows in one parallel pass: one rule per usable-anchor pattern (``usable_patterns``
    of the rows with a NaN, usually few), applied to each row by the kernel."""
    n_rows, n_anchors = ranges.shape
    if has_nan(ranges):
        partial = np.flatnonzero(np.isnan(ranges).any(axis=1))
        patterns, which = usable_patterns(~np.isnan(ranges[partial]))
        rule_of_row = np.zeros(n_rows, dtype=np.int64)
        rule_of_row[partial] = which + 1
        usable_sets = [np.ones(n_anchors, dtype=bool), *patterns]
    else:
        rule_of_row = np.zeros(n_rows, dtype=np.int64)
        usable_sets = [np.ones(n_anchors, dtype=bool)]
    n_rules = len(usable_sets)
    mode = np.empty(n_rules, dtype=np.int64)
    pseudo_inverse = np.zeros((n_rules, 3, n_anchors))
    squared_centred = np.zeros((n_rules, n_anchors))
    mean_squared_centred = np.zeros(n_rules)
    centroid = np.empty((n_rules, 3))
    direction = np.zeros((n_rules, 3))
    for p, usable in enumerate(usable_sets):
        rule = _linear_rule(anchors[usable], bounds, rank_tolerance)
        mode[p] = rule.mode
        pseudo_inverse[p][:, usable] = rule.pseudo_inverse
        squared_centred[p, usable] = rule.squared_centred
        mean_squared_centred[p] = rule.mean_squared_centred
        centroid[p] = rule.centroid
        direction[p] = rule.direction
    out = np.empty((n_rows, 3))
    _linear_start_kernel(np.ascontiguousarray(ranges), rule_of_row, mode, pseudo_inverse, squared_centred,
                         mean_squared_centred, centroid, direction, out)
    return out


def initial_positions(
    anchor_positions: ArrayLike,
    ranges: ArrayLike,
    method: str = "linear",
    bounds: ArrayLike | None = None,
    *,
    rank_tolerance: float = COPLANAR_TOLERANCE,
) -> np.ndarray:
    """Start points for the iterative solvers.

    Parameters
    ----------
    anchor_positions : (n_anchors, 3) array [m]
        Anchor coordinates.
    ranges : (..., n_anchors) array [m]
        Measured ranges, any leading batch shape.
    method : {"linear", "centroid", "origin", "nearest-anchor"}
        ``"linear"`` (default for every solver): linear least-squares trilateration, one
        matrix product for the whole batch (per pattern of usable anchors where ranges are NaN). When the anchors are coplanar (``flatness ≤
        rank_tolerance``) it is solved in the plane and the normal component is set to
        ``sqrt(max(mean(r²) − mean‖c‖² − ‖q_plane‖², 0))``, on the side of the plane that holds
        the centre of ``bounds``, or without bounds the side holding the coordinate origin (if the
        origin is in the plane: the side the normal's largest component points to, e.g. above
        floor anchors). Collinear anchors are handled the same way across the line.
        ``"centroid"``: the centroid of the problem's usable anchors (all anchors without NaN
        ranges), a common start for MATLAB's ``fminsearch``.
        ``"origin"``: the coordinate origin (``x0 = zeros(3, 1)``), whose zero coordinates
        give Nelder–Mead its small ``zero_step`` simplex. ``"nearest-anchor"``: the anchor
        with the shortest measured range (the first such anchor on a tie; the first anchor
        where a range is NaN).
    bounds : (2, 3) array [m], optional
        Domain box (min corner, max corner); picks the side for coplanar anchors, and the
        start is clipped into it.
    rank_tolerance : float
        Singular values below ``rank_tolerance · s_max`` of the centred anchor matrix are
        treated as zero (dimensionless).

    Returns
    -------
    (..., 3) float64 array [m]
        One start per problem (NaN for ``"linear"`` and ``"centroid"`` where every range is NaN).
    """
    anchors = as_anchor_positions(anchor_positions)
    values = as_ranges(ranges, anchors.shape[0])
    box = as_bounds(bounds)
    flat = values.reshape(-1, anchors.shape[0])
    if method == "linear":
        start = _linear_start(anchors, flat, box, rank_tolerance)
    elif method == "centroid":
        start = by_usable_pattern(anchors, flat, lambda a, r: np.broadcast_to(a.mean(axis=0), r.shape[:1] + (3,)).copy())
    elif method == "origin":
        start = np.zeros(flat.shape[:1] + (3,))
    elif method == "nearest-anchor":
        # NaN ranges count as infinitely far, so a row of NaN falls back to the first anchor.
        start = anchors[np.argmin(np.where(np.isnan(flat), np.inf, flat), axis=1)].copy()
    else:
        raise UnknownNameError("initial", method, list(START_METHODS))
    if box is not None:
        np.clip(start, box[0], box[1], out=start)
    return np.ascontiguousarray(start).reshape(values.shape[:-1] + (3,))
