"""Fault injection for the crash-safety tests: kill this process at a named point.

``ANCHORPLAN_FAULT=NAME:N`` makes the N-th arrival (default 1) at ``fault_point("NAME")``
SIGKILL its own process, so a test can crash a run at an exact instant (inside the checkpoint
write, between the two renames of a folder swap) that a signal sent from outside hits only
by luck. Unset — the normal case — every call returns at once and does nothing.

Points: ``checkpoint`` (a group's file written, not yet renamed into place) and ``swap``
(the steps of :func:`anchorplan.frontends.results.replace_folder`, numbered there).
"""

from __future__ import annotations

import os
import signal

_arrivals: dict[str, int] = {}


def fault_point(name: str) -> None:
    """SIGKILL this process if ``ANCHORPLAN_FAULT`` names this arrival at point ``name``."""
    spec = os.environ.get("ANCHORPLAN_FAULT")
    if not spec:
        return
    target, _, count = spec.partition(":")
    if target != name:
        return
    _arrivals[name] = _arrivals.get(name, 0) + 1
    if _arrivals[name] == int(count or 1):
        # SIGKILL: no handler, no finally block, no buffered write runs — a real crash
        os.kill(os.getpid(), getattr(signal, "SIGKILL", signal.SIGTERM))
