"""The `optimized` arrangement in scenarios: options refused by field, constraints kept, reproducible."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import anchorplan as ap
from anchorplan.frontends.cli import app


def _scenario(tiny_data: dict, **options) -> dict:
    data = copy.deepcopy(tiny_data)
    data["arrangements"] = [{"strategy": "even-fill"}, {"strategy": "optimized", "options": options}]
    data["devices"] = ["decawave-trek1000"]
    data["simulation"]["repeats"] = [5]
    return data


@pytest.mark.parametrize("options, field, words", [
    ({"objective": "best"}, "arrangements[1].options.objective", "mean-error"),
    ({"finalists": 0}, "arrangements[1].options.finalists", "greater than or equal to 1"),
    ({"min_spacing": 50.0}, "arrangements[1].options.min_spacing", ""),
    ({"fixed": [[4.0, 3.0, 1.5]]}, "arrangements[1].options.fixed[0]", "not on any candidate place"),
    ({"faces": ["ceiling"]}, "arrangements[1]", ""),
    ({"restarts": -1}, "arrangements[1].options.restarts", "greater than or equal to 0"),
    ({"colour": "red"}, "arrangements[1].options.colour", "unknown key"),
])
def test_bad_options_give_one_line_naming_the_field(tiny_data, tmp_path, options, field, words):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_scenario(tiny_data, **options)))
    out = tmp_path / "out"
    run = CliRunner().invoke(app, ["design", str(path), "--out", str(out), "--no-figures"])
    assert run.exit_code == 2, run.output
    lines = [line for line in run.output.splitlines() if line.strip()]
    assert len(lines) == 1 and field in lines[0] and words in lines[0], run.output
    assert not out.exists() and not (tmp_path / "out.partial").exists()


def test_constraints_hold_in_the_design(tiny_data):
    fixed = [0.0, 2.0, 0.5]  # a place of the x-min wall's 2-m grid
    data = _scenario(tiny_data, fixed=[fixed], min_spacing=2.5, max_per_face=2, finalists=2)
    result = ap.design(ap.Scenario.model_validate(data))
    assert len(result.searched_layouts) == 2
    for (_, n, _, _), anchors in result.searched_layouts.items():
        assert len(anchors) == n
        assert np.isclose(anchors, fixed).all(axis=1).any()
        gaps = np.linalg.norm(anchors[:, None] - anchors[None], axis=-1)[np.triu_indices(n, 1)]
        assert gaps.min() >= 2.5 - 1e-9
        faces = [("x-min" if a[0] == 0 else "x-max" if a[0] == 8 else "y-min" if a[1] == 0 else "y-max") for a in anchors]
        assert max(faces.count(f) for f in set(faces)) <= 2


def test_same_seed_same_placements_and_numbers(tiny_data):
    scenario = ap.Scenario.model_validate(_scenario(tiny_data, finalists=2))
    first, second = ap.design(scenario), ap.design(scenario)
    for key, anchors in first.searched_layouts.items():
        np.testing.assert_array_equal(anchors, second.searched_layouts[key])
    assert first.combinations.equals(second.combinations)
    assert first.placement_search.equals(second.placement_search)


def test_pair_effects_follow_the_faces_filter(tiny_scenario):
    from anchorplan.pipeline._layouts import tag_positions
    from anchorplan.pipeline._optimized import SearchContext, optimized
    from anchorplan.pipeline._strategies import build_candidates
    from anchorplan.placement import PairEffects

    candidates = build_candidates(tiny_scenario.anchor_places, tiny_scenario.domain)
    tags = tag_positions(tiny_scenario)
    device = ap.get_device_preset("decawave-trek1000")
    labels = np.asarray(candidates.planes)
    # The x-max wall's places are out of every tag's range; the y-max ones behind concrete.
    usable = np.broadcast_to(labels != "x-max", (len(tags), len(labels))).copy()
    sigma = np.where(labels == "y-max", 2.0, 0.0) * np.ones((len(tags), 1))
    effects = PairEffects(np.zeros(usable.shape), sigma, usable)
    context = SearchContext(tags, device, 5, "per-pair", (0.3,), 3, effects)
    plain = SearchContext(tags, device, 5, "per-pair", (0.3,), 3)
    faces = ("x-max", "y-max", "x-min")  # the y-min places (first in the candidates) are filtered out

    def walls(placement):
        return [labels[int(np.argmin(np.linalg.norm(candidates.positions - a, axis=1)))] for a in placement.positions]

    open_room = walls(optimized(5, candidates, tiny_scenario.domain, context=plain, faces=faces, finalists=1)[0])
    assert "x-max" in open_room and "y-max" in open_room
    found = optimized(5, candidates, tiny_scenario.domain, context=context, faces=faces, finalists=1)[0]
    assert "x-max" not in walls(found) and "y-min" not in walls(found)
    assert walls(found).count("y-max") <= 1  # behind concrete: only what geometry needs off the x-min wall
    assert found.predicted_localized_fraction == 1.0
    # Effects over the filtered candidates only are refused: they must cover every candidate.
    short = SearchContext(tags, device, 5, "per-pair", (0.3,), 3, effects.columns(labels != "x-min"))
    with pytest.raises(ap.InputError) as info:
        optimized(5, candidates, tiny_scenario.domain, context=short, faces=faces)
    assert info.value.field.startswith("pair_effects")
