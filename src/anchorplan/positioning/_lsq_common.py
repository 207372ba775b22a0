"""Shared constants and anchor helpers of the least-squares kernels (``_gauss_newton``, ``_lm_lanes``).

Kernel symbols (per problem): ``p`` position [m]; ``a_k`` anchor; ``δ_k = p − a_k``;
``d_k = ‖δ_k‖``; ``e_k = d_k − r_k`` residual [m]; ``C = Σ e_k²`` cost [m²]. Internally the
objective is ``½ C`` so that ``g = Σ e_k δ_k / d_k`` is its gradient [m] and
``H = Σ (r_k / d_k³) δ_k δ_kᵀ + (Σ e_k / d_k) I`` its exact Hessian (= ``JᵀJ + Σ e_k ∇²e_k``);
Gauss–Newton keeps only ``JᵀJ = Σ δ_k δ_kᵀ / d_k²``. ``μ`` is the Levenberg–Marquardt damping,
``ν`` Nielsen's growth factor, ``ρ`` the gain ratio (actual over predicted decrease).
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
LINEAR = 0
HUBER = 1
SOFT_L1 = 2
CAUCHY = 3
"""Loss codes of the Levenberg–Marquardt lane kernel (scipy's ``loss`` names, ``"linear"`` = plain LS)."""
LOSS_CODES = {"linear": LINEAR, "huber": HUBER, "soft_l1": SOFT_L1, "cauchy": CAUCHY}


@njit(cache=True)
def bounding_box_diagonal(ax, ay, az):
    """Length of the diagonal of the anchors' axis-aligned bounding box [m] (sets Δ₀)."""
    return np.sqrt((ax.max() - ax.min()) ** 2 + (ay.max() - ay.min()) ** 2 + (az.max() - az.min()) ** 2)


@njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def largest_norm(ax, ay, az):
    """Largest ‖a_k‖ [m] (the cost-noise length scale)."""
    extent = 0.0
    for k in range(ax.shape[0]):
        extent = max(extent, np.sqrt(ax[k] * ax[k] + ay[k] * ay[k] + az[k] * az[k]))
    return extent


@njit(cache=True)
def usable_anchors(ax, ay, az, ranges, i):
    """Coordinates of the anchors whose range in problem i is not NaN (in index order) [m]."""
    usable = np.empty(ax.shape[0], dtype=np.bool_)
    for k in range(ax.shape[0]):
        usable[k] = ranges[i, k] == ranges[i, k]
    return ax[usable], ay[usable], az[usable]
