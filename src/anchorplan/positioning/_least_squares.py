"""Gauss–Newton and Levenberg–Marquardt on the range residuals: compiled, batched kernels.

Kernel symbols (per problem): ``p`` position [m]; ``a_k`` anchor; ``δ_k = p − a_k``;
``d_k = ‖δ_k‖``; ``e_k = d_k − r_k`` residual [m]; ``C = Σ e_k²`` cost [m²]. Internally the
objective is ``½ C`` so that ``g = Σ e_k δ_k / d_k`` is its gradient [m] and
``H = Σ (r_k / d_k³) δ_k δ_kᵀ + (Σ e_k / d_k) I`` its exact Hessian (= ``JᵀJ + Σ e_k ∇²e_k``);
Gauss–Newton keeps only ``JᵀJ = Σ δ_k δ_kᵀ / d_k²``. ``μ`` is the Levenberg–Marquardt damping,
``ν`` Nielsen's growth factor, ``ρ`` the gain ratio (actual over predicted decrease).
The 3×3 systems are solved by hand (adjugate / Cramer's rule, Sylvester's test for definiteness).

Levenberg–Marquardt runs in a structure-of-arrays kernel that advances ``BLOCK`` problems at
once, one per SIMD lane (see ``_lm_kernel``); Gauss–Newton, with its variable-length step-halving
line search, keeps a scalar kernel that advances one problem at a time.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from anchorplan.positioning._multistart import mirror_multistart
from anchorplan.positioning._result import LocateResult, mark_unlocalizable
from anchorplan.positioning._mask import unlocalizable_mask
from anchorplan.positioning._validate import as_flat_problems

MAX_ITERATIONS = 50
XTOL = 1e-10
GTOL = 1e-14
MAX_HALVINGS = 40
INITIAL_DAMPING = 1e-6
"""Nielsen's τ: ``μ₀ = τ · max diag H``; small because the linear start is already close."""
DAMPING_FLOOR = 0.1
"""Levenberg–Marquardt: smallest factor μ is cut by on an accepted step where ``D ≥ 0`` (Nielsen: 1/3).

With the exact Hessian a good step (ρ ≈ 1) means the model is right, and μ left at a third of
its value per iteration keeps the step damped along a weakly curved coordinate (z with wall
anchors) for several iterations of linear convergence; a tenth lets it turn into Newton's step
sooner. Only where ``D = Σ e_k / d_k ≥ 0`` (H definite for any μ ≥ 0): with D < 0 a tenth often
left ``H + μI`` indefinite, one wasted iteration each time, and stalled saddle escapes."""
TRUST_RADIUS = 0.1
"""Levenberg–Marquardt: initial step-length cap Δ₀ as a fraction of the anchors' bounding-box diagonal.

The start's z curvature is often nearly flat (wall anchors in a low room), so the first damped
step can be metres (or tens of metres) long; without a cap it is rejected again and again while
μ grows, one iteration per rejection. 0.1 × the diagonal (≈ 2 m in a 15 × 15 × 3 m room) is
longer than the linear start's usual error and short enough to keep the first step in the room."""
TRUST_SHRINK = 0.25
"""Δ ← TRUST_SHRINK · (length of the rejected step)."""
TRUST_GROW = 2.0
"""Δ ← TRUST_GROW · Δ after a capped step with gain ratio ρ > 0.75."""
NOISE_FACTOR = 16.0 * np.finfo(np.float64).eps
"""Rounding noise of the cost: ``NOISE_FACTOR · (C + √(K C) · L)`` [m²] with ``L = 1 + ‖p‖ +
max‖a_k‖`` [m] (each residual carries an error ~ε·L). A step whose predicted decrease is below
it is accepted unless the cost rises by more than it, so the iterates home in on the gradient
root instead of stalling wherever cost comparisons stop being meaningful."""

STEP_BACK = 0.9
"""Fraction of the way to the box wall that a wall-crossing step is cut to (see ``_bounded_step``)."""

