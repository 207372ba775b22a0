"""Compiled kernel of the screen: sum pair terms per placement, invert, integrate ‖e‖.

The formulas are in :mod:`anchorplan.placement._screen`; this module only makes them fast.
Placements are processed in blocks (one scratch allocation each, blocks in parallel) and tag
points in tiles, so that the pair terms of one tile for every candidate anchor stay in the
core's L2 cache while a block of placements reads them.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
from numba import njit, prange

#: J entries xx, yy, zz, xy, xz, yz [1/m²], then the bias information u β / v: x, y, z [1/m].
PAIR_FIELDS = 9
#: F_χ₃ table: cells on [0, CDF_END]; 1 − F_χ₃(9) < 1e-17, so the table ends there.
CDF_CELLS = 2048
CDF_END = 9.0
#: Most placements per block (small batches use smaller blocks to keep every thread busy),
#: tag points per tile.
BLOCK = 64
TILE = 48

#: Usable ranges a 3-D solve needs: a tag with fewer in a placement is a failed localization.
MIN_USABLE = 4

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
def _chi3_cdf(x, table):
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
def _plane(points, index_row):
    """Smallest eigenvalue of the anchors' scatter matrix and its unit eigenvector (the normal)."""
    n = index_row.size
    cx = cy = cz = 0.0
    for k in range(n):
        a = index_row[k]
        cx += points[a, 0]
        cy += points[a, 1]
        cz += points[a, 2]
    cx /= n
    cy /= n
    cz /= n
    s00 = s11 = s22 = s01 = s02 = s12 = 0.0
    for k in range(n):
        a = index_row[k]
        dx, dy, dz = points[a, 0] - cx, points[a, 1] - cy, points[a, 2] - cz
        s00 += dx * dx
        s11 += dy * dy
        s22 += dz * dz
        s01 += dx * dy
        s02 += dx * dz
        s12 += dy * dz
    # Closed-form eigenvalues of a symmetric 3×3 matrix (Smith 1961).
    q = (s00 + s11 + s22) / 3.0
    p1 = s01 * s01 + s02 * s02 + s12 * s12
    p2 = (s00 - q) ** 2 + (s11 - q) ** 2 + (s22 - q) ** 2 + 2.0 * p1
    if p2 <= 1e-300:
        return 0.0 if q <= 0.0 else q, 0.0, 0.0, 1.0, cx, cy, cz
    p = math.sqrt(p2 / 6.0)
    b00, b11, b22 = (s00 - q) / p, (s11 - q) / p, (s22 - q) / p
    b01, b02, b12 = s01 / p, s02 / p, s12 / p
    r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02))
    r = min(1.0, max(-1.0, r))
    phi = math.acos(r) / 3.0
    smallest = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    # The eigenvector is orthogonal to the rows of S − λI: the largest cross product of two rows.
    r0 = (s00 - smallest, s01, s02)
    r1 = (s01, s11 - smallest, s12)
    r2 = (s02, s12, s22 - smallest)
    best = -1.0
    nx = ny = 0.0
    nz = 1.0
    for u, v in ((r0, r1), (r0, r2), (r1, r2)):
        x = u[1] * v[2] - u[2] * v[1]
        y = u[2] * v[0] - u[0] * v[2]
        z = u[0] * v[1] - u[1] * v[0]
        norm = x * x + y * y + z * z
        if norm > best:
            best, nx, ny, nz = norm, x, y, z
    if best <= 1e-300:
        # A double smallest eigenvalue (collinear anchors): any plane through the line.
        row = r0 if abs(r0[0]) + abs(r0[1]) + abs(r0[2]) > 0 else (r1 if abs(r1[0]) + abs(r1[1]) + abs(r1[2]) > 0 else r2)
        nx, ny, nz = row[1] - row[2], row[2] - row[0], row[0] - row[1]
        if abs(nx) + abs(ny) + abs(nz) == 0.0:
            nx, ny, nz = 0.0, -row[2], row[1]
        best = nx * nx + ny * ny + nz * nz
    scale = 1.0 / math.sqrt(best)
    nx, ny, nz = nx * scale, ny * scale, nz * scale
    # The Rayleigh quotient nᵀSn is accurate to second order in the normal's error, where the
    # closed-form eigenvalue loses digits to cancellation for thin sets.
    rayleigh = (s00 * nx * nx + s11 * ny * ny + s22 * nz * nz
                + 2.0 * (s01 * nx * ny + s02 * nx * nz + s12 * ny * nz))
    return max(rayleigh, 0.0), nx, ny, nz, cx, cy, cz


