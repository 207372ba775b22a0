"""Levenberg–Marquardt lane kernel: the evaluate phase, plain and under a robust loss.

Cost, gradient and Hessian at every lane's trial point, anchors outside, lanes inside (see
``_lm_layout``); a NaN range masks its anchor for that lane.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from anchorplan.positioning._lm_layout import (
    CAUCHY_FOLD,
    _LM00,
    _LM01,
    _LM02,
    _LM11,
    _LM12,
    _LM22,
    _LN0,
    _LN1,
    _LN2,
    _LNC,
    _LND,
    _LPRODUCT,
    _LTX,
    _LTY,
    _LTZ,
)
from anchorplan.positioning._lsq_common import (
    BLOCK,
    CAUCHY,
    FASTMATH,
    HUBER,
    SOFT_L1,
)

CACHE_E, CACHE_UX, CACHE_UY, CACHE_UZ = range(4)
"""Fields per anchor of ``_lm_evaluate_phase``'s cache: residual e [m] and unit vector δ/d [-]."""


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _robust_terms(e, loss, f_scale):
    """Cost term, weight and curvature weight of one residual e [m] under a robust loss, C = f_scale [m].

    With ``z = e²/C²`` and scipy's ρ (``least_squares(loss=..., f_scale=C)``): the cost term is
    ``C² ρ(z)`` [m²], the weight ``ρ'(z)`` [-] (``½ Σ C² ρ(z_k)`` has the gradient
    ``Σ ρ'(z_k) e_k ∇e_k``) and the curvature weight ``α = max(ρ' + 2zρ'', 0)`` [-] (its Hessian is
    ``Σ α_k ∇e_k ∇e_kᵀ + ρ'_k e_k ∇²e_k``, α clipped at 0 as scipy does). Huber: ``ρ = z`` for
    ``|e| ≤ C``, else ``2√z − 1``; ``ρ' = min(1, C/|e|)``, ``α`` = 1 inside, 0 beyond (``√z = |e|/C``:
    no square root). Soft-L1: ``ρ = 2(√(1 + z) − 1)``, ``ρ' = 1/√(1 + z)``, ``α = ρ'³``. Cauchy:
    ``ρ = ln(1 + z)``, ``ρ' = 1/(1 + z)``, ``α = max(1 − z, 0) ρ'²``; the term returned is z: the
    lanes accumulate ``Π (1 + z_k) − 1`` and take one ``log1p`` per group of anchors (a logarithm
    per residual would not vectorise). Soft-L1's ``√(1 + z) − 1`` is evaluated as
    ``z / (√(1 + z) + 1)``, and the product without its leading 1, so that a large C (tiny z)
    loses no digits to cancellation.
    """
    c2 = f_scale * f_scale
    if loss == HUBER:
        magnitude = abs(e)
        inside = magnitude <= f_scale
        term = e * e if inside else 2.0 * f_scale * magnitude - c2
        return term, (1.0 if inside else f_scale / magnitude), (1.0 if inside else 0.0)
    z = e * e * (1.0 / c2)
    t = 1.0 + z
    if loss == SOFT_L1:
        root = np.sqrt(t)
        weight = 1.0 / root
        return 2.0 * c2 * z / (root + 1.0), weight, weight * weight * weight
    weight = 1.0 / t
    rise = 1.0 - z
    return z, weight, (rise if rise > 0.0 else 0.0) * weight * weight


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _fold_cauchy_products(state, c2):
    """Cauchy lanes: add ``C² ln(Π (1 + z_k))`` of the anchors since the last fold to the cost; restart.

    ``_LPRODUCT`` holds ``P = Π (1 + z_k) − 1``, updated as ``P ← P + z + P z``."""
    for j in range(BLOCK):
        state[_LNC + j] += c2 * np.log1p(state[_LPRODUCT + j])
        state[_LPRODUCT + j] = 0.0


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _lm_evaluate_phase(state, lane_ranges, ax, ay, az, keep, cache):
    """Per lane: cost, gradient and exact Hessian at the trial point (``_evaluate``, anchors in order).

    Anchors outside, lanes inside: each anchor's terms are added to all lanes' sums with vector
    instructions (the per-anchor sqrt and division dominate the solve). ``lane_ranges[k·BLOCK + j]``
    holds lane j's range to anchor k; a NaN there masks anchor k for lane j: its residual e and
    weight w are selected to 0, so every sum gets + 0.0 (exact) and equals the sum without it.
    With ``keep`` (a constant at the call site: the lane kernel passes False and no store is
    compiled) each residual and unit vector ``δ_k / d_k`` (0 for a masked anchor) is also stored,
    at ``cache[(4k + CACHE_E … CACHE_UZ)·BLOCK + j]``, for ``_reject``'s scores at the same point.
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
            if keep:
                cached = 4 * row
                cache[cached + CACHE_E * BLOCK + j] = e
                cache[cached + CACHE_UX * BLOCK + j] = dx * inv_d if usable else 0.0
                cache[cached + CACHE_UY * BLOCK + j] = dy * inv_d if usable else 0.0
                cache[cached + CACHE_UZ * BLOCK + j] = dz * inv_d if usable else 0.0


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _lm_robust_evaluate_phase(state, lane_ranges, ax, ay, az, loss, f_scale):
    """``_lm_evaluate_phase`` under a robust loss (``HUBER``, ``SOFT_L1`` or ``CAUCHY``; C = f_scale [m]).

    Per residual (``_robust_terms``): gradient term ``ρ'_k e_k δ_k / d_k``; Hessian
    ``H = P + D·I`` with ``D = Σ ρ'_k e_k / d_k`` and ``P = Σ c_k δ_k δ_kᵀ``,
    ``c_k = max(α_k d_k − ρ'_k e_k, 0) / d_k³`` (the exact coefficient, ``(1/d² − e/d³)`` → ``r/d³``
    for the linear loss, clipped at 0 so that P stays semidefinite and the update phase's rules
    hold unchanged). The cost is the robust ``Σ C² ρ(z_k)`` [m²]. Masked anchors as there.
    """
    c2 = f_scale * f_scale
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
        state[_LPRODUCT + j] = 0.0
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
            term, weight, curvature = _robust_terms(e, loss, f_scale)
            if loss == CAUCHY:
                product = state[_LPRODUCT + j]
                state[_LPRODUCT + j] = product + term + product * term
            else:
                state[_LNC + j] += term
            s = weight * e * inv_d
            c = curvature * d - weight * e
            w = (c if c > 0.0 else 0.0) * inv_d * inv_d * inv_d
            state[_LN0 + j] += s * dx
            state[_LN1 + j] += s * dy
            state[_LN2 + j] += s * dz
            w = w if usable else 0.0
            state[_LND + j] += s
            state[_LM00 + j] += w * dx * dx
            state[_LM01 + j] += w * dx * dy
            state[_LM02 + j] += w * dx * dz
            state[_LM11 + j] += w * dy * dy
            state[_LM12 + j] += w * dy * dz
            state[_LM22 + j] += w * dz * dz
        # Each factor 1 + z is at most ~1e10 (a 100 m residual over C = 1 mm): 16 cannot overflow.
        if loss == CAUCHY and (k % CAUCHY_FOLD == CAUCHY_FOLD - 1 or k == ax.shape[0] - 1):
            _fold_cauchy_products(state, c2)
