"""Levenberg–Marquardt lane kernel: the evaluate phase, plain and under a robust loss.

Cost, gradient and Hessian at every lane's trial point, anchors outside, lanes inside (see
``_lm_layout``); a NaN range masks its anchor for that lane.
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.extending import intrinsic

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


@intrinsic
def _fma(typingctx, a, b, c):
    """``a·b + c`` rounded once (``llvm.fma``), where the code is compiled without contraction."""
    signature = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, arguments):
        return builder.fma(*arguments)

    return signature, codegen


def _double(hex_bits: str) -> float:
    return float(np.frombuffer(bytes.fromhex(hex_bits)[::-1], dtype=np.float64)[0])


# fdlibm's log1p (glibc's sysdeps/ieee754/dbl-64/s_log1p.c): ln 2 in two parts and the
# coefficients Lp1 … Lp7 of its minimax polynomial in s² (s = f / (2 + f)), bit patterns as there.
_LN2_HI, _LN2_LO = _double("3fe62e42fee00000"), _double("3dea39ef35793c76")
_LP1, _LP2, _LP3, _LP4, _LP5, _LP6, _LP7 = (
    _double(bits) for bits in ("3fe5555555555593", "3fd999999997fa04", "3fd2492494229359", "3fcc71c51d8e78af",
                               "3fc7466496cb03de", "3fc39a09d078c69f", "3fc2f112df3e5244")
)
_TWO_THIRDS = _double("3fe5555555555555")
_REDUCE_ABOVE = _double("3fda827a00000000")
"""x ≥ this (high word 0x3FDA827A, ≈ 0.41421): 1 + x is reduced to 2^k · u, u ∈ [√2/2, √2)."""
_HALVE_ABOVE = _double("3ff6a09e00000000")
"""A mantissa m ∈ [1, 2) at or above this (top 20 bits ≥ 0x6a09e, ≈ √2) is halved, k + 1."""
_FLAT_BELOW = _double("3ff0000100000000")
"""m below this (its top 20 bits zero): |f| < 2⁻²⁰, where fdlibm takes a shorter polynomial."""
_FLAT_ABOVE = _double("3fffffd000000000")
"""Halved m at or above this before halving (top 20 bits ≥ 0xffffd): the same short polynomial."""


@njit(cache=True, error_model="numpy")
def _log1p_lanes(state, field):
    """``state[field + j] ← log1p(state[field + j])`` for the ``BLOCK`` lanes, x ≥ 0 or NaN, vectorised.

    The scalar ``np.log1p`` is a libm call per lane (a quarter of a Cauchy solve at K = 4). This is
    fdlibm's algorithm — ``1 + x = 2^k (1 + f)``, ``log1p(x) = k ln 2 + c + 2s + 2s³/3 + …`` with
    ``s = f/(2 + f)`` and the rounding correction c of ``1 + x`` — with its branches as selects and
    its exponent and mantissa taken by exact power-of-two scaling instead of bit fields, and each
    multiply-add that glibc 2.36's FMA build (``__log1p_fma``) fuses written as ``_fma``: its
    results are the same bits (checked on 7 million x around every branch boundary,
    ``tests/positioning/test_robust_solvers.py``). Compiled without contraction so that no other
    multiply-add is fused. Negative x (never a product of factors 1 + z ≥ 1) is not handled.
    """
    for j in range(BLOCK):
        x = state[field + j]
        # 1 + x = 2^k m, m ∈ [1, 2): ten exact scalings by 2^-b (u < 2^1024).
        below = x < 9007199254740992.0
        u = 1.0 + x if below else x
        m = u
        k = 0.0
        big = m >= 1.3407807929942597e+154
        m = m * 7.458340731200207e-155 if big else m
        k = k + 512.0 if big else k
        big = m >= 1.157920892373162e+77
        m = m * 8.636168555094445e-78 if big else m
        k = k + 256.0 if big else k
        big = m >= 3.402823669209385e+38
        m = m * 2.938735877055719e-39 if big else m
        k = k + 128.0 if big else k
        big = m >= 1.8446744073709552e+19
        m = m * 5.421010862427522e-20 if big else m
        k = k + 64.0 if big else k
        big = m >= 4294967296.0
        m = m * 2.3283064365386963e-10 if big else m
        k = k + 32.0 if big else k
        big = m >= 65536.0
        m = m * 1.52587890625e-05 if big else m
        k = k + 16.0 if big else k
        big = m >= 256.0
        m = m * 0.00390625 if big else m
        k = k + 8.0 if big else k
        big = m >= 16.0
        m = m * 0.0625 if big else m
        k = k + 4.0 if big else k
        big = m >= 4.0
        m = m * 0.25 if big else m
        k = k + 2.0 if big else k
        big = m >= 2.0
        m = m * 0.5 if big else m
        k = k + 1.0 if big else k
        correction = (1.0 - (u - x) if k > 0.0 else x - (u - 1.0)) / u
        c = correction if below else 0.0
        halve = m >= _HALVE_ABOVE
        flat = m >= _FLAT_ABOVE if halve else m < _FLAT_BELOW
        k = k + 1.0 if halve else k
        m = m * 0.5 if halve else m
        reduced = x >= _REDUCE_ABOVE
        f = m - 1.0 if reduced else x
        hfsq = (0.5 * f) * f
        s = f / (2.0 + f)
        z = s * s
        z2 = z * z
        z4 = z2 * z2
        z6 = z2 * z4
        r = _fma(z6, _fma(z, _LP7, _LP6), _fma(z4, _fma(z, _LP5, _LP4), _fma(z, _LP1, z2 * _fma(z, _LP3, _LP2))))
        t = (r + hfsq) * s
        klo = _fma(k, _LN2_LO, c)
        long_form = _fma(k, _LN2_HI, -((hfsq - (t + klo)) - f))
        short_form = _fma(k, _LN2_HI, -((_fma(-f, _TWO_THIRDS, 1.0) * hfsq - klo) - f))
        exact = _fma(k, _LN2_HI, klo)
        result = ((exact if f == 0.0 else short_form) if flat else long_form) if reduced else x - (hfsq - t)
        # |x| < 2⁻²⁹: x − x²/2 (x itself below 2⁻⁵⁴); inf and NaN: x + x.
        small = _fma(-(x * x), 0.5, x) if x >= 5.551115123125783e-17 else x
        result = result if x >= 1.862645149230957e-09 else small
        state[field + j] = result if x - x == 0.0 else x + x


@njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _fold_cauchy_products(state, c2):
    """Cauchy lanes: add ``C² ln(Π (1 + z_k))`` of the anchors since the last fold to the cost; restart.

    ``_LPRODUCT`` holds ``P = Π (1 + z_k) − 1``, updated as ``P ← P + z + P z``."""
    _log1p_lanes(state, _LPRODUCT)
    for j in range(BLOCK):
        state[_LNC + j] += c2 * state[_LPRODUCT + j]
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
