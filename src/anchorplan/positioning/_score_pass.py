"""The scoring pass of ``levenberg-marquardt-reject``: studentized residuals, and least squares begun.

``score_and_step`` scores every problem's anchors at its (robust) answer by their externally
studentized residuals (the formulas in ``_reject``) and, in the same pass, takes the
least-squares solve from that answer through the LM lane kernel's start evaluation and first
iteration (its phases and lane load, ``_lm_lanes``): one evaluation serves both, and nearly every
such solve stops there. Problems in SIMD lanes, ``BLOCK`` at a time, as the lane kernel.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from anchorplan.positioning._lm_evaluate import CACHE_E, CACHE_UX, CACHE_UY, CACHE_UZ, _lm_evaluate_phase
from anchorplan.positioning._lm_lane_io import _kernel_constants, _load_lane, _store_lane
from anchorplan.positioning._lm_lanes import _lm_step_phase, _lm_update_phase
from anchorplan.positioning._lm_layout import (
    _LEXTENT,
    _LFRESH,
    _LRADIUS,
    _LSIZE,
    _LSTATUS,
    _LUSABLE,
    _LX,
    _LY,
    _LZ,
)
from anchorplan.positioning._lsq_common import BLOCK, CHUNK, FASTMATH, GTOL, MAX_ITERATIONS, RUNNING, XTOL
from anchorplan.positioning._mask import MIN_USABLE_3D, required_anchors, usable_count, write_unlocalizable
from anchorplan.positioning._result import LocateResult
from anchorplan.positioning._robust import F_SCALE

MIN_TO_REJECT = MIN_USABLE_3D + 1
"""Usable anchors a problem needs for one to be dropped (the solve keeps ≥ 4; ``s_(k)`` needs n > 4)."""
LEVERAGE_CEILING = 1.0 - 1e-9
"""Anchors with leverage at or above this are not scored (their residual is forced to ~0)."""


# Per-lane fields of the scores (× BLOCK): sums over the anchors, the cofactors and determinant
# of A = Σ u_k u_kᵀ, and the running maximum of t² with its anchor.
_STOTAL, _SA00, _SA01, _SA02, _SA11, _SA12, _SA22 = (f * BLOCK for f in range(7))
_SC00, _SC01, _SC02, _SC11, _SC12, _SC22, _SDET, _SINVDET, _SDOF, _SCOUNT, _SBEST, _SWORST, _SLARGEST = (
    f * BLOCK for f in range(7, 20)
)
_SFIELDS = 20 * BLOCK


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _clear_sums(lane):
    """Per lane: the score sums, count, running maximum and largest squared residual set to their start."""
    for j in range(BLOCK):
        lane[_STOTAL + j] = 0.0
        lane[_SA00 + j] = 0.0
        lane[_SA01 + j] = 0.0
        lane[_SA02 + j] = 0.0
        lane[_SA11 + j] = 0.0
        lane[_SA12 + j] = 0.0
        lane[_SA22 + j] = 0.0
        lane[_SCOUNT + j] = 0.0
        lane[_SBEST + j] = 0.0
        lane[_SWORST + j] = -1.0
        lane[_SLARGEST + j] = 0.0


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _add_to_sums(lane, j, e, ux, uy, uz, use):
    """Lane j: one anchor's residual e [m] and unit vector u into S = Σ e², A = Σ u uᵀ, the count and max e²."""
    squared = e * e
    lane[_STOTAL + j] += squared
    lane[_SLARGEST + j] = squared if squared > lane[_SLARGEST + j] else lane[_SLARGEST + j]
    lane[_SA00 + j] += ux * ux
    lane[_SA01 + j] += ux * uy
    lane[_SA02 + j] += ux * uz
    lane[_SA11 + j] += uy * uy
    lane[_SA12 + j] += uy * uz
    lane[_SA22 + j] += uz * uz
    lane[_SCOUNT + j] += 1.0 if use else 0.0


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _sums_from_cache(lane, cache, lane_ranges, n_anchors):
    """Per lane: the score sums from the residuals and unit vectors ``_lm_evaluate_phase`` kept."""
    _clear_sums(lane)
    for k in range(n_anchors):
        row = k * BLOCK
        cached = 4 * row
        for j in range(BLOCK):
            _add_to_sums(lane, j, cache[cached + CACHE_E * BLOCK + j], cache[cached + CACHE_UX * BLOCK + j],
                         cache[cached + CACHE_UY * BLOCK + j], cache[cached + CACHE_UZ * BLOCK + j],
                         lane_ranges[row + j] == lane_ranges[row + j])


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _sums_at_points(state, lane, lane_ranges, ax, ay, az, cache):
    """Per lane: residuals and unit vectors at the lane's point, kept (as ``_lm_evaluate_phase`` keeps
    them) and added to the score sums in the same pass: for scores without a least-squares step."""
    _clear_sums(lane)
    for k in range(ax.shape[0]):
        axk = ax[k]
        ayk = ay[k]
        azk = az[k]
        row = k * BLOCK
        cached = 4 * row
        for j in range(BLOCK):
            dx = state[_LX + j] - axk
            dy = state[_LY + j] - ayk
            dz = state[_LZ + j] - azk
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            inv_d = 1.0 / d
            r = lane_ranges[row + j]
            use = r == r
            e = d - r if use else 0.0
            ux = dx * inv_d if use else 0.0
            uy = dy * inv_d if use else 0.0
            uz = dz * inv_d if use else 0.0
            cache[cached + CACHE_E * BLOCK + j] = e
            cache[cached + CACHE_UX * BLOCK + j] = ux
            cache[cached + CACHE_UY * BLOCK + j] = uy
            cache[cached + CACHE_UZ * BLOCK + j] = uz
            _add_to_sums(lane, j, e, ux, uy, uz, use)


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _score_lanes(lane, cache, lane_ranges, n_anchors):
    """Per lane, from the sums: the usable anchor with the largest ``t_k²`` (``_SWORST``, −1 if none) and
    that ``t²`` (``_SBEST``); also det A (``_SDET``).

    The cofactors of A, then per anchor its leverage and ``t_k²`` (one division per anchor,
    the residuals and unit vectors read back from ``cache``); the operations per lane are those
    of a scalar loop over its anchors in index order (a masked anchor added +0.0 to the sums),
    so the scores do not depend on the lanes.
    """
    for j in range(BLOCK):
        a00 = lane[_SA00 + j]
        a01 = lane[_SA01 + j]
        a02 = lane[_SA02 + j]
        a11 = lane[_SA11 + j]
        a12 = lane[_SA12 + j]
        a22 = lane[_SA22 + j]
        c00 = a11 * a22 - a12 * a12
        c01 = a02 * a12 - a01 * a22
        c02 = a01 * a12 - a02 * a11
        lane[_SC00 + j] = c00
        lane[_SC01 + j] = c01
        lane[_SC02 + j] = c02
        lane[_SC11 + j] = a00 * a22 - a02 * a02
        lane[_SC12 + j] = a01 * a02 - a00 * a12
        lane[_SC22 + j] = a00 * a11 - a01 * a01
        lane[_SDET + j] = a00 * c00 + a01 * c01 + a02 * c02
        lane[_SINVDET + j] = 1.0 / lane[_SDET + j]
        lane[_SDOF + j] = lane[_SCOUNT + j] - 4.0
    for k in range(n_anchors):
        row = k * BLOCK
        cached = 4 * row
        for j in range(BLOCK):
            use = lane_ranges[row + j] == lane_ranges[row + j]
            e = cache[cached + CACHE_E * BLOCK + j]
            ux = cache[cached + CACHE_UX * BLOCK + j]
            uy = cache[cached + CACHE_UY * BLOCK + j]
            uz = cache[cached + CACHE_UZ * BLOCK + j]
            c00 = lane[_SC00 + j]
            c01 = lane[_SC01 + j]
            c02 = lane[_SC02 + j]
            c11 = lane[_SC11 + j]
            c12 = lane[_SC12 + j]
            c22 = lane[_SC22 + j]
            leverage = (
                ux * (c00 * ux + c01 * uy + c02 * uz)
                + uy * (c01 * ux + c11 * uy + c12 * uz)
                + uz * (c02 * ux + c12 * uy + c22 * uz)
            ) * lane[_SINVDET + j]
            # t² = e² / (s_(k)² (1 − h)) = (n − 4) e² / (S (1 − h) − e²): one division, no
            # square root per anchor (the largest t² is rooted once, by the caller).
            squared = e * e
            left = lane[_STOTAL + j] * (1.0 - leverage) - squared
            t2 = lane[_SDOF + j] * squared / left if left > 0.0 else (np.inf if e != 0.0 else 0.0)
            better = use & (leverage < LEVERAGE_CEILING) & (t2 > lane[_SBEST + j])
            lane[_SBEST + j] = t2 if better else lane[_SBEST + j]
            lane[_SWORST + j] = float(k) if better else lane[_SWORST + j]


