"""anchorplan: design anchor-based (UWB) indoor localization systems by simulation.

The stable public surface is :data:`__all__`; everything else lives in private modules.
"""

__version__ = "0.1.0"

# Every name is loaded when first used: `import anchorplan` itself imports nothing (no numpy,
# pandas or numba), so the `anchorplan` command reaches its own code (and its Ctrl-C handling) at once,
# and `anchorplan design` does not pay for scipy.stats (calibration, validation).
_LAZY = {
    **dict.fromkeys(("InputError", "RunError", "UnknownNameError"), "anchorplan._errors"),
    **dict.fromkeys(("DeviceModel", "Scenario", "device_presets", "example_names", "get_device_preset",
                     "load_device_file", "load_scenario"), "anchorplan.models"),
    **dict.fromkeys(("ARRANGEMENT_STRATEGIES", "FUSIONS", "DesignChain", "DesignResult", "LayoutScore",
                     "Recommendation", "Selection", "SerialExecutor", "design", "score_layout",
                     "select_combination"), "anchorplan.pipeline"),
    **dict.fromkeys(("SOLVERS", "LocateResult", "locate"), "anchorplan.positioning"),
    **dict.fromkeys(("ideal_ranges", "perturb_ranges"), "anchorplan.ranging"),
    **dict.fromkeys(("ecdf", "ecdf_limits", "localization_errors", "normalized_error"), "anchorplan.statistics"),
    "write_results": "anchorplan.frontends.results",
    **dict.fromkeys(("CalibrationResult", "calibrate_device", "sample_size_study"), "anchorplan.calibration"),
    **dict.fromkeys(("Experiment", "ValidationResult", "load_experiment", "validate"), "anchorplan.validation"),
}
_SUBPACKAGES = ("calibration", "frontends", "geometry", "models", "pipeline", "positioning", "ranging",
                "statistics", "validation")


def __getattr__(name: str):
    import importlib

    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    if name in _SUBPACKAGES:  # `ap.pipeline.tag_positions` without importing anchorplan.pipeline
        return importlib.import_module(f"anchorplan.{name}")
    raise AttributeError(f"module 'anchorplan' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | set(_SUBPACKAGES))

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
    "LayoutScore",
    "LocateResult",
    "Recommendation",
    "RunError",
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
