"""Gauss–Newton on the range residuals: a scalar compiled kernel, ``LANES`` problems interleaved per thread.

Each iteration solves ``JᵀJ s = −g`` by hand (adjugate / Cramer's rule, Sylvester's test for
definiteness) and halves the step until the cost decreases (symbols in ``_lsq_common``). A NaN
range masks its anchor: ``_evaluate`` skips that term.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from anchorplan.positioning._mask import usable_count, write_unlocalizable
from anchorplan.positioning._lsq_common import (
    MAX_HALVINGS,
    INITIAL_DAMPING,
    NOISE_FACTOR,
    STEP_BACK,
    LANES,
    CHUNK,
    FASTMATH,
    RUNNING,
    CONVERGED,
    STOPPED,
    largest_norm,
    usable_anchors,
)

# Lane state layout: one row per lane.
_X, _Y, _Z, _COST, _G0, _G1, _G2, _H00, _H01, _H02, _H11, _H12, _H22, _DIAG, _MU, _NU, _EXTENT, _USABLE = range(18)
_N_FIELDS = 18
"""The last two: the problem's largest usable ‖a_k‖ [m] and number of usable anchors (cost noise)."""


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _evaluate(x, y, z, ax, ay, az, ranges, i, exact_hessian):
    """Cost C, gradient g of ½C and (exact or Gauss–Newton) Hessian H of ½C at p = (x, y, z)."""
    cost = 0.0
    g0 = 0.0
    g1 = 0.0
    g2 = 0.0
    h00 = 0.0
    h01 = 0.0
    h02 = 0.0
    h11 = 0.0
    h12 = 0.0
    h22 = 0.0
    diagonal = 0.0
    for k in range(ax.shape[0]):
        if ranges[i, k] != ranges[i, k]:
            continue  # a NaN range masks anchor k out of this problem
        dx = x - ax[k]
        dy = y - ay[k]
        dz = z - az[k]
        d = np.sqrt(dx * dx + dy * dy + dz * dz)
        inv_d = 1.0 / d
        e = d - ranges[i, k]
        cost += e * e
        s = e * inv_d
        g0 += s * dx
        g1 += s * dy
        g2 += s * dz
        if exact_hessian:
            w = ranges[i, k] * inv_d * inv_d * inv_d
            diagonal += s
        else:
            w = inv_d * inv_d
        h00 += w * dx * dx
        h01 += w * dx * dy
        h02 += w * dx * dz
        h11 += w * dy * dy
        h12 += w * dy * dz
        h22 += w * dz * dz
    return cost, g0, g1, g2, h00 + diagonal, h01, h02, h11 + diagonal, h12, h22 + diagonal, diagonal


@njit(cache=True, inline="always", error_model="numpy")
def _solve_symmetric(a00, a01, a02, a11, a12, a22, b0, b1, b2):
    """Solve the symmetric 3×3 system A x = b by its adjugate (Cramer's rule).

    ok is False unless A is positive definite (Sylvester: a00, the leading 2×2 minor and det A
    all positive). One division, short dependency chains: cheaper than a factorisation here.
    """
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    if not (a00 > 0.0 and c22 > 0.0 and det > 0.0):
        return False, 0.0, 0.0, 0.0
    inv_det = 1.0 / det
    x0 = (c00 * b0 + c01 * b1 + c02 * b2) * inv_det
    x1 = (c01 * b0 + c11 * b1 + c12 * b2) * inv_det
    x2 = (c02 * b0 + c12 * b1 + c22 * b2) * inv_det
    return True, x0, x1, x2


@njit(cache=True)
def _clip(value, low, high, has_bounds):
    if has_bounds:
        return min(max(value, low), high)
    return value


@njit(cache=True, error_model="numpy")
def _fraction_to_wall(value, step, low, high):
    if step > 0.0:
        return (high - value) / step
    if step < 0.0:
        return (low - value) / step
    return np.inf


