"""Issue 9: bad site inputs are one-line field errors (never a traceback, nothing written)."""

from __future__ import annotations

import copy
import json

import ezdxf
import pytest
import yaml
from pydantic import BaseModel, ConfigDict

from anchorplan._errors import InputError
from anchorplan.environment import Site
from anchorplan.models._loading import validate_model

ROOM = [[0, 0], [10, 0], [10, 8], [0, 8]]
GOOD = {
    "outline": ROOM,
    "height": 3.0,
    "walls": [{"points": [[5, 0], [5, 6]], "thickness": 0.1, "material": "plasterboard",
               "openings": [{"position": 1.0, "width": 1.0}]}],
    "obstacles": [{"polygon": [[1, 1], [2, 1], [2, 2], [1, 2]], "z": [0, 2], "material": "metal"}],
    "keep_out": [{"polygon": [[8, 6], [10, 6], [10, 8], [8, 8]]}],
    "anchor_places": {"points": [[3, 3, 2.5]]},
}


class _Holder(BaseModel):
    # the site as the scenario holds it, so that every field path starts with 'site.'
    model_config = ConfigDict(frozen=True, extra="forbid")
    site: Site


def _changed(path: str, value) -> dict:
    data = copy.deepcopy(GOOD)
    node = data
    keys = path.split(".")
    for key in keys[:-1]:
        node = node[int(key)] if isinstance(node, list) else node.setdefault(key, {})
    node[int(keys[-1]) if isinstance(node, list) else keys[-1]] = value
    return data


def _refused(data: dict, *words: str, base_dir: str = ".") -> str:
    with pytest.raises(InputError) as caught:
        validate_model(_Holder, {"site": data}, context={"base_dir": base_dir})
    message = caught.value.message
    assert "\n" not in message and len(message) < 600, message
    for word in words:
        assert word in message, message
    return message


def test_the_good_site_is_accepted():
    validate_model(_Holder, {"site": GOOD})


@pytest.mark.parametrize("path, value, words", [
    ("outline", [[0, 0], [10, 8], [10, 0], [0, 8]], ["site.outline", "not a simple polygon", "Self-intersection"]),
    ("outline", [[0, 0], [10, 0]], ["site.outline", "at least 3"]),
    ("outline", [[0, 0], [5, 0], [10, 0]], ["site.outline"]),
    ("holes", [[[20, 20], [21, 20], [21, 21]]], ["site.outline", "Hole lies outside shell"]),
    ("walls.0.points", [[5, 0], [5, 12]], ["site.walls[0].points", "leaves the plan"]),
    ("walls.0.points", [[5, 0], [5, 0], [5, 6]], ["site.walls[0].points", "repeats"]),
    ("walls", [{"id": "a", "points": [[5, 0], [5, 6]]}, {"id": "a", "points": [[6, 0], [6, 6]]}], ["site.walls[1].id", "names another wall"]),
    ("walls.0.material", "adamantium", ["site.walls[0].material", "adamantium", "unknown material", "concrete"]),
    ("walls.0.thickness", -0.1, ["site.walls.0.thickness", "greater than 0"]),
    ("walls.0.thicknes", 0.1, ["site.walls.0.thicknes", "unknown key"]),
    ("walls.0.z", [2.0, 1.0], ["site.walls.0.z", "low end must be below"]),
    ("walls.0.openings.0.width", 6.0, ["site.walls[0].openings[0].width", "runs to 7 m along a wall 6 m long"]),
    ("walls.0.openings.0", {"kind": "window", "position": 1.0, "width": 1.0, "z": [4.0, 5.0]}, ["site.walls[0].openings[0].z", "outside the wall's heights"]),
    ("obstacles.0.material", "vibranium", ["site.obstacles[0].material", "unknown material"]),
    ("obstacles.0.z", [5.0, 6.0], ["site.obstacles[0].z", "outside the site's heights"]),
    ("obstacles.0.polygon", [[9, 1], [12, 1], [12, 2], [9, 2]], ["site.obstacles[0].polygon", "outside the plan"]),
    ("outer_walls.material", "cardboard", ["site.outer_walls.material", "unknown material"]),
    ("outer_walls.openings", {7: [{"position": 0.0, "width": 1.0}]}, ["site.outer_walls.openings.7", "no such outline edge"]),
    ("anchor_places.points", [[12, 3, 2.5]], ["site.anchor_places.points[0]", "outside the plan"]),
    ("anchor_places.points", [[1.5, 1.5, 1.0]], ["site.anchor_places.points[0]", "inside obstacle o0"]),
    ("anchor_places.points", [[9, 7, 2.5]], ["site.anchor_places.points[0]", "keep-out"]),
    ("anchor_places.points", [[3, 3, 3.5]], ["site.anchor_places.points[0]", "above the ceiling"]),
    ("anchor_places.walls", [{"walls": ["north"]}], ["site.anchor_places.walls[0].walls", "north", "no wall has this id"]),
    ("tag_regions", [{"heights": [4.0]}], ["site.tag_regions[0].heights[0]", "outside the site's heights"]),
    ("tag_regions", [{"polygon": [[20, 20], [21, 20], [21, 21]]}], ["site.tag_regions[0].polygon", "does not overlap"]),
    ("rooms", [{"name": "annex", "polygon": [[8, 0], [14, 0], [14, 4]], "height": 4.0}], ["site.rooms[0].polygon", "outside the plan"]),
    ("materials", {"foam": {"sigma": -0.1}}, ["site.materials.foam.sigma", "greater than or equal to 0"]),
    ("materials", {"foam": {"device": "no-such-device"}}, ["site.materials.foam.device", "no-such-device"]),
    ("height", float("inf"), ["site.height", "finite"]),
])
def test_bad_site_values(path, value, words):
    _refused(_changed(path, value), *words)


