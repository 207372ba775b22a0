"""Nelder–Mead simplex ordering: numpy's argsort tie rules (scipy) and MATLAB's stable sort, compiled.

scipy sorts the simplex with ``numpy.argsort`` (default kind), whose order of equal or NaN
values depends on numpy's sorting network for the CPU. ``argsort_table()`` records, on first
use, the permutation numpy itself returns for every possible order pattern of four values, so
the kernel reproduces numpy's tie rules on the machine it runs on. ``fminsearch`` sorts stably
with NaN last, and floors its tolerances at ``10·eps`` (``floored``).
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
from numba import njit

N_VERTICES = 4


@njit(cache=True)
def _compare(a, b):
    """0, 1, 2 for a < b, a == b, a > b, ranking NaN above every number and equal to NaN."""
    if a < b:
        return 0
    if a > b:
        return 2
    if a == b:
        return 1
    a_nan = a != a
    b_nan = b != b
    if a_nan and b_nan:
        return 1
    return 2 if a_nan else 0


@njit(cache=True)
def _order_code(f):
    # numpy takes another sorting path when a NaN is present, so NaN-ness is part of the key.
    has_nan = (f[0] != f[0]) or (f[1] != f[1]) or (f[2] != f[2]) or (f[3] != f[3])
    return (
        729 * has_nan
        + _compare(f[0], f[1])
        + 3 * _compare(f[0], f[2])
        + 9 * _compare(f[0], f[3])
        + 27 * _compare(f[1], f[2])
        + 81 * _compare(f[1], f[3])
        + 243 * _compare(f[2], f[3])
    )


@functools.cache
def argsort_table() -> np.ndarray:
    """numpy's argsort of every order pattern of four values (built once, on first use)."""
    table = np.full((2 * 3**6, N_VERTICES), -1, dtype=np.int64)
    values = (0.0, 1.0, 2.0, 3.0, np.nan)
    for pattern in itertools.product(values, repeat=N_VERTICES):
        f = np.array(pattern)
        order = np.argsort(f)
        code = _order_code(f)
        if table[code, 0] >= 0 and not np.array_equal(table[code], order):
            raise RuntimeError("numpy.argsort is not a function of the order pattern; Nelder-Mead tie rules unknown")
        table[code] = order
    return table




@njit(cache=True)
def sort_simplex(sim, fsim, scratch_sim, scratch_f, table):
    order = table[_order_code(fsim)]
    for j in range(N_VERTICES):
        scratch_f[j] = fsim[order[j]]
        for c in range(3):
            scratch_sim[j, c] = sim[order[j], c]
    for j in range(N_VERTICES):
        fsim[j] = scratch_f[j]
        for c in range(3):
            sim[j, c] = scratch_sim[j, c]


@njit(cache=True)
def stable_sort_simplex(sim, fsim):
    """MATLAB's ``sort``: ascending, ties keep their order, NaN after every number."""
    for j in range(1, N_VERTICES):
        f = fsim[j]
        x0, x1, x2 = sim[j, 0], sim[j, 1], sim[j, 2]
        i = j - 1
        while i >= 0 and _compare(fsim[i], f) == 2:
            fsim[i + 1] = fsim[i]
            for c in range(3):
                sim[i + 1, c] = sim[i, c]
            i -= 1
        fsim[i + 1] = f
        sim[i + 1, 0], sim[i + 1, 1], sim[i + 1, 2] = x0, x1, x2


@njit(cache=True)
def _matlab_eps(x):
    """MATLAB's ``eps(x)``: the spacing of doubles at |x| (NaN for a non-finite x)."""
    if not np.isfinite(x):
        return np.nan
    if x == 0.0:
        return 5e-324
    _, exponent = math.frexp(abs(x))
    return math.ldexp(1.0, exponent - 53)


@njit(cache=True)
def floored(tolerance, x):
    """``max(tolerance, 10·eps(x))`` with MATLAB's ``max``, which ignores NaN."""
    floor = 10.0 * _matlab_eps(x)
    return floor if floor > tolerance else tolerance
