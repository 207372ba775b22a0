"""Fuzzed scenario and device files through ``anchorplan design``: success, or one line and exit 2.

Seeded (``derandomize``) and bounded: the same cases on every run, about a minute on two cores.
A longer run (≥ 10 000 cases) is ``benchmarks/fuzz.py``.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from fuzz_cases import make_case, problems, run_case
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st


class _Draws:
    """The case engine's chooser on hypothesis draws (so failures shrink)."""

    def __init__(self, data: st.DataObject) -> None:
        self._data = data

    def choice(self, options):
        return self._data.draw(st.sampled_from(list(options)))

    def integer(self, low: int, high: int) -> int:
        return self._data.draw(st.integers(low, high))


def _fuzz(cases: int) -> settings:
    return settings(max_examples=cases, derandomize=True, deadline=None, database=None, print_blob=False,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _check(data: st.DataObject, device_only: bool) -> None:
    case = make_case(_Draws(data), device_only=device_only)
    with tempfile.TemporaryDirectory() as folder:
        outcome = run_case(case, Path(folder))
    assert problems(case, outcome) == [], (case.what, outcome.output[-500:])


@_fuzz(180)
@given(st.data())
def test_fuzzed_scenario_files(data):
    _check(data, device_only=False)


@_fuzz(70)
@given(st.data())
def test_fuzzed_device_files(data):
    _check(data, device_only=True)


def test_every_base_runs(tmp_path):
    # The mutations start from valid, fast scenarios: otherwise every case would be a refusal.
    from fuzz_cases import BASES, DEVICE, Case, dump

    for name, data in BASES.items():
        case = Case(dump(data), dump(DEVICE) if name == "everything" else None, [name], data=data)
        outcome = run_case(case, tmp_path / name)
        assert outcome.exit_code == 0, outcome.output
        assert "results/combinations.csv" in outcome.written
