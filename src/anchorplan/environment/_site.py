"""The ``site:`` of a scenario: a floor plan with walls, openings, obstacles, rooms and places.

Coordinates are plan coordinates x, y [m] and heights z [m]; the floor is at ``floor`` and each
room's ceiling ``height`` above it. The ``outline`` is the centre line of the outer walls; anchors
on them are mounted on their inner face. Geometry checks (self-intersections, walls outside the
plan, openings wider than their wall, unknown materials) run when the model is built, each a
one-line :class:`~anchorplan.InputError` naming the field.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationInfo, model_validator

from anchorplan.environment._materials import DEFAULT_MATERIALS, Material
from anchorplan.models._types import Coordinate, Flag, Name, NonNegative, Point, PositiveMetres

#: A plan point (x, y) [m].
PlanPoint = tuple[Coordinate, Coordinate]

#: Heights of openings without a ``z`` [m above the floor]: a door from the floor to 2.1 m, a window 0.9–2.1 m.
OPENING_HEIGHTS = {"door": (0.0, 2.1), "window": (0.9, 2.1)}


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)


def _ordered(value: tuple[float, float]) -> tuple[float, float]:
    if not value[0] < value[1]:
        raise ValueError(f"height range [{value[0]}, {value[1]}]: the low end must be below the high end")
    return value


#: A height range (z_low, z_high) [m], z_low < z_high.
HeightRange = Annotated[tuple[Coordinate, Coordinate], AfterValidator(_ordered)]


class Opening(_Frozen):
    """A door or window in a wall: paths through it cross nothing."""

    kind: Literal["door", "window"] = Field(default="door", description="'door' or 'window' (sets the default heights).")
    position: NonNegative = Field(description="Distance along the wall from its first point to the opening's near edge [m].")
    width: PositiveMetres = Field(description="Width of the opening along the wall [m].")
    z: HeightRange | None = Field(
        default=None, description="Heights z of the opening [m]; default a door 0–2.1 m, a window 0.9–2.1 m above the floor."
    )


class Wall(_Frozen):
    """An interior wall: a segment or polyline (centre line) with a thickness and a material."""

    id: Name | None = Field(default=None, description="Name of the wall in labels ('wall:<id>'); default 'w<index>'.")
    points: tuple[PlanPoint, ...] = Field(min_length=2, description="Centre line: two or more plan points [m].")
    thickness: PositiveMetres = Field(default=0.1, description="Wall thickness [m].")
    material: Name = Field(default="partition", description="Material name (defaults or the site's materials).")
    z: HeightRange | None = Field(default=None, description="Heights the wall spans [m]; default floor to ceiling.")
    openings: tuple[Opening, ...] = Field(default=(), description="Doors and windows, placed along the polyline.")
    mountable: Flag = Field(default=True, description="Whether anchors may be mounted on its faces.")


class OuterWalls(_Frozen):
    """The walls along the outline and the holes' rings."""

    thickness: PositiveMetres = Field(default=0.25, description="Thickness of the outer walls [m].")
    material: Name = Field(default="concrete", description="Material of the outer walls.")
    openings: dict[int, tuple[Opening, ...]] = Field(
        default_factory=dict, description="Openings per outline edge index (edge i runs from point i to point i + 1) [m]."
    )


class Room(_Frozen):
    """A room whose ceiling differs from the site's."""

    name: Name = Field(description="Room name.")
    polygon: tuple[PlanPoint, ...] = Field(min_length=3, description="Room outline [m].")
    height: PositiveMetres = Field(description="Ceiling height above the floor in this room [m].")


class Obstacle(_Frozen):
    """A prism on the path: rack, machine, pillar, shelf."""

    id: Name | None = Field(default=None, description="Name in messages; default 'o<index>'.")
    polygon: tuple[PlanPoint, ...] = Field(min_length=3, description="Footprint, a simple polygon [m].")
    z: HeightRange = Field(description="Heights the obstacle spans [m].")
    material: Name = Field(default="metal", description="Material name.")


class TagArea(_Frozen):
    """Where tags are localized: a polygon (default the whole plan) at heights, on a grid."""

    polygon: tuple[PlanPoint, ...] | None = Field(default=None, min_length=3, description="Region [m]; default the whole plan.")
    heights: tuple[Coordinate, ...] = Field(default=(1.0,), min_length=1, description="Tag heights z [m].")
    spacing: PositiveMetres = Field(default=1.0, description="Grid spacing [m]; points are cell centres of the region's bounding box.")


class WallPlaces(_Frozen):
    """Anchor places along walls, on their faces, at heights and a spacing."""

    walls: Literal["all", "outer", "interior"] | tuple[Name, ...] = Field(
        default="all", description="Which walls: 'all', 'outer', 'interior', or a list of wall ids ('outline.<i>' for outer edges)."
    )
    heights: tuple[Coordinate, ...] = Field(default=(2.5,), min_length=1, description="Mounting heights z [m].")
    spacing: PositiveMetres = Field(default=2.0, description="Spacing along each wall face [m]; both ends included.")


class CeilingPlaces(_Frozen):
    """Anchor places on the ceiling, on a grid."""

    spacing: PositiveMetres = Field(default=2.0, description="Grid spacing [m] (cell centres of the plan's bounding box).")
    drop: NonNegative = Field(default=0.0, description="Distance below the ceiling [m].")


class SiteAnchorPlaces(_Frozen):
    """The places anchors may be mounted on a site."""

    walls: tuple[WallPlaces, ...] = Field(default_factory=lambda: (WallPlaces(),), description="Places along wall faces.")
    ceiling: CeilingPlaces | None = Field(default=None, description="A ceiling grid; none by default.")
    points: tuple[Point, ...] = Field(default=(), description="Explicit places (x, y, z) [m].")