@njit(parallel=True, cache=True, fastmath=FASTMATH, error_model="numpy")
def _score_and_step_kernel(ax, ay, az, ranges, answers, low, high, has_bounds, max_iterations, xtol, gtol, min_usable,
                           with_step, thresholds, f_scale, worst, score, usable, drop, inside, positions, converged,
                           iterations, costs, unlocalizable, running):
    """Scores at the answers and the first least-squares iteration from them, ``BLOCK`` problems per pass.

    Each block of problems is loaded into the lanes as the LM lane kernel loads them
    (``_load_lane``, the answers as starts) and goes through that kernel's phases twice: its
    start evaluation, which also keeps the residuals and unit vectors for the scores
    (``_score_lanes``; ``drop``: the score exceeds ``thresholds[usable count]``; ``inside``: every
    usable residual is within ``f_scale`` [m] at a finite answer off the box's walls), and (``with_step``) its first
    iteration. Each problem's
    lane state after them is what the lane kernel's is after the same two passes, bit for bit
    (same functions, same arithmetic): where that stopped the solve it is the lane kernel's
    answer (``running`` False); elsewhere the caller re-solves from the answer. Problems with
    fewer than ``min_usable`` usable ranges are written as unlocalizable (``running`` False).
    """
    n_problems = ranges.shape[0]
    n_anchors = ranges.shape[1]
    n_chunks = (n_problems + CHUNK - 1) // CHUNK
    anchor_extent, initial_radius, lo0, lo1, lo2, hi0, hi1, hi2 = _kernel_constants(ax, ay, az, low, high, has_bounds)
    limit = float(max_iterations)
    for chunk in prange(n_chunks):
        state = np.zeros(_LSIZE)
        lane = np.zeros(_SFIELDS)
        lane_ranges = np.empty(n_anchors * BLOCK)
        cache = np.zeros(4 * n_anchors * BLOCK)
        solved = np.zeros(BLOCK, dtype=np.bool_)
        stop = min(n_problems, (chunk + 1) * CHUNK)
        for first in range(chunk * CHUNK, stop, BLOCK):
            for j in range(BLOCK):
                i = first + j
                # Scores only: whether the problem can be solved follows from the scores' count.
                solved[j] = i < stop and (not with_step or usable_count(ranges, i) >= min_usable)
                if not with_step:
                    # Scores only: the answer and the ranges.
                    state[_LX + j] = answers[i, 0] if i < stop else 0.0
                    state[_LY + j] = answers[i, 1] if i < stop else 0.0
                    state[_LZ + j] = answers[i, 2] if i < stop else 0.0
                    for k in range(n_anchors):
                        lane_ranges[k * BLOCK + j] = ranges[i, k] if i < stop else np.nan
                elif solved[j]:
                    _load_lane(state, lane_ranges, j, i, ranges, answers, ax, ay, az, lo0, lo1, lo2, hi0, hi1, hi2,
                               anchor_extent, initial_radius)
                else:
                    # Not solved (unlocalizable, or past the chunk's end): an inert lane at the
                    # origin whose results are not stored; its ranges still give the usable count.
                    state[_LX + j] = 0.0
                    state[_LY + j] = 0.0
                    state[_LZ + j] = 0.0
                    state[_LFRESH + j] = 1.0
                    state[_LSTATUS + j] = RUNNING
                    state[_LEXTENT + j] = 0.0
                    state[_LRADIUS + j] = 1.0
                    state[_LUSABLE + j] = 0.0
                    for k in range(n_anchors):
                        lane_ranges[k * BLOCK + j] = ranges[i, k] if i < stop else np.nan
            if with_step:
                _lm_step_phase(state, lo0, lo1, lo2, hi0, hi1, hi2, has_bounds, xtol, gtol)
                _lm_evaluate_phase(state, lane_ranges, ax, ay, az, True, cache)
                _sums_from_cache(lane, cache, lane_ranges, n_anchors)
            else:
                _sums_at_points(state, lane, lane_ranges, ax, ay, az, cache)
            _score_lanes(lane, cache, lane_ranges, n_anchors)
            if with_step:
                _lm_update_phase(state, limit)
                _lm_step_phase(state, lo0, lo1, lo2, hi0, hi1, hi2, has_bounds, xtol, gtol)
                _lm_evaluate_phase(state, lane_ranges, ax, ay, az, False, cache)
                _lm_update_phase(state, limit)
            for j in range(BLOCK):
                i = first + j
                if i >= stop:
                    break
                count = int(lane[_SCOUNT + j])
                usable[i] = count
                solved[j] = solved[j] and count >= min_usable
                finite = np.isfinite(answers[i, 0]) and np.isfinite(answers[i, 1]) and np.isfinite(answers[i, 2])
                scored = count >= MIN_TO_REJECT and finite and lane[_SDET + j] > 0.0
                worst[i] = int(lane[_SWORST + j]) if scored else -1
                score[i] = np.sqrt(lane[_SBEST + j]) if scored else 0.0
                drop[i] = scored and score[i] > thresholds[count]
                # Off the box's walls too: a solve stopped on a wall has often only stalled there (its
                # projected steps shrink its trust radius), and a fresh solve from it gets further.
                interior = (lo0 < answers[i, 0] < hi0) and (lo1 < answers[i, 1] < hi1) and (lo2 < answers[i, 2] < hi2)
                inside[i] = solved[j] and finite and interior and lane[_SLARGEST + j] <= f_scale * f_scale
                if not with_step:
                    continue
                if solved[j]:
                    _store_lane(state, j, i, positions, converged, iterations, costs)
                    running[i] = state[_LSTATUS + j] == RUNNING
                else:
                    write_unlocalizable(i, positions, converged, iterations, costs, unlocalizable)
                    running[i] = False


