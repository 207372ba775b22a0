"""The flat public surface is exactly the intended names (httpx-style)."""

import anchorplan

EXPECTED = {
    "ARRANGEMENT_STRATEGIES", "DesignChain", "DesignResult", "DeviceModel", "FUSIONS", "InputError",
    "LocateResult", "Recommendation", "RunError", "SOLVERS", "Scenario", "Selection", "UnknownNameError",
    "design", "device_presets", "ecdf", "ecdf_limits", "example_names", "get_device_preset",
    "ideal_ranges", "load_device_file", "load_scenario", "locate", "localization_errors",
    "normalized_error", "perturb_ranges", "select_combination", "write_results",
    "CalibrationResult", "Experiment", "ValidationResult", "calibrate_device", "load_experiment",
    "sample_size_study", "validate", "LayoutScore", "SerialExecutor", "score_layout",
}


def test_all_is_the_intended_surface():
    assert set(anchorplan.__all__) == EXPECTED


def test_every_exported_name_exists():
    for name in anchorplan.__all__:
        assert hasattr(anchorplan, name), name