LANES = 4
"""Gauss–Newton: problems interleaved per thread, one iteration each in turn, so that the CPU may
overlap one problem's sqrt/division latency chain with another's work (it changes no result)."""
CHUNK = 1024
"""Problems per parallel work item (both kernels); a chunk is solved by one thread."""
BLOCK = 16
"""Levenberg–Marquardt: problems advanced together, one per lane of the structure-of-arrays state.

16 rather than 8 (one AVX-512 register of float64) because LLVM vectorises a loop whose constant
trip count is below 16 only if it needs no run-time alias check, and the anchor loop reads the
ranges from a second array; 16 lanes are also several vectors in flight per instruction, which
hides the sqrt/division latency."""

# Contraction (fused multiply-add) is the speed-up that is kept; error_model="numpy" drops the
# ZeroDivisionError branch of each 1/d that would otherwise block vectorisation. NaN/inf
# semantics are kept (no nnan/ninf) because a NaN range must come back as a non-finite cost.
# No "reassoc": with reassociation *and* contraction, the code numba compiles in a fresh process
# and the code it loads from its cache fused different operations, so the first run after a cache
# wipe differed from later ones in the last bits (and a cold worker pool from its parent). Without
# it both are bit-identical (tests/positioning/test_cache_determinism.py), at about 10 % of LM's
# throughput.
FASTMATH = {"contract", "nsz"}
RUNNING = 0
CONVERGED = 1
STOPPED = 2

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
        ux, uy, uz = _usable_anchors(ax, ay, az, ranges, i)
        state[lane, _EXTENT] = _anchor_extent(ux, uy, uz)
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
    skip,
    positions,
    converged,
    iterations,
    costs,
):
    """Gauss–Newton, round-robin over ``LANES`` problems per thread, one problem at a time each.

    Problems with ``skip[i]`` (unlocalizable) are left untouched: the caller fills them in."""
    n_problems = ranges.shape[0]
    n_chunks = (n_problems + CHUNK - 1) // CHUNK
    anchor_extent = _anchor_extent(ax, ay, az)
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
                if skip[i]:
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
                    if skip[j]:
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


