"""The experiment file: a measured (or to-be-measured) setup to compare with the simulator.

An experiment names the anchors, the device model, the solver and either a *static* part
(known tag points, ranges measured at each) or a *dynamic* part (a ground-truth trajectory and
ranges taken while moving, with optional waypoints where the tag stood still and straight path
segments). Without measurement files it is a prediction: only the simulated side is produced.
Relative file paths start at the experiment file's folder.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)

from anchorplan.models._device import DeviceModel
from anchorplan.validation._numbers import (
    MAX_COORDINATE,
    MAX_REALISATIONS,
    MAX_REPEATS,
    MAX_SEED,
    Coordinate,
    Count,
    Flag,
    PositiveReal,
    Real,
)


def _as_xyz(value: Any) -> Any:
    """Accept ``[x, y, z]`` or ``{x: .., y: .., z: ..}`` for a position."""
    if isinstance(value, dict) and set(value) == {"x", "y", "z"}:
        return (value["x"], value["y"], value["z"])
    return value


Position = Annotated[tuple[Coordinate, Coordinate, Coordinate], BeforeValidator(_as_xyz)]
"""(x, y, z) [m], each finite with |value| ≤ MAX_COORDINATE."""
PositiveSeconds = PositiveReal


def _string_ids(value: Any, what: str) -> Any:
    """Ids as strings (YAML reads ``1:`` as a number); two keys that read the same are refused."""
    if not isinstance(value, dict):
        return value
    out: dict[str, Any] = {}
    original: dict[str, Any] = {}
    for key, item in value.items():
        name = str(key)
        if name in out:
            raise ValueError(f"{what} ids {original[name]!r} and {key!r} are both {name!r}; give each a distinct id")
        out[name], original[name] = item, key
    return out


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


def _resolve_file(value: str | None, info: ValidationInfo) -> str | None:
    if value is None:
        return None
    path = Path(value)
    base = Path((info.context or {}).get("base_dir", "."))
    return str(path if path.is_absolute() else base / path)


class Box(_Frozen):
    """An axis-aligned box: the solver's search domain."""

    minimum: Position = Field(description=f"Corner with the smallest x, y, z [m], each |value| ≤ {MAX_COORDINATE:g}.")
    maximum: Position = Field(description=f"Corner with the largest x, y, z [m], each |value| ≤ {MAX_COORDINATE:g}.")

    @model_validator(mode="after")
    def _ordered(self) -> "Box":
        if any(high < low for low, high in zip(self.minimum, self.maximum)):
            raise ValueError(f"maximum {list(self.maximum)} is below minimum {list(self.minimum)} on some axis")
        return self

    @property
    def environment(self):
        """The box as an environment (:class:`~anchorplan.environment.BoxEnvironment`)."""
        from anchorplan.environment import BoxEnvironment

        return BoxEnvironment(np.asarray(self.minimum, float), np.asarray(self.maximum, float))


class SimulationSettings(_Frozen):
    """How the simulated side is drawn."""

    repeats: Count = Field(
        default=100, ge=1, le=MAX_REPEATS,
        description="Simulated localizations per static point or waypoint when no measurement gives the count [-], "
        f"1 … {MAX_REPEATS}.",
    )
    bias_mode: Literal["per-pair", "per-measurement"] = Field(
        default="per-pair",
        description="Accuracy draw once per anchor–tag pair (shared by the repeats at a point) or per measurement.",
    )
    bias_realisations: Count = Field(
        default=30, ge=1, le=MAX_REALISATIONS,
        description=f"Independent draws of the per-pair accuracy term at each static point or waypoint [-], 1 … {MAX_REALISATIONS}. "
        "The simulated uncertainty of a point's mean error is k times the spread of the realisation "
        "means; with 1 it is the paper's k·s/√n of one simulated experiment.",
    )
    run_realisations: Count = Field(
        default=1, ge=1, le=MAX_REALISATIONS,
        description=f"Independent simulated runs R of a dynamic experiment [-], 1 … {MAX_REALISATIONS}: each its own "
        "draw of the per-anchor accuracy offsets, noise and outliers along the same epochs; the simulated "
        "error statistics pool the R runs and, with R ≥ 2, a path's simulated band is the prediction "
        "interval of one run's line from the R runs' spread.",
    )
    seed: Count = Field(default=0, ge=0, le=MAX_SEED, description="Seed of the simulated ranges [-], 0 … 2⁶⁴ − 1.")


class Comparison(_Frozen):
    """How measured and simulated results are compared."""

    coverage_factor: Real = Field(
        default=3.0, gt=0.0,
        description="k of the expanded uncertainties of mean errors [-]; the paper's 3 is ≈ 99.7 %.",
    )
    path_confidence: Real = Field(
        default=0.95, gt=0.0, lt=1.0, description="Confidence level of the path line-fit bands [-]; the paper's 95 %."
    )


