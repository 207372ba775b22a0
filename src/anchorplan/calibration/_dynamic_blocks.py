"""Moving-block bootstrap replicates as weights: how many drawn blocks start at each item, the
items' multiplicities, and the weight of a pair of items (both inside one block)."""

from __future__ import annotations

import numpy as np


def pair_weights(starts_count: np.ndarray, first: np.ndarray, second: np.ndarray, block: int) -> np.ndarray:
    """Weight of each pair in a block replicate: the blocks covering both of its items.

    ``starts_count`` (n,) is how many drawn blocks start at each item; a block starting at s
    covers s … s + block − 1, so the pair (i, j), i < j, needs j − block + 1 ≤ s ≤ i.
    """
    cumulative = np.concatenate([[0.0], np.cumsum(starts_count)])
    low = np.maximum(second - block + 1, 0)
    high = first
    return np.where(high >= low, cumulative[high + 1] - cumulative[low], 0.0)


def block_starts(n: int, block: int, n_replicates: int, rng: np.random.Generator) -> np.ndarray:
    """Start counts per item of moving-block replicates: (n_replicates, n) float array.

    ⌈n / block⌉ blocks per replicate, starts uniform in [0, n − block]; see :func:`weights_from_starts`.
    """
    block = int(min(max(block, 1), n))
    k = -(-n // block)
    starts = rng.integers(0, n - block + 1, size=(n_replicates, k))
    counts = np.zeros((n_replicates, n))
    np.add.at(counts, (np.repeat(np.arange(n_replicates), k), starts.ravel()), 1.0)
    return counts


def weights_from_starts(starts_count: np.ndarray, block: int) -> np.ndarray:
    """Item weights (…, n) of block replicates: Σ of the start counts over the last ``block`` items."""
    cumulative = np.cumsum(starts_count, axis=-1)
    shifted = np.zeros_like(cumulative)
    shifted[..., block:] = cumulative[..., :-block]
    return cumulative - shifted
