"""anchorplan: design anchor-based (UWB) indoor localization systems by simulation.

The stable public surface is :data:`__all__`; everything else lives in private modules.
"""

from anchorplan._errors import InputError, UnknownNameError
from anchorplan.models import (
    DeviceModel,
    Scenario,
    device_presets,
    example_names,
    get_device_preset,
    load_device_file,
    load_scenario,
)
from anchorplan.pipeline import (
    ARRANGEMENT_STRATEGIES,
    FUSIONS,
    DesignChain,
    DesignResult,
    LayoutScore,
    Recommendation,
    Selection,
    SerialExecutor,
    design,
    score_layout,
    select_combination,
)
from anchorplan.positioning import SOLVERS, LocateResult, locate
from anchorplan.ranging import ideal_ranges, perturb_ranges
from anchorplan.statistics import ecdf, ecdf_limits, localization_errors, normalized_error
from anchorplan.frontends.results import write_results

__version__ = "0.1.0"

# Calibration and validation pull in scipy.stats (over a second to import): load them only
# when one of their names is first used, so `anchorplan design` starts fast.
_LAZY = {
    "CalibrationResult": "anchorplan.calibration",
    "calibrate_device": "anchorplan.calibration",
    "sample_size_study": "anchorplan.calibration",
    "Experiment": "anchorplan.validation",
    "ValidationResult": "anchorplan.validation",
    "load_experiment": "anchorplan.validation",
    "validate": "anchorplan.validation",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'anchorplan' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "ARRANGEMENT_STRATEGIES",
    "CalibrationResult",
    "Experiment",
    "ValidationResult",
    "calibrate_device",
    "load_experiment",
    "sample_size_study",
    "validate",
    "DesignChain",
    "DesignResult",
    "DeviceModel",
    "FUSIONS",
    "InputError",
    "LocateResult",
    "LayoutScore",
    "Recommendation",
    "SOLVERS",
    "SerialExecutor",
    "Scenario",
    "Selection",
    "UnknownNameError",
    "design",
    "device_presets",
    "ecdf",
    "ecdf_limits",
    "example_names",
    "get_device_preset",
    "ideal_ranges",
    "load_device_file",
    "load_scenario",
    "locate",
    "localization_errors",
    "normalized_error",
    "perturb_ranges",
    "score_layout",
    "select_combination",
    "write_results",
]
