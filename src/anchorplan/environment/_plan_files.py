"""Floor plans from drawings: DXF (a layer table says what each layer holds) and GeoJSON.

Both readers return fields of a :class:`~anchorplan.environment.Site` (``outline``, ``holes``,
``walls``, ``obstacles``, ``outer_walls.openings``) as plain lists, in metres; a site's
``plan: {file: …}`` merges them with what the scenario gives itself.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from pydantic import ValidationError

from anchorplan._errors import InputError

#: Metres per drawing unit for the DXF header's $INSUNITS codes and the ``units`` names.
INSUNITS = {0: 1.0, 1: 0.0254, 2: 0.3048, 4: 0.001, 5: 0.01, 6: 1.0}
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}
#: How far a door's end may lie from a wall's centre line and still be on it [m].
ON_WALL = 0.05
DEFAULTS = {"wall": ("partition", 0.1), "obstacle": ("metal", None)}


def _layer_specs(layers: Mapping[str, Any], field: str) -> dict[str, Any]:
    from anchorplan.environment._site import Layer
    from anchorplan.models._loading import first_error

    specs = {}
    for name, spec in layers.items():
        try:
            specs[name] = spec if isinstance(spec, Layer) else Layer.model_validate(spec)
        except ValidationError as exc:
            error = first_error(exc)
            raise InputError(f"{field}.{name}.{error.field}", error.value, error.reason) from None
    return specs


def _existing(path: str | Path, field: str) -> Path:
    path = Path(path)
    if not path.exists():
        raise InputError(field, str(path), "no such file")
    if path.is_dir():
        raise InputError(field, str(path), "is a folder, not a file")
    return path


def read_dxf(path: str | Path, layers: Mapping[str, Any], units: str | None = None, scale: float | None = None,
             heights: tuple[float, float] = (0.0, 3.0), field: str = "site.plan") -> dict[str, Any]:
    """Walls, obstacles, openings and the outline of a DXF drawing.

    Parameters
    ----------
    path : str or Path
        The ``.dxf`` file.
    layers : mapping
        Layer name → ``{kind: wall | obstacle | outline | door | window, material, thickness [m], z [m]}``;
        layers not named are ignored. LINE, LWPOLYLINE and POLYLINE entities are read.
    units : {'m', 'cm', 'mm', 'in', 'ft'}, optional
        Drawing units; default the header's ``$INSUNITS`` (unitless: metres).
    scale : float, optional
        Metres per drawing unit [m]; replaces ``units``.
    heights : (2,) floats [m]
        Height range of obstacles whose layer gives none.

    Returns
    -------
    dict
        Site fields: ``outline`` (the largest ring of the outline layers), ``holes`` (rings inside
        it), ``walls``, ``obstacles`` and ``outer_walls_openings`` (edge → openings).
    """
    import ezdxf

    path = _existing(path, f"{field}.file")
    specs = _layer_specs(layers, f"{field}.layers")
    try:
        document = ezdxf.readfile(str(path))
    except (OSError, ezdxf.DXFError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(f"{field}.file", str(path), f"is not a readable DXF drawing: {' '.join(str(exc).split())[:120]}") from None
    present = {layer.dxf.name for layer in document.layers}
    for name in specs:
        if name not in present:
            raise InputError(f"{field}.layers.{name}", name, f"no such layer in the drawing; it has: {', '.join(sorted(present))}")
    factor = scale if scale is not None else UNITS[units] if units is not None else INSUNITS.get(document.header.get("$INSUNITS", 0))
    if factor is None:
        raise InputError(f"{field}.units", document.header.get("$INSUNITS"), "the drawing's $INSUNITS is not m, cm, mm, in or ft: state units or scale")
    shapes: list[tuple[str, list[tuple[float, float]], bool]] = []
    for entity in document.modelspace():
        layer = entity.dxf.layer
        if layer not in specs:
            continue
        kind = entity.dxftype()
        if kind == "LINE":
            points, closed = [tuple(entity.dxf.start)[:2], tuple(entity.dxf.end)[:2]], False
        elif kind == "LWPOLYLINE":
            points, closed = [tuple(p) for p in entity.get_points("xy")], bool(entity.closed)
        elif kind == "POLYLINE":
            points, closed = [tuple(v.dxf.location)[:2] for v in entity.vertices], bool(entity.is_closed)
        else:
            continue
        shapes.append((layer, [(float(x) * factor, float(y) * factor) for x, y in points], closed))
    return _assemble(shapes, specs, heights, field)


def read_geojson(path: str | Path, scale: float = 1.0, heights: tuple[float, float] = (0.0, 3.0),
                 field: str = "site.plan") -> dict[str, Any]:
    """Walls, obstacles, openings and the outline of a GeoJSON plan (local coordinates [m]).

    Each feature's ``properties`` say ``kind`` (outline | wall | obstacle | door | window), and
    optionally ``material``, ``thickness`` [m] and ``z`` [m] (a height range). Polygons give the
    outline (its inner rings holes) and obstacles; LineStrings give walls, doors and windows.
    ``scale`` [m] per coordinate unit. Returns site fields as :func:`read_dxf`.
    """
    path = _existing(path, f"{field}.file")
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
        features = document["features"] if document.get("type") == "FeatureCollection" else [document]
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, AttributeError, KeyError, TypeError) as exc:
        raise InputError(f"{field}.file", str(path), f"is not a GeoJSON feature collection: {str(exc)[:120]}") from None
    shapes, specs = [], {}
    for index, feature in enumerate(features):
        where = f"{field}.file[features {index}]"
        try:
            geometry, properties = feature["geometry"], feature.get("properties") or {}
            kind, coordinates = geometry["type"], geometry["coordinates"]
        except (KeyError, TypeError):
            raise InputError(where, None, "a feature needs a geometry with type and coordinates") from None
        spec = {key: properties[key] for key in ("kind", "material", "thickness", "z") if key in properties}
        name = f"feature{index}"
        specs.update(_layer_specs({name: spec}, where.replace(f"[features {index}]", ".features")))
        try:
            if kind == "Polygon":
                for number, ring in enumerate(coordinates):
                    points = [(float(x) * scale, float(y) * scale) for x, y, *_ in ring]
                    # a polygon's inner rings are holes of the outline, and cut nothing else
                    if number == 0 or spec.get("kind") == "outline":
                        shapes.append((name, points, True))
            elif kind == "LineString":
                shapes.append((name, [(float(x) * scale, float(y) * scale) for x, y, *_ in coordinates], False))
            else:
                raise InputError(f"{where}.geometry.type", kind, "only Polygon and LineString features are read")
        except (TypeError, ValueError):
            raise InputError(f"{where}.geometry.coordinates", None, "coordinates must be [x, y] pairs of numbers") from None
    return _assemble(shapes, specs, heights, field)


def _ring(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    # a closed ring without its repeated last point
    return points[:-1] if len(points) > 1 and points[0] == points[-1] else points


def _assemble(shapes, specs, heights, field) -> dict[str, Any]:
    from shapely.geometry import LineString, Polygon
    from shapely.ops import polygonize

    outline_lines = [LineString(p + ([p[0]] if closed else [])) for layer, p, closed in shapes if specs[layer].kind == "outline"]
    walls, obstacles, doors = [], [], []
    counts: dict[str, int] = {}
    for layer, points, closed in shapes:
        spec = specs[layer]
        number = counts[layer] = counts.get(layer, -1) + 1
        if spec.kind == "wall":
            material, thickness = DEFAULTS["wall"]
            wall = {"id": f"{layer}.{number}", "points": points + ([points[0]] if closed and points[0] != points[-1] else []),
                    "thickness": spec.thickness or thickness, "material": spec.material or material}
            if spec.z is not None:
                wall["z"] = list(spec.z)
            walls.append(wall)
        elif spec.kind == "obstacle":
            obstacles.append({"id": f"{layer}.{number}", "polygon": _ring(points), "z": list(spec.z or heights),
                              "material": spec.material or DEFAULTS["obstacle"][0]})
        elif spec.kind in ("door", "window"):
            doors.append((layer, spec, points))
    plan: dict[str, Any] = {"walls": walls, "obstacles": obstacles}
    if outline_lines:
        rings = sorted(polygonize(outline_lines), key=lambda ring: -ring.area)
        if not rings:
            raise InputError(f"{field}.layers", None, "the outline layers hold no closed ring")
        outline = rings[0]
        plan["outline"] = [tuple(p) for p in np.asarray(outline.exterior.coords)[:-1]]
        shell = Polygon(outline.exterior)
        plan["holes"] = [[tuple(p) for p in np.asarray(r.exterior.coords)[:-1]] for r in rings[1:]
                         if shell.contains(r.representative_point())]
    _place_openings(plan, doors, field)
    return plan


def _place_openings(plan: dict[str, Any], doors, field: str) -> None:
    # a door or window drawn as a segment across (along) the wall it opens
    from shapely.geometry import LineString, Point

    hosts = [(wall, LineString(wall["points"])) for wall in plan["walls"]]
    outline = plan.get("outline")
    edges = []
    if outline is not None:
        edges = [(i, LineString([outline[i], outline[(i + 1) % len(outline)]])) for i in range(len(outline))]
    openings: dict[int, list[dict[str, Any]]] = {}
    for layer, spec, points in doors:
        ends = [Point(points[0]), Point(points[-1])]
        opening = {"kind": spec.kind}
        if spec.z is not None:
            opening["z"] = list(spec.z)
        for wall, line in hosts:
            if all(line.distance(end) <= max(ON_WALL, wall["thickness"] / 2.0) for end in ends):
                along = sorted(line.project(end) for end in ends)
                wall.setdefault("openings", []).append({**opening, "position": along[0], "width": along[1] - along[0]})
                break
        else:
            for edge, line in edges:
                if all(line.distance(end) <= ON_WALL for end in ends):
                    along = sorted(line.project(end) for end in ends)
                    openings.setdefault(edge, []).append({**opening, "position": along[0], "width": along[1] - along[0]})
                    break
            else:
                raise InputError(f"{field}.layers.{layer}", [list(points[0]), list(points[-1])], f"this {spec.kind} lies on no wall")
    if openings:
        plan["outer_walls_openings"] = openings


def merge_plan(data: dict[str, Any], base_dir: str | Path) -> dict[str, Any]:
    """The site's fields with its ``plan`` drawing read and merged in.

    The scenario's own ``outline`` wins over the drawing's; walls, obstacles and openings add up.
    The result has no ``plan`` (its contents are now fields) and names the file in ``drawing``.
    """
    from anchorplan.environment._site import PlanFile
    from anchorplan.models._loading import first_error

    try:
        spec = PlanFile.model_validate(data["plan"])
    except ValidationError as exc:
        error = first_error(exc)
        raise InputError(f"site.plan.{error.field}", error.value, error.reason) from None
    path = Path(spec.file)
    path = path if path.is_absolute() else Path(base_dir) / path
    floor = data.get("floor", 0.0)
    height = data.get("height", 3.0)
    heights = (floor, floor + height) if all(isinstance(v, (int, float)) for v in (floor, height)) else (0.0, 3.0)
    suffix = path.suffix.lower()
    if suffix == ".dxf":
        if not spec.layers:
            raise InputError("site.plan.layers", None, "a DXF plan needs a layer table: {layer: {kind: wall | obstacle | outline | door | window}}")
        plan = read_dxf(path, spec.layers, spec.units, spec.scale, heights)
    elif suffix in (".geojson", ".json"):
        if spec.layers:
            raise InputError("site.plan.layers", None, "a GeoJSON plan says what each feature is in its properties; layers are for DXF")
        plan = read_geojson(path, spec.scale or UNITS[spec.units or "m"], heights)
    else:
        raise InputError("site.plan.file", spec.file, "must be a .dxf or .geojson file")
    # the drawing is read once: the site keeps what it held, so a dumped site reloads without it
    merged = {key: value for key, value in data.items() if key != "plan"}
    merged["drawing"] = str(spec.file)
    if "outline" not in merged:
        if "outline" not in plan:
            raise InputError("site.outline", None, "missing: give an outline, or an 'outline' layer in the drawing")
        merged["outline"] = plan["outline"]
        merged["holes"] = list(merged.get("holes", [])) + plan["holes"]
    merged["walls"] = plan["walls"] + list(merged.get("walls", []))
    merged["obstacles"] = plan["obstacles"] + list(merged.get("obstacles", []))
    if "outer_walls_openings" in plan:
        outer = dict(merged.get("outer_walls") or {})
        given = dict(outer.get("openings") or {})
        for edge, found in plan["outer_walls_openings"].items():
            given[edge] = list(given.get(edge, [])) + found
        outer["openings"] = given
        merged["outer_walls"] = outer
    return merged