class Scores(NamedTuple):
    """What ``score_residuals`` finds at each problem's answer."""

    worst: np.ndarray
    """(M,) int64: anchor with the largest externally studentized residual; −1 where fewer than
    ``MIN_TO_REJECT`` anchors are usable, the position is not finite or the geometry is singular."""
    score: np.ndarray
    """(M,) float64 [-]: its |t_k| (0 where ``worst`` is −1; +inf where the other anchors fit exactly)."""
    usable: np.ndarray
    """(M,) int64: usable (non-NaN) ranges."""


def _fields(result: LocateResult) -> tuple[np.ndarray, ...]:
    """A flat result's arrays (positions, converged, iterations, cost, unlocalizable), to fill or copy rows."""
    return result.positions, result.converged, result.iterations, result.cost, result.unlocalizable


class FirstStep(NamedTuple):
    """What ``score_and_step`` finds: the scores, and the least-squares solve after one iteration."""

    scores: Scores
    result: LocateResult
    """Flat ``(M,)``: each problem's lane state after the start evaluation and one iteration."""
    running: np.ndarray
    """(M,) bool: problems whose solve had not stopped (the lane kernel's answer needs more iterations)."""
    drop: np.ndarray
    """(M,) bool: a score was computed and exceeds the threshold for the problem's usable-anchor count."""
    inside: np.ndarray
    """(M,) bool: the answer is finite, off the box's walls, and every usable residual there is within ``f_scale`` [m]."""


