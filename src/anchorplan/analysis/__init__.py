"""Analyses of design results against published numbers."""

from anchorplan.analysis._paper_tables import (
    FINDING_NAMES,
    cell_scores,
    findings_reproduced,
    our_tables,
    paper_score,
)

__all__ = ["FINDING_NAMES", "cell_scores", "findings_reproduced", "our_tables", "paper_score"]