class Waypoint(_Frozen):
    """A place where the tag stood still during a dynamic run."""

    x: Coordinate = Field(description=f"x [m], |x| ≤ {MAX_COORDINATE:g}.")
    y: Coordinate = Field(description=f"y [m], |y| ≤ {MAX_COORDINATE:g}.")
    z: Coordinate = Field(description=f"z [m], |z| ≤ {MAX_COORDINATE:g} (replaced by tag_height in a planar experiment).")
    start_time: Real | None = Field(default=None, description="Start of the stop [s], on the measurements' clock; finite.")
    end_time: Real | None = Field(default=None, description="End of the stop [s]; with start_time, picks the epochs; finite.")

    @model_validator(mode="before")
    @classmethod
    def _shorthand(cls, value: Any) -> Any:
        if isinstance(value, (list, tuple)) and len(value) == 3:
            return {"x": value[0], "y": value[1], "z": value[2]}
        return value

    @model_validator(mode="after")
    def _times(self) -> "Waypoint":
        if (self.start_time is None) != (self.end_time is None):
            raise ValueError("give both start_time and end_time, or neither")
        if self.start_time is not None and self.end_time is not None and self.end_time <= self.start_time:
            raise ValueError(f"end_time {self.end_time} must be after start_time {self.start_time}")
        return self

    @property
    def position(self) -> tuple[float, float, float]:
        """(x, y, z) [m]."""
        return (self.x, self.y, self.z)


class PathSegment(_Frozen):
    """A straight stretch of a dynamic run, compared by line fits (paper Fig. 8)."""

    model_config = ConfigDict(frozen=True, extra="forbid", populate_by_name=True)

    start: str | Position = Field(alias="from", description="Start: a waypoint id or a position [m].")
    end: str | Position = Field(alias="to", description="End: a waypoint id or a position [m].")
    start_time: Real | None = Field(default=None, description="Only epochs from this time [s]; finite.")
    end_time: Real | None = Field(default=None, description="Only epochs up to this time [s]; finite.")


class Route(_Frozen):
    """A planned route through the waypoints, for a prediction without measurements."""

    speed: PositiveReal = Field(default=0.5, description="Tag speed along the paths [m/s], finite, > 0.")
    sample_interval: PositiveSeconds = Field(default=0.1, description="Time between localizations [s], finite, > 0.")
    waypoint_repeats: Count = Field(
        default=100, ge=1, le=MAX_REPEATS, description=f"Localizations while standing at each waypoint [-], 1 … {MAX_REPEATS}."
    )
    order: tuple[str, ...] | None = Field(default=None, description="Waypoint ids in route order; default: file order.")
    closed: Flag = Field(default=True, description="Return from the last waypoint to the first.")


class StaticSetup(_Frozen):
    """Static experiment: ranges measured with the tag at known points (paper Sec. IV-C-1)."""

    points: dict[str, Position] = Field(
        min_length=1, description=f"Tag points: id → (x, y, z) [m], each |value| ≤ {MAX_COORDINATE:g}."
    )
    measurements: str | None = Field(
        default=None,
        description="CSV with columns point, anchor, range [m] and optionally sample (groups one epoch); "
        "absent: prediction only.",
    )

    _files = field_validator("measurements")(_resolve_file)

    @field_validator("points", mode="before")
    @classmethod
    def _point_ids(cls, value: Any) -> Any:
        return _string_ids(value, "point")