# ruff: noqa: FURB136 (the lane loops spell min/max as explicit selects, see below)
# Levenberg–Marquardt, structure of arrays. The state of lane j (one problem) lives at
# ``state[FIELD + j]`` of one flat float64 array, FIELD a multiple of BLOCK: every access in a
# lane loop is then "same base, constant offset, unit stride", which LLVM can vectorise across
# lanes without run-time alias checks. Flags and counters are stored as 0.0/1.0 and whole numbers
# in the same array for the same reason. Each phase is a loop over the BLOCK lanes with no control
# flow that depends on a lane's data (only selects, which become blends / masked moves), so every
# lane executes the same vector instructions: a problem's arithmetic does not depend on its lane,
# on its neighbours or on when it entered the block, and results are bit-identical whatever the
# chunking or thread count. Minima and maxima are written as ``a if a < b else b``: a plain
# compare-and-select, which is what the scalar code computes for finite values and what LLVM
# turns into vminpd / blends.
(
    _LX,
    _LY,
    _LZ,
    _LCOST,
    _LG0,
    _LG1,
    _LG2,
    _LH00,
    _LH01,
    _LH02,
    _LH11,
    _LH12,
    _LH22,
    _LDIAG,
    _LMU,
    _LNU,
    _LCOUNT,
    _LSTATUS,
    _LFRESH,
    _LTX,
    _LTY,
    _LTZ,
    _LOK,
    _LGCONV,
    _LSMALL,
    _LPREDICTED,
    _LNC,
    _LN0,
    _LN1,
    _LN2,
    _LM00,
    _LM01,
    _LM02,
    _LM11,
    _LM12,
    _LM22,
    _LND,
    _LDELTA,
    _LCAPPED,
    _LLENGTH,
    _LEXTENT,
    _LRADIUS,
    _LUSABLE,
) = [field * BLOCK for field in range(43)]
_LSIZE = 43 * BLOCK
"""Fields: point, cost, gradient, Hessian (with its diagonal term D), μ, ν, iterations, status,
fresh (just loaded, to be evaluated), trial point, the step phase's flags (H + μI definite,
gradient converged, step below xtol) and predicted decrease, the trial evaluation, then the
trust radius Δ, whether the step was cut to Δ and the (cut) step length; last the problem's
own anchor constants, from its usable (unmasked) anchors only: largest ‖a_k‖ [m] (cost noise),
Δ₀ [m] and the number of usable anchors (so a masked solve is the solve with those anchors
deleted)."""


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _lm_step_phase(state, lo0, lo1, lo2, hi0, hi1, hi2, has_bounds, xtol, gtol):
    """Per lane: the damped step, capped to the trust radius Δ, cut to the box and clipped, its
    predicted decrease and flags.

    Same operations as ``_solve_symmetric`` / ``_bounded_step`` / ``_clip`` (and the reference
    in ``tests/positioning/reference_lm.py``), with selects instead of early returns. A fresh
    lane's trial point is its start.
    """
    xtol2 = xtol * xtol
    for j in range(BLOCK):
        g0 = state[_LG0 + j]
        g1 = state[_LG1 + j]
        g2 = state[_LG2 + j]
        x = state[_LX + j]
        y = state[_LY + j]
        z = state[_LZ + j]
        mu = state[_LMU + j]
        h00 = state[_LH00 + j]
        h01 = state[_LH01 + j]
        h02 = state[_LH02 + j]
        h11 = state[_LH11 + j]
        h12 = state[_LH12 + j]
        h22 = state[_LH22 + j]
        a00 = h00 + mu
        a11 = h11 + mu
        a22 = h22 + mu
        c00 = a11 * a22 - h12 * h12
        c01 = h02 * h12 - h01 * a22
        c02 = h01 * h12 - h02 * a11
        c11 = a00 * a22 - h02 * h02
        c12 = h01 * h02 - a00 * h12
        c22 = a00 * a11 - h01 * h01
        det = a00 * c00 + h01 * c01 + h02 * c02
        ok = (a00 > 0.0) & (c22 > 0.0) & (det > 0.0)
        b0 = -g0
        b1 = -g1
        b2 = -g2
        u0 = c00 * b0 + c01 * b1 + c02 * b2
        u1 = c01 * b0 + c11 * b1 + c12 * b2
        u2 = c02 * b0 + c12 * b1 + c22 * b2
        # Trust-region cap (before the box cut): the step u / det is scaled to max-norm Δ when
        # longer. One division serves both cases (factor = Δ / (det Δ) = 1/det, or Δ / ‖u‖∞), so
        # the cap costs no sqrt or division per pass; the max norm is what makes that possible.
        delta = state[_LDELTA + j]
        au0 = abs(u0)
        au1 = abs(u1)
        au2 = abs(u2)
        au12 = au1 if au1 > au2 else au2
        u_max = au0 if au0 > au12 else au12
        det_delta = det * delta
        capped = u_max > det_delta
        factor = delta / (u_max if capped else det_delta)
        s0 = u0 * factor
        s1 = u1 * factor
        s2 = u2 * factor
        state[_LCAPPED + j] = 1.0 if capped else 0.0
        state[_LLENGTH + j] = delta if capped else u_max * factor
        if has_bounds:
            # Uniform across lanes (LLVM unswitches it): no divisions when there is no box.
            f0 = (hi0 - x) / s0 if s0 > 0.0 else ((lo0 - x) / s0 if s0 < 0.0 else np.inf)
            f1 = (hi1 - y) / s1 if s1 > 0.0 else ((lo1 - y) / s1 if s1 < 0.0 else np.inf)
            f2 = (hi2 - z) / s2 if s2 > 0.0 else ((lo2 - z) / s2 if s2 < 0.0 else np.inf)
            f12 = f1 if f1 < f2 else f2
            fraction = f0 if f0 < f12 else f12
            cut = (fraction < 1.0) & (
                fraction * fraction * (s0 * s0 + s1 * s1 + s2 * s2) > xtol2 * (1.0 + x * x + y * y + z * z)
            )
            scale = STEP_BACK * fraction
            s0 = s0 * scale if cut else s0
            s1 = s1 * scale if cut else s1
            s2 = s2 * scale if cut else s2
            xn = x + s0
            yn = y + s1
            zn = z + s2
            xn = lo0 if xn < lo0 else xn
            xn = hi0 if xn > hi0 else xn
            yn = lo1 if yn < lo1 else yn
            yn = hi1 if yn > hi1 else yn
            zn = lo2 if zn < lo2 else zn
            zn = hi2 if zn > hi2 else zn
        else:
            xn = x + s0
            yn = y + s1
            zn = z + s2
        s0 = xn - x
        s1 = yn - y
        s2 = zn - z
        small = s0 * s0 + s1 * s1 + s2 * s2 <= xtol2 * (1.0 + x * x + y * y + z * z)
        hs0 = h00 * s0 + h01 * s1 + h02 * s2
        hs1 = h01 * s0 + h11 * s1 + h12 * s2
        hs2 = h02 * s0 + h12 * s1 + h22 * s2
        state[_LPREDICTED + j] = -(g0 * s0 + g1 * s1 + g2 * s2) - 0.5 * (s0 * hs0 + s1 * hs1 + s2 * hs2)
        ag0 = abs(g0)
        ag1 = abs(g1)
        ag2 = abs(g2)
        ag12 = ag1 if ag1 > ag2 else ag2
        gradient_max = ag0 if ag0 > ag12 else ag12
        state[_LGCONV + j] = 1.0 if gradient_max <= gtol else 0.0
        state[_LOK + j] = 1.0 if ok else 0.0
        state[_LSMALL + j] = 1.0 if small else 0.0
        fresh = state[_LFRESH + j] != 0.0
        state[_LTX + j] = x if fresh else xn
        state[_LTY + j] = y if fresh else yn
        state[_LTZ + j] = z if fresh else zn


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _lm_evaluate_phase(state, lane_ranges, ax, ay, az):
    """Per lane: cost, gradient and exact Hessian at the trial point (``_evaluate``, anchors in order).

    Anchors outside, lanes inside: each anchor's terms are added to all lanes' sums with vector
    instructions (the per-anchor sqrt and division dominate the solve). ``lane_ranges[k·BLOCK + j]``
    holds lane j's range to anchor k; a NaN there masks anchor k for lane j: its residual e and
    weight w are selected to 0, so every sum gets + 0.0 (exact) and equals the sum without it.
    """
    for j in range(BLOCK):
        state[_LNC + j] = 0.0
        state[_LN0 + j] = 0.0
        state[_LN1 + j] = 0.0
        state[_LN2 + j] = 0.0
        state[_LM00 + j] = 0.0
        state[_LM01 + j] = 0.0
        state[_LM02 + j] = 0.0
        state[_LM11 + j] = 0.0
        state[_LM12 + j] = 0.0
        state[_LM22 + j] = 0.0
        state[_LND + j] = 0.0
    for k in range(ax.shape[0]):
        # Loop invariants in registers: a load from another array inside the lane loop would need
        # a run-time alias check against the stores.
        axk = ax[k]
        ayk = ay[k]
        azk = az[k]
        row = k * BLOCK
        for j in range(BLOCK):
            dx = state[_LTX + j] - axk
            dy = state[_LTY + j] - ayk
            dz = state[_LTZ + j] - azk
            d = np.sqrt(dx * dx + dy * dy + dz * dz)
            inv_d = 1.0 / d
            r = lane_ranges[row + j]
            usable = r == r
            e = d - r
            e = e if usable else 0.0
            state[_LNC + j] += e * e
            s = e * inv_d
            state[_LN0 + j] += s * dx
            state[_LN1 + j] += s * dy
            state[_LN2 + j] += s * dz
            w = r * inv_d * inv_d * inv_d
            w = w if usable else 0.0
            state[_LND + j] += s
            state[_LM00 + j] += w * dx * dx
            state[_LM01 + j] += w * dx * dy
            state[_LM02 + j] += w * dx * dz
            state[_LM11 + j] += w * dy * dy
            state[_LM12 + j] += w * dy * dz
            state[_LM22 + j] += w * dz * dz


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _lm_update_phase(state, max_iterations):
    """Per lane: accept or reject the trial point, update μ, ν and Δ, count, and set the status.

    The outcomes of one Levenberg–Marquardt iteration as masks: gradient converged (not
    counted), H + μI not definite (μ raised), step below xtol (converged), accepted, rejected;
    then the iteration limit; Δ shrinks on a rejection and grows after a good capped step (see
    ``levenberg_marquardt``). A fresh lane takes its start evaluation unconditionally, as
    ``_begin`` does, and stops at once if that cost is not finite. Lanes not running keep
    their state.
    """
    for j in range(BLOCK):
        x = state[_LX + j]
        y = state[_LY + j]
        z = state[_LZ + j]
        cost = state[_LCOST + j]
        new_cost = state[_LNC + j]
        new_diagonal = state[_LND + j]
        m00 = state[_LM00 + j] + new_diagonal
        m11 = state[_LM11 + j] + new_diagonal
        m22 = state[_LM22 + j] + new_diagonal
        mu = state[_LMU + j]
        nu = state[_LNU + j]
        diagonal = state[_LDIAG + j]
        status = state[_LSTATUS + j]
        fresh = state[_LFRESH + j] != 0.0
        running = (status == RUNNING) & (not fresh)
        stepping = running & (state[_LGCONV + j] == 0.0)
        ok = state[_LOK + j] != 0.0
        tried = stepping & ok & (state[_LSMALL + j] == 0.0)
        predicted = state[_LPREDICTED + j]
        actual = 0.5 * (cost - new_cost)
        length = 1.0 + np.sqrt(x * x + y * y + z * z) + state[_LEXTENT + j]
        noise = NOISE_FACTOR * (cost + np.sqrt(state[_LUSABLE + j] * cost) * length)
        accepted = tried & (predicted > 0.0) & ((actual > 0.0) | ((predicted <= noise) & (actual >= -noise)))
        rejected = tried & (not accepted)
        singular = stepping & (not ok)
        take = fresh | accepted
        state[_LX + j] = state[_LTX + j] if take else x
        state[_LY + j] = state[_LTY + j] if take else y
        state[_LZ + j] = state[_LTZ + j] if take else z
        state[_LCOST + j] = new_cost if take else cost
        state[_LG0 + j] = state[_LN0 + j] if take else state[_LG0 + j]
        state[_LG1 + j] = state[_LN1 + j] if take else state[_LG1 + j]
        state[_LG2 + j] = state[_LN2 + j] if take else state[_LG2 + j]
        state[_LH00 + j] = m00 if take else state[_LH00 + j]
        state[_LH01 + j] = state[_LM01 + j] if take else state[_LH01 + j]
        state[_LH02 + j] = state[_LM02 + j] if take else state[_LH02 + j]
        state[_LH11 + j] = m11 if take else state[_LH11 + j]
        state[_LH12 + j] = state[_LM12 + j] if take else state[_LH12 + j]
        state[_LH22 + j] = m22 if take else state[_LH22 + j]
        state[_LDIAG + j] = new_diagonal if take else diagonal
        # Nielsen: μ ← μ · max(floor, 1 − (2ρ − 1)³) on success, μ ← μν (ν ← 2ν) on
        # failure, except after a step cut to Δ: there the cut length, not μ, was wrong.
        ratio = actual / predicted
        t = 2.0 * (ratio if ratio > 0.0 else 0.0) - 1.0
        shrink = 1.0 - t * t * t
        # The lower floor only where H = P + D·I is definite for any μ ≥ 0 (D ≥ 0 at the new
        # point); with D < 0 (a saddle or an over-ranged minimum) a cut to a tenth can leave
        # H + μI indefinite and cost an iteration to lift μ back, so Nielsen's 1/3 is kept.
        floor = DAMPING_FLOOR if new_diagonal >= 0.0 else 1.0 / 3.0
        shrink = shrink if shrink > floor else floor
        capped = state[_LCAPPED + j] != 0.0
        grown = mu * nu
        # H + μI not definite: H = P + D·I with P = Σ (r_k/d_k³) δ_k δ_kᵀ positive semidefinite,
        # so μ = −2D makes it definite at once instead of after a dozen doublings.
        lifted = -2.0 * diagonal
        lifted = grown if grown > lifted else lifted
        largest = m00 if m00 > m11 else m11
        floor22 = m22 if m22 > 1e-12 else 1e-12
        largest = largest if largest > floor22 else floor22
        new_mu = lifted if singular else mu
        new_mu = grown if rejected & (not capped) else new_mu
        new_mu = mu * shrink if accepted else new_mu
        state[_LMU + j] = INITIAL_DAMPING * largest if fresh else new_mu
        new_nu = nu * 2.0 if singular | (rejected & (not capped)) else nu
        state[_LNU + j] = 2.0 if take else new_nu
        # Trust radius: a quarter of the rejected step; doubled after a good capped step.
        delta = state[_LDELTA + j]
        new_delta = TRUST_SHRINK * state[_LLENGTH + j] if rejected else delta
        new_delta = TRUST_GROW * delta if accepted & capped & (ratio > 0.75) else new_delta
        state[_LDELTA + j] = state[_LRADIUS + j] if fresh else new_delta
        count = state[_LCOUNT + j]
        count = count + 1.0 if stepping else count
        count = 0.0 if fresh else count
        state[_LCOUNT + j] = count
        status = CONVERGED if running & ((not stepping) | (ok & (state[_LSMALL + j] != 0.0))) else status
        # An accepted step whose predicted decrease is within the cost's rounding noise ends the
        # solve: the next one could not be told from noise (it only cost 1–3 rejected passes).
        status = CONVERGED if accepted & (predicted <= noise) else status
        status = STOPPED if running & (status == RUNNING) & (count >= max_iterations) else status
        finite = new_cost - new_cost == 0.0
        begun = RUNNING if finite & (max_iterations > 0.0) else STOPPED
        state[_LSTATUS + j] = begun if fresh else status
        state[_LFRESH + j] = 0.0