@njit(cache=True, error_model="numpy")
def _bounded_step(x, y, z, s0, s1, s2, low, high, has_bounds, xtol):
    """Shorten a step that would leave the box to ``STEP_BACK`` of the way to the wall.

    Only a point already (within the step tolerance) at the wall has its step projected onto
    the box; landing on a wall in one jump would park iterates on a face that, for anchors on
    that face (ceiling anchors, box top at the ceiling), is a saddle of the symmetric cost.
    """
    if not has_bounds:
        return s0, s1, s2
    fraction = min(
        _fraction_to_wall(x, s0, low[0], high[0]),
        min(_fraction_to_wall(y, s1, low[1], high[1]), _fraction_to_wall(z, s2, low[2], high[2])),
    )
    if fraction < 1.0 and fraction * fraction * (s0 * s0 + s1 * s1 + s2 * s2) > xtol * xtol * (
        1.0 + x * x + y * y + z * z
    ):
        scale = STEP_BACK * fraction
        return s0 * scale, s1 * scale, s2 * scale
    return s0, s1, s2


@njit(cache=True, error_model="numpy")
def _cost_noise(cost, x, y, z, anchor_extent, n_anchors):
    length = 1.0 + np.sqrt(x * x + y * y + z * z) + anchor_extent
    return NOISE_FACTOR * (cost + np.sqrt(n_anchors * cost) * length)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _begin(state, lane, initial, ranges, i, ax, ay, az, anchor_extent, low, high, has_bounds, exact_hessian):
    """Load a problem into a lane: clip the start, evaluate there; False if the cost is not finite.

    A problem with NaN ranges keeps the cost-noise constants of its usable anchors only."""
    usable = 0
    for k in range(ax.shape[0]):
        usable += ranges[i, k] == ranges[i, k]
    if usable == ax.shape[0]:
        state[lane, _EXTENT] = anchor_extent
    else:
        ux, uy, uz = usable_anchors(ax, ay, az, ranges, i)
        state[lane, _EXTENT] = largest_norm(ux, uy, uz)
    state[lane, _USABLE] = float(usable)
    x = _clip(initial[i, 0], low[0], high[0], has_bounds)
    y = _clip(initial[i, 1], low[1], high[1], has_bounds)
    z = _clip(initial[i, 2], low[2], high[2], has_bounds)
    cost, g0, g1, g2, h00, h01, h02, h11, h12, h22, diagonal = _evaluate(x, y, z, ax, ay, az, ranges, i, exact_hessian)
    _store_point(state, lane, x, y, z, cost, g0, g1, g2, h00, h01, h02, h11, h12, h22, diagonal)
    state[lane, _MU] = INITIAL_DAMPING * max(max(h00, h11), max(h22, 1e-12))
    state[lane, _NU] = 2.0
    return np.isfinite(cost)


@njit(cache=True)
def _store_point(state, lane, x, y, z, cost, g0, g1, g2, h00, h01, h02, h11, h12, h22, diagonal):
    state[lane, _X] = x
    state[lane, _Y] = y
    state[lane, _Z] = z
    state[lane, _COST] = cost
    state[lane, _G0] = g0
    state[lane, _G1] = g1
    state[lane, _G2] = g2
    state[lane, _H00] = h00
    state[lane, _H01] = h01
    state[lane, _H02] = h02
    state[lane, _H11] = h11
    state[lane, _H12] = h12
    state[lane, _H22] = h22
    state[lane, _DIAG] = diagonal


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _gauss_newton_iteration(state, lane, ranges, i, ax, ay, az, low, high, has_bounds, xtol, gtol):
    """One Gauss–Newton iteration (with its step halvings) on a lane; returns (status, counted)."""
    g0 = state[lane, _G0]
    g1 = state[lane, _G1]
    g2 = state[lane, _G2]
    if max(abs(g0), max(abs(g1), abs(g2))) <= gtol:
        return CONVERGED, False
    x = state[lane, _X]
    y = state[lane, _Y]
    z = state[lane, _Z]
    ok, s0, s1, s2 = _solve_symmetric(
        state[lane, _H00],
        state[lane, _H01],
        state[lane, _H02],
        state[lane, _H11],
        state[lane, _H12],
        state[lane, _H22],
        -g0,
        -g1,
        -g2,
    )
    if not ok:
        return STOPPED, True
    scale = xtol * xtol * (1.0 + x * x + y * y + z * z)
    if s0 * s0 + s1 * s1 + s2 * s2 <= scale:
        return CONVERGED, True
    s0, s1, s2 = _bounded_step(x, y, z, s0, s1, s2, low, high, has_bounds, xtol)
    cost = state[lane, _COST]
    ceiling = cost + _cost_noise(cost, x, y, z, state[lane, _EXTENT], state[lane, _USABLE])
    fraction = 1.0
    for _ in range(MAX_HALVINGS):
        xn = _clip(x + fraction * s0, low[0], high[0], has_bounds)
        yn = _clip(y + fraction * s1, low[1], high[1], has_bounds)
        zn = _clip(z + fraction * s2, low[2], high[2], has_bounds)
        t0 = xn - x
        t1 = yn - y
        t2 = zn - z
        if t0 * t0 + t1 * t1 + t2 * t2 <= scale:
            # No decrease down to the step tolerance: a rounding-level optimum.
            return CONVERGED, True
        cn, n0, n1, n2, m00, m01, m02, m11, m12, m22, nd = _evaluate(xn, yn, zn, ax, ay, az, ranges, i, False)
        if cn < cost or (fraction == 1.0 and cn <= ceiling):
            _store_point(state, lane, xn, yn, zn, cn, n0, n1, n2, m00, m01, m02, m11, m12, m22, nd)
            return RUNNING, True
        fraction *= 0.5
    return STOPPED, True