@njit(cache=True, inline="always")
def _may_be_flat(points, index_row, tolerance):
    """False when the anchors' smallest principal variance λ₁ surely exceeds tolerance² (cheap).

    With λ₁ ≤ λ₂ ≤ λ₃ of the scatter S (eigenvalues n times the variances), λ₂λ₃ ≤ (tr S/2)², so
    det S > n tolerance² (tr S/2)² ⇒ λ₁ > n tolerance²: not coplanar, no eigen-solve needed.
    """
    n = index_row.size
    cx = cy = cz = 0.0
    for k in range(n):
        a = index_row[k]
        cx += points[a, 0]
        cy += points[a, 1]
        cz += points[a, 2]
    cx /= n
    cy /= n
    cz /= n
    s00 = s11 = s22 = s01 = s02 = s12 = 0.0
    for k in range(n):
        a = index_row[k]
        dx, dy, dz = points[a, 0] - cx, points[a, 1] - cy, points[a, 2] - cz
        s00 += dx * dx
        s11 += dy * dy
        s22 += dz * dz
        s01 += dx * dy
        s02 += dx * dz
        s12 += dy * dz
    det = s00 * (s11 * s22 - s12 * s12) - s01 * (s01 * s22 - s12 * s02) + s02 * (s01 * s12 - s11 * s02)
    half_trace = 0.5 * (s00 + s11 + s22)
    # 1e-9 of the bound's scale absorbs the rounding of det for exactly flat sets.
    return det <= n * tolerance * tolerance * half_trace * half_trace + 1e-9 * half_trace**3


