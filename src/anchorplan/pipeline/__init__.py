"""The design pipeline: combinations → evaluation → selection (paper Fig. 2, eq. 3–4)."""

# Every name is loaded when first used: a module that imports one submodule (``pipeline._score``,
# ``pipeline._result``) does not pay for the whole pipeline (numba kernels, solvers, scipy.stats,
# executors), as an eager package __init__ would make it.
_LAZY = {
    **dict.fromkeys(("Combination", "RangingGroup", "enumerate_combinations"), "_combinations"),
    **dict.fromkeys(("PERTURBATIONS", "DesignChain", "design"), "_design"),
    **dict.fromkeys(("GroupOutcome", "evaluate_group"), "_evaluate"),
    **dict.fromkeys(("EXECUTORS", "CheckpointedExecutor", "Executor", "SerialExecutor", "make_executor"), "_execute"),
    "DaskExecutor": "_executors_dask",
    "ProcessExecutor": "_executors_processes",
    **dict.fromkeys(("DesignPlan", "plan_design"), "_plan"),
    **dict.fromkeys(("LayoutScore", "score_layout"), "_score_layout"),
    **dict.fromkeys(("GroupTask", "run_task"), "_tasks"),
    **dict.fromkeys(("FUSIONS", "Fused", "mean_position", "mean_range"), "_fusion"),
    **dict.fromkeys(("anchor_layouts", "tag_positions"), "_layouts"),
    **dict.fromkeys(("DesignResult", "Recommendation"), "_result"),
    **dict.fromkeys(("Selection", "select_combination"), "_select"),
    **dict.fromkeys(("ARRANGEMENT_STRATEGIES", "Candidates", "build_candidates", "even_fill", "explicit",
                     "farthest_point_order"), "_strategies"),
}


def __getattr__(name: str):
    import importlib

    if name in _LAZY:
        value = getattr(importlib.import_module(f"anchorplan.pipeline.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'anchorplan.pipeline' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ARRANGEMENT_STRATEGIES",
    "Candidates",
    "CheckpointedExecutor",
    "Combination",
    "DaskExecutor",
    "DesignChain",
    "DesignPlan",
    "DesignResult",
    "Executor",
    "EXECUTORS",
    "FUSIONS",
    "Fused",
    "GroupOutcome",
    "GroupTask",
    "LayoutScore",
    "PERTURBATIONS",
    "ProcessExecutor",
    "RangingGroup",
    "Recommendation",
    "Selection",
    "SerialExecutor",
    "anchor_layouts",
    "build_candidates",
    "design",
    "enumerate_combinations",
    "evaluate_group",
    "even_fill",
    "explicit",
    "farthest_point_order",
    "make_executor",
    "mean_position",
    "mean_range",
    "plan_design",
    "run_task",
    "score_layout",
    "select_combination",
    "tag_positions",
]
