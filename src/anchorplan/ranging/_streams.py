"""Counter-based random streams: the same numbers whatever the batching or thread count.

Every (combination, tag point) work item owns a 64-bit key. A draw is a pure function of
(key, purpose, index): SplitMix64 evaluated at that counter. Nothing depends on how tag points
are grouped into chunks, on the order they run in, or on how many threads run them, which is
what makes a design run reproducible on a laptop and on a cluster alike.

The combination keys come from ``numpy.random.SeedSequence(seed).spawn(...)``; the per-tag
keys are SplitMix64 steps from them (see :func:`tag_keys`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_TO_UNIT = 1.0 / 9007199254740992.0  # 2**-53

# Distinct purposes draw from disjoint streams of one key.
BIAS_SALT = np.uint64(0x243F6A8885A308D3)
NOISE_SALT = np.uint64(0x13198A2E03707344)
TAG_SALT = np.uint64(0xA4093822299F31D0)
#: Time series (ranging._motion): the serially correlated accuracy term, outlier occurrence,
#: outlier size, random-walk tracks. Fractional bits of √2, √3, √5, √7 (SHA-512's initial
#: values), away from the π digits the other purposes take one after another.
ACCURACY_SERIES_SALT = np.uint64(0x6A09E667F3BCC908)
OUTLIER_SALT = np.uint64(0xBB67AE8584CAA73B)
OUTLIER_SIZE_SALT = np.uint64(0x3C6EF372FE94F82B)
WALK_SALT = np.uint64(0xA54FF53A5F1D36F1)


@njit(cache=True, inline="always")
def splitmix64(key: np.uint64, counter: np.uint64) -> np.uint64:
    """Output number ``counter`` of the SplitMix64 sequence seeded with ``key``."""
    z = key + (counter + np.uint64(1)) * _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def unit_uniform(key: np.uint64, counter: np.uint64) -> float:
    """Uniform draw in [0, 1) with 53 random bits."""
    return float(splitmix64(key, counter) >> np.uint64(11)) * _TO_UNIT


@njit(cache=True, inline="always")
def standard_normal(key: np.uint64, counter: np.uint64) -> float:
    """Standard normal draw by Box–Muller from two uniforms of counters 2c and 2c+1."""
    u1 = unit_uniform(key, np.uint64(2) * counter)
    u2 = unit_uniform(key, np.uint64(2) * counter + np.uint64(1))
    return np.sqrt(-2.0 * np.log(1.0 - u1)) * np.cos(2.0 * np.pi * u2)


@njit(cache=True)
def _tag_keys(combination_key: np.uint64, tag_index: np.ndarray) -> np.ndarray:
    out = np.empty(tag_index.size, dtype=np.uint64)
    salted = combination_key ^ TAG_SALT
    for i in range(tag_index.size):
        out[i] = splitmix64(salted, np.uint64(tag_index[i]))
    return out


def combination_keys(seed: int | np.random.SeedSequence | None, n_combinations: int) -> np.ndarray:
    """One 64-bit key per combination, spawned from one ``SeedSequence``.

    Parameters
    ----------
    seed : int, SeedSequence or None
        The run's seed. ``None`` draws fresh entropy (the run then records it).
    n_combinations : int
        Number of combinations, in the run's canonical order.

    Returns
    -------
    keys : (n_combinations,) uint64 array
    """
    root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return np.array(
        [child.generate_state(1, np.uint64)[0] for child in root.spawn(n_combinations)],
        dtype=np.uint64,
    )


def combination_key(seed: int, index: int) -> np.uint64:
    """Key of combination (ranging group) ``index`` of a run seeded with ``seed``.

    The same as ``combination_keys(seed, n)[index]`` for any n > index (a SeedSequence's child
    ``i`` does not depend on how many are spawned), so a key does not depend on how many groups
    the run has after it.
    """
    child = np.random.SeedSequence(seed, spawn_key=(index,))
    return np.uint64(child.generate_state(1, np.uint64)[0])


def tag_keys(combination_key: int | np.uint64, tag_index: np.ndarray) -> np.ndarray:
    """Keys of the (combination, tag point) work items, ``(n_tags,) uint64``.

    ``tag_index`` holds global tag-point indices, so a chunk of tags gets the same keys
    as it would inside the whole batch.
    """
    return _tag_keys(np.uint64(combination_key), np.ascontiguousarray(tag_index, dtype=np.int64))
