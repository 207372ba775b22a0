"""Ranging: ideal anchor–tag ranges and their perturbation by a device model."""

from anchorplan.ranging._ideal import ideal_ranges
from anchorplan.ranging._perturb import BIAS_MODES, perturb_ranges
from anchorplan.ranging._streams import combination_key, combination_keys, tag_keys

__all__ = ["BIAS_MODES", "combination_key", "combination_keys", "ideal_ranges", "perturb_ranges", "tag_keys"]
