"""Compiled χ₃ statistics of the screen: F_χ₃ by table, and ‖e‖ of a biased normal e = b + L z.

The formulas are in :mod:`anchorplan.placement._screen`; the kernel of
:mod:`anchorplan.placement._kernel` calls these per tile of tag points.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from numba import njit

#: F_χ₃ table: cells on [0, CDF_END]; 1 − F_χ₃(9) < 1e-17, so the table ends there.
CDF_CELLS = 2048
CDF_END = 9.0

#: E[r] for r ~ χ₃ [-]: the mean norm of a standard 3-D normal, √(8/π).
MEAN_CHI3 = math.sqrt(8.0 / math.pi)
_SQRT_2_OVER_PI = math.sqrt(2.0 / math.pi)


@cache
def chi3_table() -> np.ndarray:
    """Cubic Hermite table of F_χ₃ on [0, CDF_END]: rows x, F_χ₃(x) = erf(x/√2) − √(2/π) x e^{-x²/2}, density."""
    from scipy.special import erf

    x = np.linspace(0.0, CDF_END, CDF_CELLS + 1)
    cdf = erf(x / math.sqrt(2.0)) - _SQRT_2_OVER_PI * x * np.exp(-0.5 * x * x)
    pdf = _SQRT_2_OVER_PI * x * x * np.exp(-0.5 * x * x)
    table = np.ascontiguousarray(np.stack([x, cdf, pdf]))
    table.setflags(write=False)
    return table


@njit(cache=True, inline="always")
def chi3_cdf(x, table):
    """F_χ₃(x) [-] interpolated in ``table`` (:func:`chi3_table`)."""
    # Cubic Hermite interpolation with exact slopes (error < 1e-11), branch-free so that loops
    # over tag points vectorise (gathers), where erf and exp would be scalar library calls.
    # Past the table's end F_χ₃ is 1 to double precision, as is its last node.
    n_cells = table.shape[1] - 1
    s = min(max(x, 0.0), CDF_END) * (n_cells / CDF_END)
    i = min(int(s), n_cells - 1)
    u = s - i
    u2 = u * u
    u3 = u2 * u
    h = CDF_END / n_cells
    return ((2.0 * u3 - 3.0 * u2 + 1.0) * table[1, i] + (u3 - 2.0 * u2 + u) * h * table[2, i]
            + (3.0 * u2 - 2.0 * u3) * table[1, i + 1] + (u3 - u2) * h * table[2, i + 1])


@njit(cache=True)
def biased_tags(cov, acc, selected, dirs, dirs_w, radii, radii_w, thresholds, table, scratch, tm, tf):
    """E‖e‖ and P(‖e‖ ≤ ε) of e = b + L z along the rays of the full sphere rule, for the tags
    ``selected`` of a tile (their results replace tm, tf).

    b = C g and L (C = L Lᵀ) per tag first; then direction by direction, the tags innermost so
    that the loops vectorise (each tag's sums still run over directions and radii in order).
    """
    n = selected.size
    n_th = thresholds.size
    b0, b1, b2, bb = scratch[0], scratch[1], scratch[2], scratch[3]
    l00, l10, l20, l11, l21, l22 = scratch[4], scratch[5], scratch[6], scratch[7], scratch[8], scratch[9]
    aa, be, mean = scratch[10], scratch[11], scratch[12]
    for s in range(n):
        t = selected[s]
        c00, c11, c22, c01, c02, c12 = cov[0, t], cov[1, t], cov[2, t], cov[3, t], cov[4, t], cov[5, t]
        g0, g1, g2 = acc[6, t], acc[7, t], acc[8, t]
        b0[s] = c00 * g0 + c01 * g1 + c02 * g2
        b1[s] = c01 * g0 + c11 * g1 + c12 * g2
        b2[s] = c02 * g0 + c12 * g1 + c22 * g2
        # Cholesky factor L of C; the floors guard rounding in a near-singular C.
        l00[s] = math.sqrt(c00)
        l10[s] = c01 / l00[s]
        l20[s] = c02 / l00[s]
        l11[s] = math.sqrt(max(c11 - l10[s] * l10[s], 1e-300))
        l21[s] = (c12 - l20[s] * l10[s]) / l11[s]
        l22[s] = math.sqrt(max(c22 - l20[s] * l20[s] - l21[s] * l21[s], 1e-300))
        bb[s] = b0[s] * b0[s] + b1[s] * b1[s] + b2[s] * b2[s]
        mean[s] = 0.0
        for j in range(n_th):
            scratch[16 + j, s] = 0.0
    for m in range(dirs.shape[0]):
        x, y, z = dirs[m, 0], dirs[m, 1], dirs[m, 2]
        wm = dirs_w[m]
        for s in range(n):
            w0 = l00[s] * x
            w1 = l10[s] * x + l11[s] * y
            w2 = l20[s] * x + l21[s] * y + l22[s] * z
            aa[s] = w0 * w0 + w1 * w1 + w2 * w2
            be[s] = b0[s] * w0 + b1[s] * w1 + b2[s] * w2
        for i in range(radii.size):
            r = radii[i]
            for s in range(n):
                mean[s] += wm * radii_w[i] * math.sqrt(max(aa[s] * r * r + 2.0 * be[s] * r + bb[s], 0.0))
        for j in range(n_th):
            level2 = thresholds[j] * thresholds[j]
            for s in range(n):
                # ‖b + r w‖² ≤ ε² ⇔ aa r² + 2 be r + bb − ε² ≤ 0: r between the two roots.
                disc = be[s] * be[s] - aa[s] * (bb[s] - level2)
                if disc > 0.0:
                    root = math.sqrt(disc)
                    r_hi = (-be[s] + root) / aa[s]
                    if r_hi > 0.0:
                        r_lo = max((-be[s] - root) / aa[s], 0.0)
                        scratch[16 + j, s] += wm * (chi3_cdf(r_hi, table) - chi3_cdf(r_lo, table))
    for s in range(n):
        t = selected[s]
        tm[t] = mean[s]
        for j in range(n_th):
            tf[j, t] = scratch[16 + j, s]