@njit(cache=True)
def _bounding_box_diagonal(ax, ay, az):
    """Length of the diagonal of the anchors' axis-aligned bounding box [m] (sets Δ₀)."""
    return np.sqrt((ax.max() - ax.min()) ** 2 + (ay.max() - ay.min()) ** 2 + (az.max() - az.min()) ** 2)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _anchor_extent(ax, ay, az):
    """Largest ‖a_k‖ [m] (the cost-noise length scale)."""
    extent = 0.0
    for k in range(ax.shape[0]):
        extent = max(extent, np.sqrt(ax[k] * ax[k] + ay[k] * ay[k] + az[k] * az[k]))
    return extent


@njit(cache=True)
def _usable_anchors(ax, ay, az, ranges, i):
    """Coordinates of the anchors whose range in problem i is not NaN (in index order) [m]."""
    usable = np.empty(ax.shape[0], dtype=np.bool_)
    for k in range(ax.shape[0]):
        usable[k] = ranges[i, k] == ranges[i, k]
    return ax[usable], ay[usable], az[usable]


@njit(parallel=True, cache=True, fastmath=FASTMATH, error_model="numpy")
def _lm_kernel(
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
    skip,
    positions,
    converged,
    iterations,
    costs,
):
    """Levenberg–Marquardt on ``BLOCK`` problems at a time per thread, one per lane.

    Each pass runs the three vectorised phases on all lanes; then, in scalar code, every lane whose
    problem has stopped writes its answer and takes the next problem of the chunk (a "fresh" lane,
    evaluated at its start by the next pass), so the slow 10–13-iteration solves do not hold the
    others up. Lanes left without a problem at the end of a chunk keep computing on their last
    state, masked out. Problems with ``skip[i]`` (unlocalizable) never enter a lane; the caller
    fills them in. A problem with NaN ranges gets Δ₀, the cost-noise extent and anchor count of
    its usable anchors, those of the whole set otherwise.
    """
    n_problems = ranges.shape[0]
    n_anchors = ranges.shape[1]
    n_chunks = (n_problems + CHUNK - 1) // CHUNK
    anchor_extent = _anchor_extent(ax, ay, az)
    # Coincident anchors: Δ₀ = 1 m (a zero Δ would stop every problem at its start; an infinite
    # one would make the cap's Δ / (det Δ) a NaN).
    diagonal = _bounding_box_diagonal(ax, ay, az) if n_anchors > 0 else 0.0
    initial_radius = TRUST_RADIUS * diagonal if diagonal > 0.0 else 1.0
    # Box corners as scalars (no loads from another array in the lane loops); ±inf without a box,
    # which makes the start clipping below a no-op.
    lo0 = low[0] if has_bounds else -np.inf
    lo1 = low[1] if has_bounds else -np.inf
    lo2 = low[2] if has_bounds else -np.inf
    hi0 = high[0] if has_bounds else np.inf
    hi1 = high[1] if has_bounds else np.inf
    hi2 = high[2] if has_bounds else np.inf
    limit = float(max_iterations)
    for chunk in prange(n_chunks):
        stop = min(n_problems, (chunk + 1) * CHUNK)
        state = np.zeros(_LSIZE)
        lane_ranges = np.zeros(n_anchors * BLOCK)
        lane_problem = np.full(BLOCK, -1, dtype=np.int64)
        upcoming = chunk * CHUNK
        active = 0
        while True:
            for j in range(BLOCK):
                i = lane_problem[j]
                if i >= 0 and state[_LSTATUS + j] != RUNNING:
                    positions[i, 0] = state[_LX + j]
                    positions[i, 1] = state[_LY + j]
                    positions[i, 2] = state[_LZ + j]
                    converged[i] = state[_LSTATUS + j] == CONVERGED
                    iterations[i] = int(state[_LCOUNT + j])
                    costs[i] = state[_LCOST + j]
                    lane_problem[j] = -1
                    active -= 1
                while upcoming < stop and skip[upcoming]:
                    upcoming += 1
                if lane_problem[j] < 0 and upcoming < stop:
                    i = upcoming
                    upcoming += 1
                    lane_problem[j] = i
                    active += 1
                    state[_LX + j] = min(max(initial[i, 0], lo0), hi0)
                    state[_LY + j] = min(max(initial[i, 1], lo1), hi1)
                    state[_LZ + j] = min(max(initial[i, 2], lo2), hi2)
                    state[_LFRESH + j] = 1.0
                    state[_LSTATUS + j] = RUNNING
                    usable = 0
                    for k in range(n_anchors):
                        lane_ranges[k * BLOCK + j] = ranges[i, k]
                        usable += ranges[i, k] == ranges[i, k]
                    if usable == n_anchors:
                        state[_LEXTENT + j] = anchor_extent
                        state[_LRADIUS + j] = initial_radius
                    else:
                        # The same functions on the usable anchors: the deleted-anchor solve's values.
                        ux, uy, uz = _usable_anchors(ax, ay, az, ranges, i)
                        masked_diagonal = _bounding_box_diagonal(ux, uy, uz)
                        state[_LEXTENT + j] = _anchor_extent(ux, uy, uz)
                        state[_LRADIUS + j] = TRUST_RADIUS * masked_diagonal if masked_diagonal > 0.0 else 1.0
                    state[_LUSABLE + j] = float(usable)
            if active == 0:
                break
            _lm_step_phase(state, lo0, lo1, lo2, hi0, hi1, hi2, has_bounds, xtol, gtol)
            _lm_evaluate_phase(state, lane_ranges, ax, ay, az)
            _lm_update_phase(state, limit)