@njit(cache=True)
def _screen_block(terms, points, on_counts, index_sets, start, stop, tags, delta, ill_trace, tolerance,
                  half_dirs, half_w, frac_dirs, frac_w, dirs, dirs_w, radii, radii_w, thresholds,
                  has_bias, table, mean, frac, logdet, n_ill, n_on, coplanar, planarity, tag_mean, per_tag,
                  usable, has_mask, n_fail, device_bias, bounds, has_bounds):
    # has_mask: pairs may be lost (usable[a, t] = 0); a tag with fewer than MIN_USABLE usable
    # anchors fails (no error, no F, the prior's log-det), and a tag that keeps only some of the
    # anchors is checked for the mirror ambiguity of its own anchors' plane. Without a mask
    # these branches are skipped and the arithmetic is the unmasked screen's. has_bias: some pair
    # has a bias (the g terms are needed); device_bias: every pair has (the device's affine bias).
    n_k = index_sets.shape[1]
    n_t = tags.shape[0]
    n_th = thresholds.size
    n_fields = PAIR_FIELDS if has_bias else 6  # without a bias the g terms are zero
    n_p = stop - start
    normal = np.empty((n_p, 3))
    origin = np.empty((n_p, 3))
    for i in range(n_p):
        p = start + i
        smallest, nx, ny, nz, cx, cy, cz = _plane(points, index_sets[p])
        planarity[p] = math.sqrt(smallest / n_k)
        coplanar[p] = planarity[p] <= tolerance
        normal[i, 0], normal[i, 1], normal[i, 2] = nx, ny, nz
        origin[i, 0], origin[i, 1], origin[i, 2] = cx, cy, cz
        mean[p] = 0.0
        logdet[p] = 0.0
        n_ill[p] = 0
        on = 0
        for k in range(n_k):
            on += on_counts[index_sets[p, k]]
        n_on[p] = on
        n_fail[p] = 0
        for j in range(n_th):
            frac[p, j] = 0.0
    acc = np.empty((PAIR_FIELDS, TILE))
    cov = np.empty((6, TILE))
    det = np.empty(TILE)
    tm = np.empty(TILE)
    inv_s = np.empty(TILE)
    tf = np.empty((n_th, TILE))
    count = np.empty(TILE)
    failed = np.zeros(TILE, np.bool_)
    subset = np.empty(n_k, np.int64)
    prior_det = delta * delta * delta
    selected = np.empty(TILE, np.int64)
    scratch = np.empty((16 + n_th, TILE))
    for t0 in range(0, n_t, TILE):
        nt = min(TILE, n_t - t0)
        for i in range(n_p):
            p = start + i
            acc[:n_fields, :nt] = 0.0
            if has_mask:
                count[:nt] = 0.0
            for k in range(n_k):
                a = index_sets[p, k]
                for f in range(n_fields):
                    for t in range(nt):
                        acc[f, t] += terms[a, f, t0 + t]
                if has_mask:
                    for t in range(nt):
                        count[t] += usable[a, t0 + t]
            for t in range(nt):
                a00 = acc[0, t] + delta
                a11 = acc[1, t] + delta
                a22 = acc[2, t] + delta
                a01 = acc[3, t]
                a02 = acc[4, t]
                a12 = acc[5, t]
                m00 = a11 * a22 - a12 * a12
                m01 = a02 * a12 - a01 * a22
                m02 = a01 * a12 - a02 * a11
                m11 = a00 * a22 - a02 * a02
                m12 = a01 * a02 - a00 * a12
                m22 = a00 * a11 - a01 * a01
                d = a00 * m00 + a01 * m01 + a02 * m02
                inv = 1.0 / d
                det[t] = d
                cov[0, t] = m00 * inv
                cov[1, t] = m11 * inv
                cov[2, t] = m22 * inv
                cov[3, t] = m01 * inv
                cov[4, t] = m02 * inv
                cov[5, t] = m12 * inv
            if has_mask:
                for t in range(nt):
                    failed[t] = count[t] < MIN_USABLE - 0.5
                    if failed[t]:
                        det[t] = prior_det  # the tag knows only the prior
            # Σ log det as the log of running products: a few logs per tile, not one per tag point.
            product = 1.0
            ill = 0
            for t in range(nt):
                product *= det[t]
                if product > 1e150 or product < 1e-150:
                    logdet[p] += math.log(product)
                    product = 1.0
                if cov[0, t] + cov[1, t] + cov[2, t] > ill_trace and not failed[t]:
                    ill += 1
            logdet[p] += math.log(product)
            n_ill[p] += ill
            tm[:nt] = 0.0
            tf[:, :nt] = 0.0
            if not device_bias:
                # Zero mean: the statistics depend on ωᵀCω only, an even function of ω.
                for m in range(half_dirs.shape[0]):
                    x, y, z = half_dirs[m, 0], half_dirs[m, 1], half_dirs[m, 2]
                    w = half_w[m]
                    xx, yy, zz, xy, xz, yz = x * x, y * y, z * z, 2.0 * x * y, 2.0 * x * z, 2.0 * y * z
                    for t in range(nt):
                        q = cov[0, t] * xx + cov[1, t] * yy + cov[2, t] * zz + cov[3, t] * xy + cov[4, t] * xz + cov[5, t] * yz
                        tm[t] += w * math.sqrt(q)
                for t in range(nt):
                    tm[t] *= MEAN_CHI3
                if n_th > 0:
                    for m in range(frac_dirs.shape[0]):
                        x, y, z = frac_dirs[m, 0], frac_dirs[m, 1], frac_dirs[m, 2]
                        w = frac_w[m]
                        xx, yy, zz, xy, xz, yz = x * x, y * y, z * z, 2.0 * x * y, 2.0 * x * z, 2.0 * y * z
                        for t in range(nt):
                            q = cov[0, t] * xx + cov[1, t] * yy + cov[2, t] * zz + cov[3, t] * xy + cov[4, t] * xz + cov[5, t] * yz
                            inv_s[t] = 1.0 / math.sqrt(q)
                        for j in range(n_th):
                            level = thresholds[j]
                            for t in range(nt):
                                tf[j, t] += w * _chi3_cdf(level * inv_s[t], table)
            if has_bias:
                n_sel = 0
                for t in range(nt):
                    # Path biases reach only the tags behind walls: the others keep the zero-mean rule.
                    if device_bias or acc[6, t] != 0.0 or acc[7, t] != 0.0 or acc[8, t] != 0.0:
                        selected[n_sel] = t
                        n_sel += 1
                if n_sel > 0:
                    _biased_tags(cov, acc, selected[:n_sel], dirs, dirs_w, radii, radii_w, thresholds, table,
                                 scratch, tm, tf)
            total = 0.0
            for t in range(nt):
                value = tm[t]
                if has_mask and failed[t]:
                    n_fail[p] += 1
                    if per_tag:
                        tag_mean[p, t0 + t] = math.inf
                    continue
                flat = coplanar[p]
                own = has_mask and count[t] < n_k - 0.5
                if own:
                    # Only some anchors reach this tag: the mirror is through their own plane.
                    c = 0
                    for k in range(n_k):
                        if usable[index_sets[p, k], t0 + t] > 0.5:
                            subset[c] = index_sets[p, k]
                            c += 1
                    flat = False
                    if _may_be_flat(points, subset[:c], tolerance):
                        smallest, nx, ny, nz, ox, oy, oz = _plane(points, subset[:c])
                        flat = math.sqrt(smallest / c) <= tolerance
                mirror = 0.0
                if flat:
                    if not own:
                        nx, ny, nz = normal[i, 0], normal[i, 1], normal[i, 2]
                        ox, oy, oz = origin[i, 0], origin[i, 1], origin[i, 2]
                    g = t0 + t
                    height = nx * (tags[g, 0] - ox) + ny * (tags[g, 1] - oy) + nz * (tags[g, 2] - oz)
                    mirror = 2.0 * abs(height)
                    if has_bounds:
                        # A bounded solver cannot return a mirror image that lies outside its box
                        # by more than the tag's own error (nearer, a clamped solution can).
                        image = (tags[g, 0] - 2.0 * height * nx, tags[g, 1] - 2.0 * height * ny,
                                 tags[g, 2] - 2.0 * height * nz)
                        for axis in range(3):
                            if image[axis] < bounds[0, axis] - value or image[axis] > bounds[1, axis] + value:
                                flat = False
                if flat:
                    value = 0.5 * value + 0.5 * max(value, mirror)
                    for j in range(n_th):
                        if mirror > thresholds[j]:
                            tf[j, t] *= 0.5
                total += value
                if per_tag:
                    tag_mean[p, t0 + t] = value
                for j in range(n_th):
                    frac[p, j] += tf[j, t]
            mean[p] += total
    for i in range(n_p):
        p = start + i
        localized = n_t - n_fail[p]
        mean[p] = mean[p] / localized if localized > 0 else math.nan
        logdet[p] /= n_t
        for j in range(n_th):
            frac[p, j] /= n_t