class DynamicSetup(_Frozen):
    """Dynamic experiment: a moving tag with ground truth (paper Sec. IV-C-2)."""

    trajectory: str | None = Field(default=None, description="Ground-truth CSV: time [s], x, y, z [m], time increasing.")
    measurements: str | None = Field(default=None, description="Ranges CSV: time [s], anchor, range [m].")
    epoch_window: PositiveSeconds = Field(
        default=0.05,
        description="Longest time spanned by the ranges of one epoch [s], finite, > 0 (see the epoch rule in the docs).",
    )
    waypoints: dict[str, Waypoint] = Field(default_factory=dict, description="Waypoints: id → position [m] and stop times [s].")
    waypoint_radius: PositiveReal = Field(
        default=0.25,
        description="Without stop times, epochs whose true position is within this distance of the waypoint belong to it [m].",
    )
    paths: dict[str, PathSegment] = Field(default_factory=dict, description="Straight path segments: id → from, to.")
    corridor: PositiveReal = Field(
        default=1.0, description="Epochs farther than this from a path's line (true position) are not on it [m]."
    )
    route: Route | None = Field(default=None, description="Planned route for a prediction without measurement files.")

    _files = field_validator("trajectory", "measurements")(_resolve_file)

    @field_validator("waypoints", "paths", mode="before")
    @classmethod
    def _ids(cls, value: Any, info: ValidationInfo) -> Any:
        return _string_ids(value, "waypoint" if info.field_name == "waypoints" else "path")

    @model_validator(mode="after")
    def _consistent(self) -> "DynamicSetup":
        if (self.trajectory is None) != (self.measurements is None):
            raise ValueError("give both trajectory and measurements, or neither (a prediction from the route)")
        if self.trajectory is None:
            if self.route is None:
                raise ValueError("a dynamic prediction without measurement files needs a route")
            order = self.route.order or tuple(self.waypoints)
            if len(order) < 2:
                raise ValueError("a route needs at least two waypoints")
            unknown = [w for w in order if w not in self.waypoints]
            if unknown:
                raise ValueError(f"route.order names unknown waypoint {unknown[0]!r}")
        for name, path in self.paths.items():
            for end in (path.start, path.end):
                if isinstance(end, str) and end not in self.waypoints:
                    raise ValueError(f"path {name!r} names unknown waypoint {end!r}")
        return self

    def path_ends(self, name: str) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Start and end position [m] of path ``name``."""
        path = self.paths[name]

        def where(end: str | tuple[float, float, float]) -> tuple[float, float, float]:
            return self.waypoints[end].position if isinstance(end, str) else end

        return where(path.start), where(path.end)


class Experiment(_Frozen):
    """A validation experiment (static or dynamic), measured or to be predicted."""

    name: str = Field(default="experiment", description="Short name, used in reports.")
    description: str = Field(default="", description="Free text: where, when, what was measured.")
    anchors: dict[str, Position] = Field(
        min_length=3, description=f"Anchors: id → (x, y, z) [m], each |value| ≤ {MAX_COORDINATE:g}; ids distinct."
    )
    device: DeviceModel = Field(
        description="Device model: a preset name, {file: path, condition: name}, or the fields of a device file."
    )
    solver: str = Field(default="levenberg-marquardt", description="Positioning algorithm, as in a scenario.")
    start: Literal["linear", "centroid"] = Field(default="linear", description="Solver start point method.")
    solver_options: dict[str, Any] = Field(default_factory=dict, description="Options passed to the solver (e.g. multistart).")
    domain: Box | None = Field(default=None, description="Search box of the solver [m]; none: unbounded.")
    tag_height: Coordinate | None = Field(
        default=None,
        description=f"Known, fixed tag height [m], |value| ≤ {MAX_COORDINATE:g}: the experiment is planar, solved and scored in 2-D.",
    )
    simulation: SimulationSettings = Field(default_factory=SimulationSettings, description="The simulated side.")
    comparison: Comparison = Field(default_factory=Comparison, description="Compatibility settings.")
    static: StaticSetup | None = Field(default=None, description="Static experiment.")
    dynamic: DynamicSetup | None = Field(default=None, description="Dynamic experiment.")

    @field_validator("anchors", mode="before")
    @classmethod
    def _anchor_ids(cls, value: Any) -> Any:
        return _string_ids(value, "anchor")

    @field_validator("device", mode="before")
    @classmethod
    def _resolve_device(cls, value: Any, info: ValidationInfo) -> Any:
        from anchorplan._errors import InputError
        from anchorplan.models._device import resolve_device

        try:
            return resolve_device(value, (info.context or {}).get("base_dir", "."))
        except InputError as exc:
            raise ValueError(exc.message) from None
        return value

    @model_validator(mode="after")
    def _one_kind(self) -> "Experiment":
        if (self.static is None) == (self.dynamic is None):
            raise ValueError("give exactly one of 'static' and 'dynamic'")
        if self.tag_height is not None and self.domain is not None:
            low, high = self.domain.minimum[2], self.domain.maximum[2]
            if not low <= self.tag_height <= high:
                raise ValueError(f"tag_height {self.tag_height} is outside the domain's z range [{low}, {high}]")
        return self

    @property
    def kind(self) -> Literal["static", "dynamic"]:
        """``"static"`` or ``"dynamic"``."""
        return "static" if self.static is not None else "dynamic"

    @property
    def planar(self) -> bool:
        """Whether the tag height is known and fixed (2-D solve and 2-D errors)."""
        return self.tag_height is not None

    @property
    def is_prediction(self) -> bool:
        """Whether there are no measurements (simulated side only)."""
        if self.static is not None:
            return self.static.measurements is None
        assert self.dynamic is not None
        return self.dynamic.measurements is None
