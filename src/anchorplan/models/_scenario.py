"""The scenario: every input of the paper's Fig. 1, validated before anything runs."""

from __future__ import annotations

from functools import cached_property
from typing import Any, Literal

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_serializer, model_validator

# the submodules, not the package: anchorplan.environment imports the models first (import cycle)
from anchorplan.environment._base import BoxEnvironment
from anchorplan.environment._site import Site
from anchorplan.environment._site_environment import SiteEnvironment
from anchorplan.models._device import DeviceModel
from anchorplan.models._domain import AnchorPlaces, Domain, PlaneArea, TagRegion
from anchorplan.models._tag_motion import TagMotion
from anchorplan.models._types import Flag, Frozen, Integer, Name, NonNegative, PositiveMetres, Real, without_defaults

# Domain, TagRegion, PlaneArea and TagMotion live in their own modules and are importable from here as before.
__all__ = ["AnchorCount", "AnchorPlaces", "Arrangement", "Domain", "Energy", "PlaneArea", "Scenario", "Simulation",
           "TagMotion", "TagRegion", "Target"]


class Arrangement(Frozen):
    """A named way to choose N anchors from the places, for each N."""

    strategy: str = Field(description="Registered arrangement strategy (see `anchorplan strategies`) or 'package.module:function'.")
    label: Name | None = Field(default=None, description="Name shown in results (≤ 64 characters, no '/'); default: the strategy name.")
    options: dict[str, Any] = Field(default_factory=dict, description="Strategy-specific options (see the strategy's documentation).")

    @property
    def name(self) -> str:
        """The label shown in the results."""
        return self.label or self.strategy


class AnchorCount(Frozen):
    """How many anchors to try."""

    minimum: Integer = Field(default=4, ge=1, description="Least number of anchors [-]; 4 for 3-D.")
    maximum: Integer = Field(ge=1, description="Largest number of anchors available [-].")

    @model_validator(mode="after")
    def _ordered(self) -> "AnchorCount":
        if self.minimum > self.maximum:
            raise ValueError(f"minimum ({self.minimum}) is above maximum ({self.maximum})")
        if self.minimum < 4:
            raise ValueError(f"minimum is {self.minimum}: 3-D positioning needs at least 4 anchors")
        return self

    @property
    def values(self) -> range:
        """Every anchor count from minimum to maximum (lazy: an absurd maximum costs nothing here;
        ``anchorplan.pipeline`` refuses it before iterating)."""
        return range(self.minimum, self.maximum + 1)


def _default_cdf_thresholds() -> tuple[float, ...]:
    return tuple(round(0.1 * i, 10) for i in range(1, 11))


class Target(Frozen):
    """Accuracy a user needs (paper Sec. III-A 3, eq. 3)."""

    error_thresholds: tuple[PositiveMetres, ...] = Field(
        default=(0.3,), min_length=1, description="Error threshold(s) ε_th [m], each > 0; the first drives the headline answer."
    )
    coverage: Real = Field(default=0.9, gt=0.0, le=1.0, description="Required F(ε_th) [-], in (0, 1]; the paper uses 0.9.")
    cdf_thresholds: tuple[PositiveMetres, ...] = Field(
        default_factory=_default_cdf_thresholds, min_length=1, description="Thresholds [m] at which every ECDF is reported (CDF maps)."
    )
    confidence_limits: Literal["greenwood", "wilson"] = Field(
        default="greenwood", description="ECDF confidence limits: 'greenwood' (normal approximation, as the paper's tables) or 'wilson'."
    )
    confidence: Real = Field(default=0.95, gt=0.0, lt=1.0, description="Confidence level of the ECDF limits [-].")


class Energy(Frozen):
    """Energy and time of one localization (the paper's KPIs 2 and 3).

    The defaults are illustrative orders of magnitude for a DW1000-class two-way-ranging
    exchange (three frames of a few hundred µs at ≈ 0.1 A and 3.3 V on each side, ≈ 0.5 mJ,
    a few ms with turnarounds); put your own device's figures here.
    """

    objective: Literal["anchors", "energy", "time"] = Field(
        default="anchors",
        description="What eq. (3) minimises: 'anchors' (E_c ∝ number of anchors, the paper's), 'energy' or 'time' of one localization.",
    )
    anchor_energy: NonNegative = Field(default=1.0e-3, ge=0.0, description="Energy per anchor per localization [J], whatever the repeats (wake-up, synchronisation).")
    range_energy: NonNegative = Field(default=5.0e-4, ge=0.0, description="Energy of one two-way ranging exchange [J], tag and anchor together.")
    range_time: NonNegative = Field(default=3.0e-3, ge=0.0, description="Duration of one two-way ranging exchange [s]; exchanges run one after another.")
    overhead_time: NonNegative = Field(default=0.0, ge=0.0, description="Fixed time per localization [s] (solve, report).")

    def localization_energy(self, n_anchors: int, n_repeats: int) -> float:
        """Energy of one localization [J]: N·(anchor_energy + repeats·range_energy)."""
        return n_anchors * (self.anchor_energy + n_repeats * self.range_energy)

    def localization_time(self, n_anchors: int, n_repeats: int) -> float:
        """Time of one localization [s]: overhead + N·repeats·range_time."""
        return self.overhead_time + n_anchors * n_repeats * self.range_time


