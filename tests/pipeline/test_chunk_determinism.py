"""Results never depend on the chunking: combinations.csv byte-identical over chunk sizes."""

import numpy as np
import pytest

import anchorplan as ap
from anchorplan.positioning._multistart import mirror_across_anchor_plane


def _per_measurement_mean_range(tiny_data: dict, chunk_size: int) -> ap.Scenario:
    tiny_data["tag_region"]["counts"] = [5, 4, 3]
    tiny_data["simulation"].update({
        "bias_mode": "per-measurement",
        "fusion": ["mean-range", "mean-position"],
        "solver_options": {"levenberg-marquardt": {"multistart": True}},
        "chunk_size": chunk_size,
    })
    return ap.Scenario.model_validate(tiny_data)


def test_combinations_identical_for_every_chunk_size(tiny_data):
    import copy

    reference = ap.design(_per_measurement_mean_range(copy.deepcopy(tiny_data), 2_000_000)).combinations.to_csv()
    # 5: one tag point per chunk; 97: the chunk size of the original report; 333: an uneven split.
    for chunk_size in (5, 97, 333):
        table = ap.design(_per_measurement_mean_range(copy.deepcopy(tiny_data), chunk_size)).combinations.to_csv()
        assert table == reference, f"chunk_size {chunk_size}"


@pytest.mark.parametrize("batch", [1, 2, 7])
def test_mirror_images_do_not_depend_on_the_batch(batch):
    rng = np.random.default_rng(3)
    anchors = rng.uniform(0, 8, size=(5, 3))
    points = rng.uniform(0, 8, size=(56, 3))
    whole = mirror_across_anchor_plane(anchors, points)
    pieces = np.concatenate([mirror_across_anchor_plane(anchors, points[i:i + batch]) for i in range(0, 56, batch)])
    assert np.array_equal(pieces, whole)
