"""Compiled kernel of the screen: sum pair terms per placement, invert, integrate ‖e‖.

The formulas are in :mod:`anchorplan.placement._screen`; this module only makes them fast.
Placements are processed in blocks (one scratch allocation each, blocks in parallel) and tag
points in tiles, so that the pair terms of one tile for every candidate anchor stay in the
core's L2 cache while a block of placements reads them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from anchorplan.placement._chi3 import MEAN_CHI3, biased_tags, chi3_cdf
from anchorplan.placement._flatness import may_be_flat, plane

#: J entries xx, yy, zz, xy, xz, yz [1/m²], then the bias information u β / v: x, y, z [1/m].
PAIR_FIELDS = 9
#: Most placements per block (small batches use smaller blocks to keep every thread busy),
#: tag points per tile.
BLOCK = 64
TILE = 48

#: Usable ranges a 3-D solve needs: a tag with fewer in a placement is a failed localization.
MIN_USABLE = 4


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
        smallest, nx, ny, nz, cx, cy, cz = plane(points, index_sets[p])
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
                                tf[j, t] += w * chi3_cdf(level * inv_s[t], table)
            if has_bias:
                n_sel = 0
                for t in range(nt):
                    # Path biases reach only the tags behind walls: the others keep the zero-mean rule.
                    if device_bias or acc[6, t] != 0.0 or acc[7, t] != 0.0 or acc[8, t] != 0.0:
                        selected[n_sel] = t
                        n_sel += 1
                if n_sel > 0:
                    biased_tags(cov, acc, selected[:n_sel], dirs, dirs_w, radii, radii_w, thresholds, table,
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
                    if may_be_flat(points, subset[:c], tolerance):
                        smallest, nx, ny, nz, ox, oy, oz = plane(points, subset[:c])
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
