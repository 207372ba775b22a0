"""Compiled flatness tests of the screen: the anchors' best-fit plane and a cheap not-flat bound.

A coplanar anchor set leaves a mirror image through its plane (:mod:`anchorplan.placement._screen`);
the kernel of :mod:`anchorplan.placement._kernel` asks these for each placement, and for the
anchors that reach a tag when some pairs are lost.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, inline="always")
def _scatter(points, index_row):
    """Centroid c [m] and scatter S = Σ (p − c)(p − c)ᵀ [m²] of ``points[index_row]``.

    Returns s00, s11, s22, s01, s02, s12, cx, cy, cz.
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
    return s00, s11, s22, s01, s02, s12, cx, cy, cz


@njit(cache=True)
def plane(points, index_row):
    """Smallest eigenvalue of the anchors' scatter matrix and its unit eigenvector (the normal).

    Returns λ₁ [m²], the normal nx, ny, nz [-] and the centroid cx, cy, cz [m] of
    ``points[index_row]``.
    """
    s00, s11, s22, s01, s02, s12, cx, cy, cz = _scatter(points, index_row)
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
def may_be_flat(points, index_row, tolerance):
    """False when the anchors' smallest principal variance λ₁ surely exceeds tolerance² (cheap).

    With λ₁ ≤ λ₂ ≤ λ₃ of the scatter S (eigenvalues n times the variances), λ₂λ₃ ≤ (tr S/2)², so
    det S > n tolerance² (tr S/2)² ⇒ λ₁ > n tolerance²: not coplanar, no eigen-solve needed.
    """
    n = index_row.size
    s00, s11, s22, s01, s02, s12, _, _, _ = _scatter(points, index_row)
    det = s00 * (s11 * s22 - s12 * s12) - s01 * (s01 * s22 - s12 * s02) + s02 * (s01 * s12 - s11 * s02)
    half_trace = 0.5 * (s00 + s11 + s22)
    # 1e-9 of the bound's scale absorbs the rounding of det for exactly flat sets.
    return det <= n * tolerance * tolerance * half_trace * half_trace + 1e-9 * half_trace**3
