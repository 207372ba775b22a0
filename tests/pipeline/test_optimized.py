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
