"""Ranging: ideal anchor–tag ranges and their perturbation by a device model."""

from anchorplan.ranging._ideal import ideal_ranges
from anchorplan.ranging._motion import delayed_positions, motion_ranges, track_speeds
from anchorplan.ranging._perturb import BIAS_MODES, perturb_ranges
from anchorplan.ranging._streams import combination_key, combination_keys, tag_keys

__all__ = [
    "BIAS_MODES", "combination_key", "combination_keys", "delayed_positions", "ideal_ranges", "motion_ranges",
    "perturb_ranges", "tag_keys", "track_speeds",
]
