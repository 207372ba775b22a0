"""Levenberg–Marquardt on the range residuals: the structure-of-arrays lane kernel.

``_lm_kernel`` advances ``BLOCK`` problems at once, one per SIMD lane, in three vectorised phases
(step and update here, evaluate in ``_lm_evaluate``; state layout in ``_lm_layout``; a problem's
load into a lane and store back in ``_lm_lane_io``; symbols in ``_lsq_common``). A NaN range
masks its anchor; a loss code selects the robust evaluate phase.
"""

# ruff: noqa: FURB136 (the lane loops spell min/max as explicit selects, see _lm_layout)
from __future__ import annotations

import numpy as np
from numba import njit, prange

from anchorplan.positioning._lm_evaluate import _lm_evaluate_phase, _lm_robust_evaluate_phase
from anchorplan.positioning._lm_layout import (
    _LCAPPED,
    _LCOST,
    _LCOUNT,
    _LDELTA,
    _LDIAG,
    _LEXTENT,
    _LFRESH,
    _LG0,
    _LG1,
    _LG2,
    _LGCONV,
    _LH00,
    _LH01,
    _LH02,
    _LH11,
    _LH12,
    _LH22,
    _LLENGTH,
    _LM00,
    _LM01,
    _LM02,
    _LM11,
    _LM12,
    _LM22,
    _LMU,
    _LN0,
    _LN1,
    _LN2,
    _LNC,
    _LND,
    _LNU,
    _LOK,
    _LPREDICTED,
    _LRADIUS,
    _LSIZE,
    _LSMALL,
    _LSTATUS,
    _LTX,
    _LTY,
    _LTZ,
    _LUSABLE,
    _LX,
    _LY,
    _LZ,
)
from anchorplan.positioning._lsq_common import (
    BLOCK,
    CAUCHY,
    CHUNK,
    CONVERGED,
    DAMPING_FLOOR,
    FASTMATH,
    HUBER,
    INITIAL_DAMPING,
    LINEAR,
    NOISE_FACTOR,
    RUNNING,
    SOFT_L1,
    STEP_BACK,
    STOPPED,
    TRUST_GROW,
    TRUST_SHRINK,
)
from anchorplan.positioning._lm_lane_io import _kernel_constants, _load_lane, _store_lane
from anchorplan.positioning._mask import usable_count, write_unlocalizable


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
    loss,
    f_scale,
    min_usable,
    positions,
    converged,
    iterations,
    costs,
    unlocalizable,
):
    """Levenberg–Marquardt on ``BLOCK`` problems at a time per thread, one per lane.

    Each pass runs the three vectorised phases on all lanes; then, in scalar code, every lane whose
    problem has stopped writes its answer and takes the next problem of the chunk (a "fresh" lane,
    evaluated at its start by the next pass), so the slow 10–13-iteration solves do not hold the
    others up. Lanes left without a problem at the end of a chunk keep computing on their last
    state, masked out. Problems with fewer than ``min_usable`` non-NaN ranges never enter a lane:
    they are written as unlocalizable (``write_unlocalizable``). A problem with NaN ranges gets Δ₀, the cost-noise extent and anchor count of
    its usable anchors, those of the whole set otherwise.
    """
    n_problems = ranges.shape[0]
    n_anchors = ranges.shape[1]
    n_chunks = (n_problems + CHUNK - 1) // CHUNK
    anchor_extent, initial_radius, lo0, lo1, lo2, hi0, hi1, hi2 = _kernel_constants(ax, ay, az, low, high, has_bounds)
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
                    _store_lane(state, j, i, positions, converged, iterations, costs)
                    lane_problem[j] = -1
                    active -= 1
                while upcoming < stop and usable_count(ranges, upcoming) < min_usable:
                    write_unlocalizable(upcoming, positions, converged, iterations, costs, unlocalizable)
                    upcoming += 1
                if lane_problem[j] < 0 and upcoming < stop:
                    lane_problem[j] = upcoming
                    active += 1
                    _load_lane(state, lane_ranges, j, upcoming, ranges, initial, ax, ay, az, lo0, lo1, lo2, hi0, hi1,
                               hi2, anchor_extent, initial_radius)
                    upcoming += 1
            if active == 0:
                break
            _lm_step_phase(state, lo0, lo1, lo2, hi0, hi1, hi2, has_bounds, xtol, gtol)
            # One call site per loss, each with its code as a constant: the inlined phase is then
            # specialised to that loss (a loss read at run time inside the lane loops cost the
            # robust solves a third of their speed; same arithmetic, same answers).
            if loss == LINEAR:
                _lm_evaluate_phase(state, lane_ranges, ax, ay, az, False, state)
            elif loss == HUBER:
                _lm_robust_evaluate_phase(state, lane_ranges, ax, ay, az, HUBER, f_scale)
            elif loss == SOFT_L1:
                _lm_robust_evaluate_phase(state, lane_ranges, ax, ay, az, SOFT_L1, f_scale)
            else:
                _lm_robust_evaluate_phase(state, lane_ranges, ax, ay, az, CAUCHY, f_scale)
            _lm_update_phase(state, limit)
