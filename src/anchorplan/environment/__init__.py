"""Environments: the empty box and floor plans (sites) with walls, openings and obstacles.

An :class:`Environment` says what is inside, its bounding box, and what lies on each straight
anchor–tag path (:meth:`Environment.path_effects`). A :class:`Site` is the ``site:`` of a
scenario; :class:`SiteEnvironment` turns it into an environment.
"""

# The scenario model imports this package, and this package's Material uses the device model:
# loading anchorplan.models first lets either be imported first without a circular import.
import anchorplan.models  # noqa: F401  (isort: skip)
from anchorplan.environment._base import BoxEnvironment, Environment
from anchorplan.environment._effects import PathEffects
from anchorplan.environment._materials import DEFAULT_MATERIALS, Material, dielectric
from anchorplan.environment._site import (
    CeilingPlaces,
    KeepOut,
    Layer,
    Obstacle,
    Opening,
    OuterWalls,
    PlanFile,
    Room,
    Site,
    SiteAnchorPlaces,
    TagArea,
    Wall,
    WallPlaces,
    load_site,
)
from anchorplan.environment._site_environment import SiteEnvironment

__all__ = [
    "DEFAULT_MATERIALS",
    "BoxEnvironment",
    "CeilingPlaces",
    "Environment",
    "KeepOut",
    "Layer",
    "Material",
    "Obstacle",
    "Opening",
    "OuterWalls",
    "PathEffects",
    "PlanFile",
    "Room",
    "Site",
    "SiteAnchorPlaces",
    "SiteEnvironment",
    "TagArea",
    "Wall",
    "WallPlaces",
    "dielectric",
    "load_site",
    "read_dxf",
    "read_geojson",
]


def __getattr__(name: str):
    # the drawing readers pull in ezdxf: only when asked for
    if name in ("read_dxf", "read_geojson"):
        from anchorplan.environment import _plan_files

        return getattr(_plan_files, name)
    raise AttributeError(f"module 'anchorplan.environment' has no attribute {name!r}")
