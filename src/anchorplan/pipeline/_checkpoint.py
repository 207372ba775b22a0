"""The checkpoint of a design run: each finished ranging group saved under the run's fingerprint.

A rerun of the same scenario and seed loads the finished groups instead of recomputing them,
so an interrupted run loses nothing it had finished. A file that cannot be read back (a
truncated or overwritten group) is recomputed, and the run says so.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from anchorplan._fault import fault_point
from anchorplan.pipeline._evaluate import GroupOutcome


class Checkpoint:
    """Finished ranging groups saved as ``.npz`` files under one run fingerprint."""

    def __init__(self, folder: str | Path, fingerprint: str) -> None:
        self.folder = Path(folder) / fingerprint
        self.folder.mkdir(parents=True, exist_ok=True)
        #: Messages about group files that could not be read back and were recomputed.
        self.recovered: list[str] = []

    def _path(self, index: int) -> Path:
        return self.folder / f"group-{index:06d}.npz"

    def save(self, index: int, outcome: GroupOutcome) -> None:
        arrays: dict[str, np.ndarray] = {"beyond": np.array(outcome.beyond_sigma_fraction)}
        for i, key in enumerate(outcome.positions):
            arrays[f"key_{i}"] = np.array(key)
            arrays[f"positions_{i}"] = outcome.positions[key]
            arrays[f"counts_{i}"] = np.array([outcome.n_solves[key], outcome.n_nonconverged[key]])
        temporary = self._path(index).with_suffix(".tmp.npz")
        np.savez(temporary, **arrays)
        fault_point("checkpoint")  # tests only: ANCHORPLAN_FAULT=checkpoint:N kills the run here
        temporary.replace(self._path(index))  # atomic: a half-written group is never loaded

    def load(self, index: int, keys: list[tuple[str, str]], n_tags: int) -> GroupOutcome | None:
        """The saved outcome of group ``index``, or None when it must be computed.

        A file that does not read back as this group's outcome — truncated, overwritten,
        another group's shape — is deleted, noted in :attr:`recovered`, and recomputed.
        """
        path = self._path(index)
        if not path.exists():
            return None
        try:
            outcome = self._read(path)
            if sorted(outcome.positions) != sorted(keys) or any(p.shape != (n_tags, 3) for p in outcome.positions.values()):
                raise ValueError("its contents do not match this group")
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            self.recovered.append(f"checkpoint file {path.name} could not be read ({type(exc).__name__}: {exc}); "
                                  "that group was computed again")
            path.unlink(missing_ok=True)
            return None
        return outcome

    @staticmethod
    def _read(path: Path) -> GroupOutcome:
        with np.load(path, allow_pickle=False) as data:
            n = sum(1 for name in data.files if name.startswith("key_"))
            positions, solves, failed = {}, {}, {}
            for i in range(n):
                key = tuple(str(v) for v in data[f"key_{i}"])
                positions[key] = np.asarray(data[f"positions_{i}"], float)
                solves[key], failed[key] = (int(v) for v in data[f"counts_{i}"])
            return GroupOutcome(positions, solves, failed, float(data["beyond"]))
