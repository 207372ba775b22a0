"""Levenberg–Marquardt lane kernel: the structure-of-arrays state layout."""

from __future__ import annotations

from anchorplan.positioning._lsq_common import (
    BLOCK,
)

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
    _LPRODUCT,
) = [field * BLOCK for field in range(44)]
_LSIZE = 44 * BLOCK
"""Fields: point, cost, gradient, Hessian (with its diagonal term D), μ, ν, iterations, status,
fresh (just loaded, to be evaluated), trial point, the step phase's flags (H + μI definite,
gradient converged, step below xtol) and predicted decrease, the trial evaluation, then the
trust radius Δ, whether the step was cut to Δ and the (cut) step length; last the problem's
own anchor constants, from its usable (unmasked) anchors only: largest ‖a_k‖ [m] (cost noise),
Δ₀ [m] and the number of usable anchors (so a masked solve is the solve with those anchors
deleted); and the Cauchy loss's running product of ``1 + z_k``."""
CAUCHY_FOLD = 16
"""Cauchy loss: anchors whose factors ``1 + z_k`` are multiplied before one logarithm is taken."""