def _dxf(path, layers=("WALLS",)):
    document = ezdxf.new("R2010")
    for layer in layers:
        document.layers.add(layer)
    document.modelspace().add_line((5, 0), (5, 6), dxfattribs={"layer": layers[0]})
    document.modelspace().add_line((8, 1), (8, 2), dxfattribs={"layer": layers[-1]})
    document.saveas(path)


@pytest.mark.parametrize("plan, words", [
    ({"file": "missing.dxf", "layers": {"WALLS": {"kind": "wall"}}}, ["site.plan.file", "missing.dxf", "no such file"]),
    ({"file": "text.dxf", "layers": {"WALLS": {"kind": "wall"}}}, ["site.plan.file", "not a readable DXF"]),
    ({"file": "plan.dxf", "layers": {"ROOF": {"kind": "wall"}}}, ["site.plan.layers.ROOF", "no such layer", "WALLS"]),
    ({"file": "plan.dxf"}, ["site.plan.layers", "needs a layer table"]),
    ({"file": "plan.dxf", "layers": {"WALLS": {"kind": "roof"}}}, ["site.plan.layers.WALLS.kind"]),
    ({"file": "plan.dxf", "layers": {"WALLS": {"kind": "wall", "material": "unobtainium"}}}, ["site.walls[0].material", "unknown material"]),
    ({"file": "doors.dxf", "layers": {"WALLS": {"kind": "wall"}, "DOORS": {"kind": "door"}}}, ["site.plan.layers.DOORS", "lies on no wall"]),
    ({"file": "plan.svg"}, ["site.plan.file", "must be a .dxf or .geojson"]),
    ({"file": "bad.geojson"}, ["site.plan.file", "not a GeoJSON"]),
    ({"file": "plan.dxf", "layers": {"WALLS": {"kind": "wall"}}, "units": "furlong"}, ["site.plan.units"]),
])
def test_bad_plan_files(tmp_path, plan, words):
    _dxf(tmp_path / "plan.dxf")
    _dxf(tmp_path / "doors.dxf", ("WALLS", "DOORS"))
    (tmp_path / "text.dxf").write_text("this is not a drawing\n")
    (tmp_path / "plan.svg").write_text("<svg/>")
    (tmp_path / "bad.geojson").write_text(json.dumps([1, 2, 3]))
    data = {key: value for key, value in GOOD.items() if key != "walls"}
    _refused({**data, "plan": plan}, *words, base_dir=str(tmp_path))


# --- the CLI: exit 2, one line, nothing written -------------------------------------------------

@pytest.mark.parametrize("path, value, words", [
    ("outline", [[0, 0], [10, 8], [10, 0], [0, 8]], ["site.outline", "Self-intersection"]),
    ("walls.0.material", "adamantium", ["site.walls[0].material", "unknown material"]),
    ("anchor_places.points", [[1.5, 1.5, 1.0]], ["site.anchor_places.points[0]", "inside obstacle"]),
    ("walls.0.points", [[5, 0], [5, 12]], ["site.walls[0].points", "leaves the plan"]),
])
def test_design_refuses_bad_sites(tmp_path, tiny_data, path, value, words):
    from typer.testing import CliRunner

    from anchorplan.frontends.cli import app

    tiny_data.pop("domain")
    tiny_data.pop("tag_region")
    tiny_data.pop("anchor_places")
    tiny_data["site"] = _changed(path, value)
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(tiny_data))
    out = tmp_path / "out" / "results"
    outcome = CliRunner().invoke(app, ["design", str(scenario), "--out", str(out), "--no-figures"])
    assert outcome.exit_code == 2, outcome.output
    lines = [line for line in outcome.output.splitlines() if line.strip() and not line.startswith("simulating")]
    assert len(lines) == 1, outcome.output
    for word in words:
        assert word in lines[0], lines[0]
    assert not out.parent.exists() or not any(out.parent.iterdir())


def test_a_site_without_tag_points_says_so():
    from anchorplan.environment import SiteEnvironment

    site = validate_model(Site, {**GOOD, "obstacles": [{"polygon": ROOM, "z": [0, 3]}], "anchor_places": {}})
    with pytest.raises(InputError, match="site.tag_regions: hold no tag point"):
        SiteEnvironment(site).tag_points()
