"""``locate``: tag positions from ranges, for any leading batch shape."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike

from anchorplan.positioning._registry import DEFAULT_SOLVER, resolve_solver
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._start import initial_positions
from anchorplan.positioning._validate import as_anchor_positions, as_bounds, as_ranges


def _start_points(
    anchors: np.ndarray, flat_ranges: np.ndarray, batch_shape: tuple[int, ...], initial: Any, bounds: np.ndarray | None
) -> np.ndarray:
    if initial is None or isinstance(initial, str):
        return initial_positions(anchors, flat_ranges, initial or "linear", bounds)
    start = np.asarray(initial, dtype=np.float64)
    if start.ndim < 1 or start.shape[-1] != 3:
        raise ValueError(f"initial must be 'linear', 'centroid' or an array (..., 3), got shape {start.shape}")
    try:
        start = np.broadcast_to(start, batch_shape + (3,))
    except ValueError:
        raise ValueError(
            f"initial of shape {start.shape} does not match the ranges' batch shape {batch_shape}"
        ) from None
    if not np.all(np.isfinite(start)):
        raise ValueError("initial must be finite")
    return np.ascontiguousarray(start.reshape(-1, 3))


@overload
def locate(
    anchor_positions: ArrayLike,
    ranges: ArrayLike,
    solver: str | Callable[..., Any] = ...,
    initial: str | ArrayLike | None = ...,
    *,
    bounds: ArrayLike | None = ...,
    mask: ArrayLike | None = ...,
    full_output: Literal[False] = ...,
    **options: Any,
) -> np.ndarray: ...


@overload
def locate(
    anchor_positions: ArrayLike,
    ranges: ArrayLike,
    solver: str | Callable[..., Any] = ...,
    initial: str | ArrayLike | None = ...,
    *,
    bounds: ArrayLike | None = ...,
    mask: ArrayLike | None = ...,
    full_output: Literal[True],
    **options: Any,
) -> LocateResult: ...


def locate(
    anchor_positions: ArrayLike,
    ranges: ArrayLike,
    solver: str | Callable[..., Any] = DEFAULT_SOLVER,
    initial: str | ArrayLike | None = None,
    *,
    bounds: ArrayLike | None = None,
    mask: ArrayLike | None = None,
    full_output: bool = False,
    **options: Any,
) -> np.ndarray | LocateResult:
    """Estimate tag positions from anchor–tag ranges (paper Fig. 2, step 6).

    Parameters
    ----------
    anchor_positions : (n_anchors, 3) array [m]
        Anchor coordinates, ``n_anchors ≥ 3``.
    ranges : (..., n_anchors) array [m]
        Measured ranges with any leading batch shape, e.g. ``(n_tags, n_repeats, n_anchors)``.
        NaN marks a missing range: that anchor is masked out of that problem (its residual is
        skipped inside the compiled kernels, and the start is computed without it), so the
        answer is the one with that anchor deleted. A problem left with fewer usable ranges than
        the solve needs (4 in 3-D; 3 when ``bounds`` pin a coordinate, a planar solve) is
        unlocalizable: position NaN, ``converged`` False, cost NaN (counted in
        ``LocateResult.n_unlocalizable``).
    solver : str or callable
        ``"levenberg-marquardt"`` (default), ``"gauss-newton"``, ``"nelder-mead"``, a plug-in
        ``"package.module:function"`` or a callable (see ``resolve_solver``).
    initial : {None, "linear", "centroid"} or (..., 3) array [m]
        Start points. ``None`` means ``"linear"`` (linear least-squares trilateration) for every
        solver; ``"centroid"`` starts at the anchors' centroid like the paper's ``fminsearch``; an
        array must broadcast to the batch shape.
    bounds : (2, 3) array [m], optional
        Domain box (min corner, max corner). When given the search stays inside it (Nelder–Mead
        clips trial points like scipy, the least-squares solvers shorten or project steps) and
        coplanar anchors put the linear start on the box's side of their plane.
    mask : (..., n_anchors) bool array, optional
        True where an anchor's range is usable; broadcast against ``ranges``. ``False`` is the
        same as a NaN range there.
    full_output : bool
        Return a ``LocateResult`` with diagnostics instead of just the positions.
    **options
        Passed to the solver, e.g. ``max_iterations``, ``multistart=True`` (least-squares
        solvers and Nelder–Mead), ``xatol`` / ``fatol`` / ``maxiter`` / ``maxfev`` (Nelder–Mead).

    Returns
    -------
    (..., 3) float64 array [m], or LocateResult
        Positions with the ranges' batch shape; or the full result reshaped to it.

    Raises
    ------
    ValueError
        Bad shapes or non-finite anchors, initial or bounds (the message names the argument).
    UnknownNameError
        Unknown solver or start method.
    """
    anchors = as_anchor_positions(anchor_positions)
    values = as_ranges(ranges, anchors.shape[0])
    if mask is not None:
        usable = np.asarray(mask)
        if usable.dtype != np.bool_:
            raise ValueError(f"mask must be a boolean array, got dtype {usable.dtype}")
        try:
            values = np.where(usable, values, np.nan)
        except ValueError:
            raise ValueError(f"mask of shape {usable.shape} does not broadcast against ranges {values.shape}") from None
        if values.shape[-1] != anchors.shape[0]:
            raise ValueError(f"mask of shape {usable.shape} does not broadcast against ranges {np.shape(ranges)}")
    batch_shape = values.shape[:-1]
    box = as_bounds(bounds)
    solve = resolve_solver(solver)
    flat_ranges = np.ascontiguousarray(values.reshape(-1, anchors.shape[0]))
    start = _start_points(anchors, flat_ranges, batch_shape, initial, box)
    result = solve(anchors, flat_ranges, start, box, **options)
    if full_output:
        return result.reshape(batch_shape)
    return result.positions.reshape(batch_shape + (3,))
