"""Validated value objects: scenario, domain, device, target, energy (pydantic, frozen)."""

from anchorplan.models._device import DeviceModel, MotionTerms, load_device_file
from anchorplan.models._examples import example_names, example_text, load_scenario
from anchorplan.models._presets import device_presets, get_device_preset
from anchorplan.models._scenario import (
    AnchorCount,
    AnchorPlaces,
    Arrangement,
    Domain,
    Energy,
    PlaneArea,
    Scenario,
    Simulation,
    TagMotion,
    TagRegion,
    Target,
)

__all__ = [
    "AnchorCount",
    "AnchorPlaces",
    "Arrangement",
    "DeviceModel",
    "Domain",
    "Energy",
    "MotionTerms",
    "PlaneArea",
    "Scenario",
    "Simulation",
    "TagMotion",
    "TagRegion",
    "Target",
    "device_presets",
    "example_names",
    "example_text",
    "get_device_preset",
    "load_device_file",
    "load_scenario",
]