def _run_kernel(exact_hessian, anchors, ranges, initial, bounds, max_iterations, xtol, gtol):
    n_problems = ranges.shape[0]
    skip = unlocalizable_mask(ranges, bounds)
    positions = np.empty((n_problems, 3))
    converged = np.empty(n_problems, dtype=np.bool_)
    iterations = np.empty(n_problems, dtype=np.int64)
    costs = np.empty(n_problems)
    has_bounds = bounds is not None
    box = bounds if has_bounds else np.zeros((2, 3))
    # Levenberg–Marquardt: the vectorised kernel; Gauss–Newton: the scalar one.
    kernel = _lm_kernel if exact_hessian else _gauss_newton_kernel
    kernel(
        np.ascontiguousarray(anchors[:, 0]),
        np.ascontiguousarray(anchors[:, 1]),
        np.ascontiguousarray(anchors[:, 2]),
        ranges,
        initial,
        box[0].copy(),
        box[1].copy(),
        has_bounds,
        int(max_iterations),
        float(xtol),
        float(gtol),
        skip,
        positions,
        converged,
        iterations,
        costs,
    )
    return mark_unlocalizable(LocateResult(positions, converged, iterations, costs), skip)


def levenberg_marquardt(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    *,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
    gtol: float = GTOL,
    multistart: bool = False,
) -> LocateResult:
    """Levenberg–Marquardt with the exact Hessian of the range residuals, batched and compiled.

    The model Hessian is ``JᵀJ + Σ e_k ∇²e_k`` (not ``JᵀJ``), so convergence stays quadratic
    when one coordinate is weakly observable (e.g. wall anchors in a 3 m high room), where
    Gauss–Newton slows to linear. Damping follows Nielsen: start ``μ = INITIAL_DAMPING · max
    diag H`` (1e-6); on an accepted step (actual and predicted decrease both positive) ``μ ← μ ·
    max(f, 1 − (2ρ − 1)³)``, ``ν ← 2``, with ``f = DAMPING_FLOOR`` (0.1) where ``D ≥ 0`` at the
    new point (``H = P + D·I`` with ``P`` semidefinite is then definite for any ``μ ≥ 0``) and
    Nielsen's ``f = 1/3`` elsewhere; otherwise (or when ``H + μI`` is not positive definite)
    ``μ ← μν``, ``ν ← 2ν``.

    Trust-region rule: the damped step ``s = −(H + μI)⁻¹ g`` is scaled down to max-norm ``Δ``
    when ``‖s‖∞ > Δ`` (before the box cut below; the max norm lets the kernel fold the cap into
    the solve's one division). ``Δ₀ = TRUST_RADIUS · (diagonal of the anchors' bounding box)``
    (0.1, ≈ 2 m in a 15 × 15 × 3 m room; 1 m for coincident anchors). A rejected step sets ``Δ ←
    TRUST_SHRINK · ‖s‖∞`` (¼ of its, possibly capped, length) and leaves ``μ``, ``ν`` unchanged if
    the step was capped (the length was wrong, not the damping); an accepted capped step with
    ``ρ > 0.75`` sets ``Δ ← TRUST_GROW · Δ`` (2). This stops the near-flat z curvature of wall
    anchors from producing metre-long first steps that are rejected one iteration at a time.

    Stopping rule: converged when ``max|g| ≤ gtol`` (gradient of ``½ cost`` [m]) or when the
    step is ``≤ xtol · √(1 + ‖p‖²)`` [m] (that last step is not taken); not converged after
    ``max_iterations`` iterations (rejected steps count) or when the start cost is not finite.
    Also converged after an accepted step whose predicted decrease is within the cost's rounding
    noise (``NOISE_FACTOR``; the next step would be quadratically smaller, and telling its
    decrease from noise used to take 1–3 rejected iterations). The step in the xtol test is the
    one after the trust-region cap, so repeated rejections that shrink ``Δ`` to the step
    tolerance also end the solve as converged (as growing μ did before).

    Parameters
    ----------
    anchor_positions : (K, 3) array [m]
    ranges : (M, K) array [m]
    initial : (M, 3) array [m]
        Start points (clipped into ``bounds``).
    bounds : (2, 3) array [m], optional
        Box (min corner, max corner). A step that would leave it is cut to ``STEP_BACK`` (90 %)
        of the way to the wall; from a point already at a wall the step is projected onto the box.
    max_iterations : int
    xtol : float
        Relative step tolerance (dimensionless; multiplies ``√(1 + ‖p‖²)`` [m]).
    gtol : float
        Gradient tolerance [m].
    multistart : bool
        Also start from the mirror image of the first answer across the anchors' best-fit plane
        and keep the lower cost (see ``mirror_multistart``).

    Returns
    -------
    LocateResult
        Flat ``(M,)`` diagnostics, positions ``(M, 3)`` [m].
    """
    anchors, flat, start, box = as_flat_problems(anchor_positions, ranges, initial, bounds)
    if multistart:
        return mirror_multistart(
            levenberg_marquardt, anchors, flat, start, box, max_iterations=max_iterations, xtol=xtol, gtol=gtol
        )
    return _run_kernel(True, anchors, flat, start, box, max_iterations, xtol, gtol)


def gauss_newton(
    anchor_positions: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    *,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
    gtol: float = GTOL,
    multistart: bool = False,
) -> LocateResult:
    """Plain Gauss–Newton on the range residuals with a step-halving line search.

    Each iteration solves ``JᵀJ s = −g`` and tries ``p + s, p + s/2, …`` (each kept in
    ``bounds``) until the cost decreases. Stopping rule: converged when ``max|g| ≤ gtol`` [m],
    when the full step is ``≤ xtol · √(1 + ‖p‖²)`` [m], or when halving reaches that size without a
    decrease (a rounding-level optimum); not converged after ``max_iterations`` or when ``JᵀJ`` is
    singular. Converges only linearly where a coordinate is weakly observable.

    Parameters and returns as ``levenberg_marquardt``.
    """
    anchors, flat, start, box = as_flat_problems(anchor_positions, ranges, initial, bounds)
    if multistart:
        return mirror_multistart(
            gauss_newton, anchors, flat, start, box, max_iterations=max_iterations, xtol=xtol, gtol=gtol
        )
    return _run_kernel(False, anchors, flat, start, box, max_iterations, xtol, gtol)