@njit(cache=True)
def _finish(state, lane, i, status, count, positions, converged, iterations, costs):
    positions[i, 0] = state[lane, _X]
    positions[i, 1] = state[lane, _Y]
    positions[i, 2] = state[lane, _Z]
    converged[i] = status == CONVERGED
    iterations[i] = count
    costs[i] = state[lane, _COST]


@njit(parallel=True, cache=True, fastmath=FASTMATH, error_model="numpy")
def _gauss_newton_kernel(
    ax,
    ay,
    az,
    ranges,
    initial,
    low,
    high,
    has_bounds,
    max_iterations,
    xtol,
    gtol,
    min_usable,
    positions,
    converged,
    iterations,
    costs,
    unlocalizable,
):
    """Gauss–Newton, round-robin over ``LANES`` problems per thread, one problem at a time each.

    Problems with fewer than ``min_usable`` non-NaN ranges are written as unlocalizable."""
    n_problems = ranges.shape[0]
    n_chunks = (n_problems + CHUNK - 1) // CHUNK
    anchor_extent = largest_norm(ax, ay, az)
    for chunk in prange(n_chunks):
        stop = min(n_problems, (chunk + 1) * CHUNK)
        state = np.empty((LANES, _N_FIELDS))
        lane_problem = np.full(LANES, -1, dtype=np.int64)
        lane_count = np.zeros(LANES, dtype=np.int64)
        upcoming = chunk * CHUNK
        active = 0
        for lane in range(LANES):
            while upcoming < stop:
                i = upcoming
                upcoming += 1
                if usable_count(ranges, i) < min_usable:
                    write_unlocalizable(i, positions, converged, iterations, costs, unlocalizable)
                    continue
                if (
                    _begin(state, lane, initial, ranges, i, ax, ay, az, anchor_extent, low, high, has_bounds, False)
                    and max_iterations > 0
                ):
                    lane_problem[lane] = i
                    lane_count[lane] = 0
                    active += 1
                    break
                _finish(state, lane, i, STOPPED, 0, positions, converged, iterations, costs)
        while active > 0:
            for lane in range(LANES):
                i = lane_problem[lane]
                if i < 0:
                    continue
                status, counted = _gauss_newton_iteration(
                    state, lane, ranges, i, ax, ay, az, low, high, has_bounds, xtol, gtol
                )
                if counted:
                    lane_count[lane] += 1
                if status == RUNNING and lane_count[lane] >= max_iterations:
                    status = STOPPED
                if status == RUNNING:
                    continue
                _finish(state, lane, i, status, lane_count[lane], positions, converged, iterations, costs)
                lane_problem[lane] = -1
                active -= 1
                while upcoming < stop:
                    j = upcoming
                    upcoming += 1
                    if usable_count(ranges, j) < min_usable:
                        write_unlocalizable(j, positions, converged, iterations, costs, unlocalizable)
                        continue
                    if (
                        _begin(state, lane, initial, ranges, j, ax, ay, az, anchor_extent, low, high, has_bounds, False)
                        and max_iterations > 0
                    ):
                        lane_problem[lane] = j
                        lane_count[lane] = 0
                        active += 1
                        break
                    _finish(state, lane, j, STOPPED, 0, positions, converged, iterations, costs)