def score_and_step(
    anchors: np.ndarray,
    ranges: np.ndarray,
    answers: np.ndarray,
    bounds: np.ndarray | None = None,
    *,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
    gtol: float = GTOL,
    with_step: bool = True,
    thresholds: np.ndarray | None = None,
    f_scale: float = F_SCALE,
) -> FirstStep:
    """Scores at the answers, and plain least squares from them up to its first iteration, in one pass.

    Parameters
    ----------
    anchors : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor.
    answers : (M, 3) array [m]
        The (robust) answers: where the residuals are scored and the least-squares solve starts.
    bounds : (2, 3) array [m], optional
    max_iterations, xtol, gtol
        As ``levenberg_marquardt``.
    with_step : bool
        Also take the least-squares solve's start evaluation and first iteration (else
        ``result`` and ``running`` hold uninitialised arrays).
    thresholds : (K + 1,) array [-], optional
        Largest |t| kept, by usable-anchor count (default: none is dropped).
    f_scale : float
        Residual bound [m] of ``inside``.

    Returns
    -------
    FirstStep
        Where ``running`` is False, ``result`` is ``levenberg_marquardt(anchors, ranges, answers,
        bounds, ...)``'s answer, bit for bit.
    """
    n_problems = ranges.shape[0]
    scores = Scores(np.empty(n_problems, dtype=np.int64), np.empty(n_problems), np.empty(n_problems, dtype=np.int64))
    result = LocateResult(np.empty((n_problems, 3)), np.empty(n_problems, dtype=np.bool_),
                          np.empty(n_problems, dtype=np.int64), np.empty(n_problems),
                          np.zeros(n_problems, dtype=np.bool_))
    running = np.empty(n_problems, dtype=np.bool_)
    drop = np.empty(n_problems, dtype=np.bool_)
    inside = np.empty(n_problems, dtype=np.bool_)
    limits = np.full(ranges.shape[1] + 1, np.inf) if thresholds is None else np.ascontiguousarray(thresholds, dtype=float)
    box = bounds if bounds is not None else np.zeros((2, 3))
    _score_and_step_kernel(
        np.ascontiguousarray(anchors[:, 0]),
        np.ascontiguousarray(anchors[:, 1]),
        np.ascontiguousarray(anchors[:, 2]),
        np.ascontiguousarray(ranges),
        np.ascontiguousarray(answers),
        box[0].copy(),
        box[1].copy(),
        bounds is not None,
        int(max_iterations),
        float(xtol),
        float(gtol),
        required_anchors(bounds),
        with_step,
        limits,
        float(f_scale),
        *scores,
        drop,
        inside,
        *_fields(result),
        running,
    )
    return FirstStep(scores, result, running, drop, inside)


def score_residuals(anchors: np.ndarray, ranges: np.ndarray, positions: np.ndarray) -> Scores:
    """Each problem's anchor with the largest externally studentized residual, and its usable-anchor count.

    Parameters
    ----------
    anchors : (K, 3) array [m]
    ranges : (M, K) array [m]
        NaN masks an anchor.
    positions : (M, 3) array [m]
        The answers to score the residuals at.

    Returns
    -------
    Scores
    """
    return score_and_step(anchors, ranges, positions, with_step=False).scores
