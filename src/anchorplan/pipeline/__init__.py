"""The design pipeline: combinations → evaluation → selection (paper Fig. 2, eq. 3–4)."""

from anchorplan.pipeline._combinations import Combination, RangingGroup, enumerate_combinations
from anchorplan.pipeline._design import PERTURBATIONS, DesignChain, design
from anchorplan.pipeline._evaluate import GroupOutcome, evaluate_group
from anchorplan.pipeline._execute import EXECUTORS, CheckpointedExecutor, Executor, SerialExecutor, make_executor
from anchorplan.pipeline._executors_dask import DaskExecutor
from anchorplan.pipeline._executors_processes import ProcessExecutor
from anchorplan.pipeline._plan import DesignPlan, plan_design
from anchorplan.pipeline._score_layout import LayoutScore, score_layout
from anchorplan.pipeline._tasks import GroupTask, run_task
from anchorplan.pipeline._fusion import FUSIONS, Fused, mean_position, mean_range
from anchorplan.pipeline._layouts import anchor_layouts, tag_positions
from anchorplan.pipeline._result import DesignResult, Recommendation
from anchorplan.pipeline._select import Selection, select_combination
from anchorplan.pipeline._strategies import (
    ARRANGEMENT_STRATEGIES,
    Candidates,
    build_candidates,
    even_fill,
    explicit,
    farthest_point_order,
)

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
