"""Floor plans from DXF and GeoJSON drawings, and the bundled sites."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import yaml

import anchorplan
from anchorplan.environment import SiteEnvironment, load_site, read_dxf, read_geojson

SITES = Path(anchorplan.__file__).parent / "data" / "sites"
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: docs/sites.md, "The bundled office floor": 9 interior walls, 157 m of them, 9 doors.
OFFICE_WALLS, OFFICE_WALL_LENGTH, OFFICE_DOORS = 9, 157.0, 9


def _length(points) -> float:
    return float(np.linalg.norm(np.diff(np.asarray(points, float), axis=0), axis=1).sum())


def test_bundled_office_dxf_imports_to_the_documented_walls():
    site = load_site(SITES / "office-floor.yaml")
    assert len(site.walls) == OFFICE_WALLS
    assert sum(_length(wall.points) for wall in site.walls) == pytest.approx(OFFICE_WALL_LENGTH, abs=1e-9)
    assert sum(len(wall.openings) for wall in site.walls) == OFFICE_DOORS
    assert {wall.material for wall in site.walls} == {"concrete", "plasterboard"}
    np.testing.assert_allclose(SiteEnvironment(site).bounds, [[0, 0, 0], [40, 25, 3]])
    # every door is 1 m wide, 1 m in from its room's west wall
    assert {opening.width for wall in site.walls for opening in wall.openings} == {1.0}


def test_an_imported_site_reloads_from_its_dump_without_the_drawing(tmp_path):
    site = load_site(SITES / "office-floor.yaml")
    assert site.plan is None and site.drawing == "office-floor.dxf"
    (tmp_path / "site.yaml").write_text(yaml.safe_dump(site.model_dump(mode="json")))
    assert load_site(tmp_path / "site.yaml") == site


def test_office_drawing_script_draws_the_bundled_plan(tmp_path):
    spec = importlib.util.spec_from_file_location("make_office_floor", EXAMPLES / "make_office_floor.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.draw(tmp_path / "office.dxf")
    layers = yaml.safe_load((SITES / "office-floor.yaml").read_text())["plan"]["layers"]
    assert read_dxf(tmp_path / "office.dxf", layers) == read_dxf(SITES / "office-floor.dxf", layers)


def test_bundled_warehouse():
    site = load_site(SITES / "warehouse.yaml")
    environment = SiteEnvironment(site)
    np.testing.assert_allclose(environment.bounds, [[0, 0, 0], [60, 40, 10]])
    assert len(site.obstacles) == 8 and {o.material for o in site.obstacles} == {"metal"}
    tags = environment.tag_points()
    assert len(tags) and not any(o.z[0] < 1.0 < o.z[1] and _inside(o.polygon, tags) for o in site.obstacles)


def _inside(polygon, points) -> bool:
    from shapely import contains_xy
    from shapely.geometry import Polygon

    return bool(contains_xy(Polygon(polygon), points[:, 0], points[:, 1]).any())


def _drawing(path: Path, insunits: int = 6, unit: float = 1.0) -> None:
    # the same plan in metres whatever the unit [m] the drawing's numbers are in
    def scaled(points):
        return [(x / unit, y / unit) for x, y in points]

    document = ezdxf.new("R2010")
    document.header["$INSUNITS"] = insunits
    for layer in ("OUT", "W", "RACK", "DOOR", "NOTES"):
        document.layers.add(layer)
    space = document.modelspace()
    # outline from LINEs, a wall as an old-style POLYLINE, an obstacle as a closed LWPOLYLINE
    for a, b in (((0, 0), (10, 0)), ((10, 0), (10, 6)), ((10, 6), (0, 6)), ((0, 6), (0, 0))):
        space.add_line(*scaled([a, b]), dxfattribs={"layer": "OUT"})
    space.add_polyline2d(scaled([(5, 0), (5, 4)]), dxfattribs={"layer": "W"})
    space.add_lwpolyline(scaled([(1, 1), (2, 1), (2, 2), (1, 2)]), close=True, dxfattribs={"layer": "RACK"})
    space.add_line(*scaled([(5, 1), (5, 2)]), dxfattribs={"layer": "DOOR"})
    space.add_line(*scaled([(0, 3), (0, 4)]), dxfattribs={"layer": "DOOR"})  # in the outer wall x = 0
    space.add_line(*scaled([(0, 0), (99, 99)]), dxfattribs={"layer": "NOTES"})  # not in the layer table: ignored
    document.saveas(path)


LAYERS = {"OUT": {"kind": "outline"}, "W": {"kind": "wall", "material": "brick", "thickness": 0.2},
          "RACK": {"kind": "obstacle", "z": [0, 2]}, "DOOR": {"kind": "door"}}


@pytest.mark.parametrize("insunits, options, factor", [(6, {}, 1.0), (5, {}, 0.01), (4, {}, 0.001), (0, {"units": "cm"}, 0.01),
                                                        (6, {"scale": 0.5}, 0.5)])
def test_dxf_entities_layers_and_units(tmp_path, insunits, options, factor):
    _drawing(tmp_path / "plan.dxf", insunits, unit=factor)
    plan = read_dxf(tmp_path / "plan.dxf", LAYERS, **options)
    assert len(plan["walls"]) == 1 and len(plan["obstacles"]) == 1
    wall = plan["walls"][0]
    np.testing.assert_allclose(wall["points"], np.array([[5, 0], [5, 4]]))
    assert (wall["material"], wall["thickness"]) == ("brick", 0.2)
    np.testing.assert_allclose(sorted(map(tuple, plan["outline"])), sorted(map(tuple, np.array([[0, 0], [10, 0], [10, 6], [0, 6]]))))
    np.testing.assert_allclose(plan["obstacles"][0]["polygon"], np.array([[1, 1], [2, 1], [2, 2], [1, 2]]))
    opening = wall["openings"][0]
    assert opening["position"] == pytest.approx(1.0) and opening["width"] == pytest.approx(1.0)
    assert list(plan["outer_walls_openings"]) == [plan_edge(plan["outline"], (0, 3.5))]


def plan_edge(outline, point) -> int:
    from shapely.geometry import LineString, Point

    distances = [LineString([outline[i], outline[(i + 1) % len(outline)]]).distance(Point(point)) for i in range(len(outline))]
    return int(np.argmin(distances))


def test_site_from_a_dxf_plan_in_yaml(tmp_path):
    _drawing(tmp_path / "plan.dxf")
    (tmp_path / "site.yaml").write_text(json.dumps({"plan": {"file": "plan.dxf", "layers": LAYERS}, "height": 3.0}))
    site = load_site(tmp_path / "site.yaml")
    environment = SiteEnvironment(site)
    # a path through the brick wall above its door: 0.2 m of brick, square on
    effects = environment.path_effects(np.array([[2.0, 1.5, 2.5]]), np.array([[8.0, 1.5, 2.5]]))
    assert effects.crossings[0, 0] == 1
    brick = site.all_materials["brick"]
    assert effects.bias[0, 0] == pytest.approx(0.2 * brick.bias_per_metre)
    # through the door itself: clear
    assert environment.path_effects(np.array([[2.0, 1.5, 1.0]]), np.array([[8.0, 1.5, 1.0]])).is_clear


def test_geojson_plan(tmp_path):
    features = [
        {"type": "Feature", "properties": {"kind": "outline"},
         "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [12, 0], [12, 8], [0, 8], [0, 0]], [[5, 5], [6, 5], [6, 6], [5, 6], [5, 5]]]}},
        {"type": "Feature", "properties": {"kind": "wall", "material": "glass", "thickness": 0.05, "z": [0, 2.5]},
         "geometry": {"type": "LineString", "coordinates": [[8, 0], [8, 4], [12, 4]]}},
        {"type": "Feature", "properties": {"kind": "obstacle", "material": "wooden-shelf", "z": [0, 1.8]},
         "geometry": {"type": "Polygon", "coordinates": [[[1, 1], [3, 1], [3, 2], [1, 2], [1, 1]]]}},
        {"type": "Feature", "properties": {"kind": "window", "z": [1.0, 2.0]},
         "geometry": {"type": "LineString", "coordinates": [[9, 4], [11, 4]]}},
    ]
    (tmp_path / "plan.geojson").write_text(json.dumps({"type": "FeatureCollection", "features": features}))
    plan = read_geojson(tmp_path / "plan.geojson")
    assert len(plan["holes"]) == 1 and sorted(plan["holes"][0]) == [(5.0, 5.0), (5.0, 6.0), (6.0, 5.0), (6.0, 6.0)]
    wall = plan["walls"][0]
    assert wall["z"] == [0, 2.5] and wall["material"] == "glass"
    # the window runs 9 → 11 m along y = 4: 5 m and 7 m along the polyline (4 m up, then along x)
    assert wall["openings"] == [{"kind": "window", "z": [1.0, 2.0], "position": 5.0, "width": 2.0}]
    (tmp_path / "site.yaml").write_text(json.dumps({"plan": {"file": "plan.geojson"}}))
    site = load_site(tmp_path / "site.yaml")
    assert len(site.holes) == 1 and site.obstacles[0].z == (0.0, 1.8)