@njit(cache=True)
def _biased_tags(cov, acc, selected, dirs, dirs_w, radii, radii_w, thresholds, table, scratch, tm, tf):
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
                        scratch[16 + j, s] += wm * (_chi3_cdf(r_hi, table) - _chi3_cdf(r_lo, table))
    for s in range(n):
        t = selected[s]
        tm[t] = mean[s]
        for j in range(n_th):
            tf[j, t] = scratch[16 + j, s]


@njit(parallel=True, cache=True)
def screen_kernel(terms, points, on_counts, index_sets, tags, delta, ill_trace, tolerance,
                  half_dirs, half_w, frac_dirs, frac_w, dirs, dirs_w, radii, radii_w, thresholds,
                  has_bias, table, per_tag, block, usable, has_mask, device_bias, bounds, has_bounds):
    """Screen statistics of each index set (see :func:`anchorplan.placement._screen.screen_indexed`)."""
    n_p = index_sets.shape[0]
    n_t = tags.shape[0]
    mean = np.empty(n_p)
    frac = np.empty((n_p, thresholds.size))
    logdet = np.empty(n_p)
    n_ill = np.empty(n_p, np.int64)
    n_on = np.empty(n_p, np.int64)
    coplanar = np.empty(n_p, np.bool_)
    planarity = np.empty(n_p)
    n_fail = np.empty(n_p, np.int64)
    tag_mean = np.empty((n_p if per_tag else 0, n_t))
    n_blocks = (n_p + block - 1) // block
    for blk in prange(n_blocks):
        _screen_block(terms, points, on_counts, index_sets, blk * block, min(n_p, (blk + 1) * block), tags,
                      delta, ill_trace, tolerance, half_dirs, half_w, frac_dirs, frac_w, dirs, dirs_w,
                      radii, radii_w, thresholds, has_bias, table, mean, frac, logdet, n_ill, n_on,
                      coplanar, planarity, tag_mean, per_tag, usable, has_mask, n_fail, device_bias, bounds,
                      has_bounds)
    return mean, frac, logdet, n_ill, n_on, coplanar, planarity, tag_mean, n_fail
