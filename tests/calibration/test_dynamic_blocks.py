"""Block-bootstrap weights of the motion-term fit (calibration._dynamic_blocks), against hand computations."""

from __future__ import annotations

import numpy as np

from anchorplan.calibration._dynamic_blocks import block_starts, pair_weights, weights_from_starts


def test_block_weights_by_hand():
    starts = np.zeros(6)
    starts[[0, 3]] = 1.0  # blocks of 2 at items 0-1 and 3-4
    assert weights_from_starts(starts, 2).tolist() == [1, 1, 0, 1, 1, 0]
    first, second = np.array([0, 1, 3, 0]), np.array([1, 2, 4, 2])
    # (0, 1) and (3, 4) lie inside a block; (1, 2) straddles two; (0, 2) is longer than a block.
    assert pair_weights(starts, first, second, 2).tolist() == [1, 0, 1, 0]
    drawn = block_starts(100, 10, 50, np.random.default_rng(0))
    assert np.all(drawn.sum(axis=1) == 10) and np.all(drawn[:, 91:] == 0)
    assert np.all(weights_from_starts(drawn, 10).sum(axis=1) == 100)