class Simulation(Frozen):
    """How ranges are simulated, fused and solved."""

    repeats: tuple[Integer, ...] = Field(default=(100,), min_length=1, description="Repeated measurements per anchor–tag ranging [-]; several values are several combinations.")
    fusion: tuple[Literal["mean-position", "mean-range"], ...] = Field(
        default=("mean-position",), min_length=1,
        description="How repeats make one localization: 'mean-position' (solve each, average positions; the paper's) or 'mean-range'.",
    )
    solvers: tuple[str, ...] = Field(default=("levenberg-marquardt",), min_length=1, description="Positioning algorithms: registered names or 'package.module:function'.")
    solver_options: dict[str, dict[str, Any]] = Field(
        default_factory=dict,
        description="Options per solver name, e.g. {levenberg-marquardt: {multistart: true, max_iterations: 50}}.",
    )
    bias_mode: Literal["per-pair", "per-measurement"] = Field(
        default="per-pair",
        description="Draw r_bias once per anchor–tag pair (systematic; repeats cannot average it away) or per measurement.",
    )
    start: Literal["linear", "centroid", "origin", "nearest-anchor"] = Field(
        default="linear", description="Solver start: linear least squares, the anchors' centroid, the origin (0, 0, 0) [m] or the nearest anchor.")
    bounded: Flag = Field(default=False, description="Keep the position search inside the domain box.")
    chunk_size: Integer = Field(default=2_000_000, ge=1, description="Ranges simulated at once [-]: bounds memory, never changes results.")

    @field_validator("repeats")
    @classmethod
    def _positive(cls, repeats: tuple[int, ...]) -> tuple[int, ...]:
        for value in repeats:
            if value < 1:
                raise ValueError(f"repeats must be ≥ 1, got {value}")
        return repeats

    @field_validator("repeats", "fusion", "solvers")
    @classmethod
    def _each_once(cls, values: tuple[Any, ...]) -> tuple[Any, ...]:
        # A value listed twice would repeat whole combinations under one label.
        for index, value in enumerate(values):
            if value in values[:index]:
                raise ValueError(f"{value!r} is listed twice (positions {values.index(value)} and {index})")
        return values