class KeepOut(_Frozen):
    """A zone where no anchor may be mounted."""

    polygon: tuple[PlanPoint, ...] = Field(min_length=3, description="Zone [m].")
    z: HeightRange | None = Field(default=None, description="Heights of the zone [m]; default all.")


class Layer(_Frozen):
    """What the entities of one drawing layer are."""

    kind: Literal["wall", "obstacle", "outline", "door", "window"] = Field(description="What the layer holds.")
    material: Name | None = Field(default=None, description="Material of its walls / obstacles; default the kind's default.")
    thickness: PositiveMetres | None = Field(default=None, description="Thickness of its walls [m]; default 0.1 m.")
    z: HeightRange | None = Field(default=None, description="Heights of its walls, obstacles or openings [m].")


class PlanFile(_Frozen):
    """A floor plan drawing to import: DXF (with a layer table) or GeoJSON."""

    file: str = Field(min_length=1, description="Path of the .dxf or .geojson file, relative to the scenario file.")
    layers: dict[str, Layer] = Field(default_factory=dict, description="DXF layer name → what it holds; other layers are ignored.")
    units: Literal["m", "cm", "mm", "in", "ft"] | None = Field(
        default=None, description="Drawing units; default the DXF's $INSUNITS, else metres."
    )
    scale: PositiveMetres | None = Field(default=None, description="Metres per drawing unit [m]; replaces units.")


def _material_entries(materials: Any) -> Any:
    # the key names the material: {glass-door: {bias: 0.05}} needs no name inside
    if not isinstance(materials, dict):
        return materials
    return {key: ({"name": key, **value} if isinstance(value, dict) and "name" not in value else value)
            for key, value in materials.items()}


class Site(_Frozen):
    """A floor plan: outline (holes allowed), walls, openings, obstacles, rooms, tag regions, anchor places."""

    plan: PlanFile | None = Field(
        default=None,
        description="A drawing to import walls, obstacles, doors and the outline from; read when the site loads, "
        "its contents become the fields below (so a saved site holds them, and `drawing` names the file).",
    )
    drawing: str = Field(default="", description="The drawing the plan was imported from (informative; set on import).")
    outline: tuple[PlanPoint, ...] = Field(min_length=3, description="Outer boundary: centre line of the outer walls [m].")
    holes: tuple[tuple[PlanPoint, ...], ...] = Field(default=(), description="Holes in the plan (courtyards, shafts) [m].")
    floor: Coordinate = Field(default=0.0, description="Height of the floor [m].")
    height: PositiveMetres = Field(default=3.0, description="Ceiling height above the floor [m] (rooms may differ).")
    outer_walls: OuterWalls = Field(default_factory=OuterWalls, description="Thickness, material, openings of the outer walls.")
    rooms: tuple[Room, ...] = Field(default=(), description="Rooms with their own ceiling height.")
    walls: tuple[Wall, ...] = Field(default=(), description="Interior walls.")
    obstacles: tuple[Obstacle, ...] = Field(default=(), description="Obstacles (prisms).")
    tag_regions: tuple[TagArea, ...] = Field(default_factory=lambda: (TagArea(),), min_length=1, description="Where tags are localized.")
    anchor_places: SiteAnchorPlaces = Field(default_factory=SiteAnchorPlaces, description="Where anchors may be mounted.")
    keep_out: tuple[KeepOut, ...] = Field(default=(), description="Zones where no anchor may be mounted.")
    materials: dict[Name, Material] = Field(
        default_factory=dict, description="Materials by name: added to the defaults, or replacing a default of the same name."
    )

    @model_validator(mode="before")
    @classmethod
    def _import_plan(cls, data: Any, info: ValidationInfo) -> Any:
        if not isinstance(data, dict):
            return data
        data = dict(data)
        if "materials" in data:
            data["materials"] = _material_entries(data["materials"])
        if isinstance(data.get("plan"), dict):
            from anchorplan.environment._plan_files import merge_plan

            data = merge_plan(data, (info.context or {}).get("base_dir", "."))
        return data

    @model_validator(mode="after")
    def _geometry(self) -> "Site":
        from anchorplan.environment._site_checks import check_site

        check_site(self)
        return self

    @property
    def all_materials(self) -> dict[str, Material]:
        """The defaults with the site's own materials merged in, by name."""
        return {**DEFAULT_MATERIALS, **self.materials}

    def ceiling_of(self, room: Room | None) -> float:
        """Height of the ceiling [m] (absolute z) of ``room``, or of the site where none."""
        return self.floor + (room.height if room is not None else self.height)

    def opening_heights(self, opening: Opening) -> tuple[float, float]:
        """Absolute heights [m] of an opening."""
        low, high = opening.z if opening.z is not None else OPENING_HEIGHTS[opening.kind]
        return (low, high) if opening.z is not None else (self.floor + low, self.floor + high)

    @property
    def top(self) -> float:
        """The highest ceiling [m]."""
        return max([self.ceiling_of(None)] + [self.ceiling_of(room) for room in self.rooms])

    @property
    def wall_ids(self) -> list[str]:
        """Ids of the interior walls, defaults filled in."""
        return [wall.id or f"w{index}" for index, wall in enumerate(self.walls)]


def load_site(path: str) -> Site:
    """A :class:`Site` from a YAML file of its fields; relative plan files start at its folder."""
    from pathlib import Path

    from anchorplan.models._loading import read_yaml, validate_model

    return validate_model(Site, read_yaml(path), str(path), context={"base_dir": str(Path(path).parent)})
