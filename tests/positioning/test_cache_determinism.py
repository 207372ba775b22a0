"""The compiled solvers give the same bits whether numba compiles them now or loads its cache."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPT = """
import sys
import numpy as np
import anchorplan as ap
rng = np.random.default_rng(0)
anchors = rng.uniform(0, 10, (6, 3))
tags = rng.uniform(0, 10, (300, 3))
ranges = np.linalg.norm(tags[:, None] - anchors[None], axis=-1) + rng.normal(0, 0.1, (300, 6))
np.save(sys.argv[1], np.stack([ap.locate(anchors, ranges, solver=s) for s in ("levenberg-marquardt", "gauss-newton",
                                                                              "nelder-mead")]))
"""


@pytest.mark.skipif(sys.platform == "win32", reason="spawns fresh interpreters with their own numba cache")
def test_a_cold_cache_and_a_warm_one_give_identical_positions(tmp_path):
    environment = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
                   "PYTHONPATH": os.pathsep.join([str(Path(__file__).resolve().parents[2] / "src"),
                                                  os.environ.get("PYTHONPATH", "")])}
    for name in ("cold.npy", "warm.npy"):  # the first compiles and writes the cache, the second loads it
        subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / name)], check=True, env=environment, timeout=900)
    np.testing.assert_array_equal(np.load(tmp_path / "cold.npy"), np.load(tmp_path / "warm.npy"))