class Scenario(Frozen):
    """A design problem: the inputs of Fig. 1, validated before anything runs."""

    name: Name = Field(default="scenario", description="Short name (≤ 64 characters, no '/'); used for the default results folder.")
    description: str = Field(default="", description="Free text.")
    domain: Domain | None = Field(default=None, description="The localization domain (box); give either domain or site.")
    site: Site | None = Field(
        default=None,
        description="A floor plan (walls, openings, obstacles, tag regions, anchor places; see docs/sites.md), "
        "inline or as {file: site.yaml}; replaces domain, tag_region and anchor_places.",
    )
    tag_region: TagRegion = Field(default_factory=lambda: TagRegion(counts=(5, 5, 3)), description="Where tags are localized.")
    motion: TagMotion | None = Field(
        default=None, description="Tags moving while they range (speed [m/s], update rate [Hz], track kind); none: static tags."
    )
    anchor_places: AnchorPlaces = Field(default_factory=AnchorPlaces, description="Where anchors may be mounted.")
    arrangements: tuple[Arrangement, ...] = Field(
        default_factory=lambda: (Arrangement(strategy="even-fill"),), min_length=1,
        description="Arrangement strategies to compare.",
    )
    anchors: AnchorCount = Field(description="Numbers of anchors to try.")
    target: Target = Field(default_factory=Target, description="Accuracy needed.")
    devices: tuple[DeviceModel, ...] = Field(
        default=("decawave-trek1000",), min_length=1, validate_default=True,
        description="Devices: preset names, {file: path, condition: name}, or inline device models "
        "(fields of a device file); resolved to device models when the scenario loads.",
    )
    simulation: Simulation = Field(default_factory=Simulation, description="Ranging, fusion and solving.")
    energy: Energy = Field(default_factory=Energy, description="Energy and time parameters.")
    seed: Integer | None = Field(default=None, ge=0, description="Random seed; none: fresh entropy, recorded in the results.")

    @cached_property
    def environment(self) -> BoxEnvironment | SiteEnvironment:
        """Where the tags and anchors are (:mod:`anchorplan.environment`): a
        :class:`~anchorplan.environment.BoxEnvironment` for ``domain``, a
        :class:`~anchorplan.environment.SiteEnvironment` for ``site``."""
        if self.site is not None:
            return SiteEnvironment(self.site)
        assert self.domain is not None
        return self.domain.environment

    @model_serializer(mode="wrap")
    def _omit_unused_environment(self, handler: Any) -> Any:
        # the unused one of domain / site, and motion for static tags, are left out, so a box
        # scenario of static tags dumps as it always did
        data = without_defaults(handler(self), {"motion": None})
        if isinstance(data, dict):
            for name in ("domain", "site"):
                if data.get(name, 0) is None:
                    del data[name]
            if self.site is not None:
                data.pop("tag_region", None)
                data.pop("anchor_places", None)
                if isinstance(data.get("site"), dict):
                    # the drawing's walls are merged into the site already: reading it again would double them
                    data["site"].pop("plan", None)
        return data

    @field_validator("site", mode="before")
    @classmethod
    def _site_file(cls, site: Any, info: ValidationInfo) -> Any:
        from pathlib import Path

        from anchorplan._errors import InputError
        from anchorplan.environment import load_site

        if not (isinstance(site, dict) and set(site) == {"file"}):
            return site
        if not isinstance(site["file"], str) or not site["file"]:
            raise InputError("site.file", site["file"], "must be the path of a site YAML file")
        path = Path(site["file"])
        if not path.is_absolute():
            path = Path((info.context or {}).get("base_dir", ".")) / path
        if not path.is_file():
            raise InputError("site.file", site["file"], f"no such file ({path})")
        try:
            return load_site(str(path))
        except InputError as exc:
            field = exc.field if exc.field.startswith("site") else f"site.{exc.field}"
            raise InputError(field, exc.value, f"{exc.reason} (in {path.name})") from None

    @field_validator("devices", mode="before")
    @classmethod
    def _resolve_devices(cls, devices: Any, info: ValidationInfo) -> Any:
        from anchorplan._errors import InputError, UnknownNameError
        from anchorplan.models._device import resolve_device

        if not isinstance(devices, (list, tuple)):
            return devices
        base = (info.context or {}).get("base_dir", ".")
        resolved = []
        for index, item in enumerate(devices):
            try:
                resolved.append(resolve_device(item, base))
            except InputError as exc:
                # A problem inside a device file names the file and its field, after the entry.
                reason = exc.reason if isinstance(exc, UnknownNameError) else exc.message
                raise InputError(f"devices[{index}]", item if isinstance(item, str) else None, reason) from None
        return resolved

    @model_validator(mode="after")
    def _inside_domain(self) -> "Scenario":
        from anchorplan._errors import InputError

        if (self.domain is None) == (self.site is None):
            raise InputError("site" if self.site is not None else "domain", None,
                             "give exactly one of 'domain' (a box) and 'site' (a floor plan)")
        if self.site is not None:
            for name in ("tag_region", "anchor_places"):
                if name in self.model_fields_set:
                    raise InputError(name, None, f"a site takes its {name.replace('_', ' ')}s from "
                                     f"site.{'tag_regions' if name == 'tag_region' else 'anchor_places'}; remove '{name}'")
            return self._unique_names()
        region, environment = self.tag_region, self.environment
        for label, corner in (("minimum", region.minimum), ("maximum", region.maximum)):
            if corner is not None and not environment.contains(np.asarray(corner)[None])[0]:
                raise InputError(f"tag_region.{label}", list(corner), "outside the domain")
        if region.minimum is not None and region.maximum is not None:
            if np.any(np.asarray(region.maximum) < np.asarray(region.minimum)):
                raise InputError("tag_region.maximum", list(region.maximum), "below tag_region.minimum on some axis")
        if region.points is not None:
            bad = ~environment.contains(np.asarray(region.points))
            if bad.any():
                i = int(np.argmax(bad))
                raise InputError(f"tag_region.points[{i}]", list(region.points[i]), "outside the domain")
        if self.anchor_places.points:
            bad = ~environment.contains(np.asarray(self.anchor_places.points))
            if bad.any():
                i = int(np.argmax(bad))
                raise InputError(f"anchor_places.points[{i}]", list(self.anchor_places.points[i]), "outside the domain")
        for i, area in enumerate(self.anchor_places.areas):
            for axis, (low, high) in area.extent.items():
                index = "xyz".index(axis)
                if low < environment.bounds[0, index] - 1e-9 or high > environment.bounds[1, index] + 1e-9:
                    raise InputError(f"anchor_places.areas[{i}].extent.{axis}", [low, high], "outside the domain")
        return self._unique_names()

    def _unique_names(self) -> "Scenario":
        from anchorplan._errors import InputError

        names = [device.name for device in self.devices]
        if len(set(names)) != len(names):
            raise InputError("devices", names, "device names must be unique")
        labels = [arrangement.name for arrangement in self.arrangements]
        if len(set(labels)) != len(labels):
            raise InputError("arrangements", labels, "labels must be unique (set 'label')")
        return self
