"""How a command imports: numba's registries load without scipy.linalg, and BLAS still works after."""

import subprocess
import sys

PROBE = """
import sys
from anchorplan.frontends._imports import load_numba_registries
load_numba_registries()
import numpy as np
from anchorplan.positioning import locate
anchors = np.array([[0.0, 0, 0], [10, 0, 0], [0, 10, 0], [10, 10, 3]])
tag = np.array([3.0, 4.0, 1.0])
ranges = np.linalg.norm(anchors - tag, axis=1)[None, None, :]
print("located", np.round(locate(anchors, ranges, "levenberg-marquardt")[0, 0], 6).tolist())
print("scipy.linalg after the kernels:", "scipy.linalg" in sys.modules)
print("stand-in left:", "scipy.linalg.cython_blas" in sys.modules)
import numba
@numba.njit
def dot(a, b):
    return np.dot(a, b)
print("dot", dot(np.arange(3.0), np.arange(3.0)), "scipy.linalg now:", "scipy.linalg" in sys.modules)
"""


def test_the_kernels_load_without_scipy_linalg_and_a_later_blas_kernel_gets_the_real_one():
    run = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "located [3.0, 4.0, 1.0]" in run.stdout
    assert "scipy.linalg after the kernels: False" in run.stdout
    assert "stand-in left: False" in run.stdout
    assert "dot 5.0 scipy.linalg now: True" in run.stdout
