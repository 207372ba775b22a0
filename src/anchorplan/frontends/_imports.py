"""How a command process imports its heavy modules: without garbage collection, and without
numba's BLAS probe. Standard library only, so that a writer forked before anything else
(:mod:`anchorplan.frontends._warm_writer`) can use it too."""

from __future__ import annotations

import contextlib
import gc
import sys
import types
from typing import Iterator

#: numba's CPU target imports this module when it loads its registries, only to learn whether
#: ``np.dot`` and ``np.linalg`` can be compiled (``numba.np.arraymath._HAVE_BLAS``).
_BLAS_PROBE = "scipy.linalg.cython_blas"


@contextlib.contextmanager
def long_lived_imports() -> Iterator[None]:
    """Import a command's heavy modules (pandas, numba, pydantic, …) without garbage collection.

    Importing them creates ≈ 10⁵ objects that live as long as the process; the cyclic
    collector, triggered every 700 allocations, scans them again and again (≈ 0.2 s of CPU
    of a design run, three full collections among them) and frees nothing. Frozen afterwards
    (:func:`gc.freeze`), they are left out of every later collection too. Only the first
    time in a process: a freeze also keeps whatever garbage is pending, so a process that runs
    many commands (a test session) does not pile it up.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if gc.get_freeze_count() == 0:
            gc.freeze()
        if enabled:
            gc.enable()


def load_numba_registries() -> None:
    """Import numba's array-math registry now, its BLAS probe answered without importing scipy.linalg.

    The first kernel call of a process loads numba's CPU target, and with it
    ``numba.np.arraymath``, whose import probes for BLAS by importing ``scipy.linalg.cython_blas``
    and so all of ``scipy.linalg`` (≈ 0.1–0.2 s, a tenth of a design run's start, none of it
    used: no kernel of anchorplan calls ``np.dot`` or ``np.linalg``). Here the probe finds a
    module object in :data:`sys.modules` for the length of that import and is then forgotten,
    so a later ``import scipy.linalg.cython_blas`` (a kernel of the user's that needs BLAS,
    compiled in the same process) imports the real one. numba's check that scipy's BLAS
    integer width matches its own build still runs (it reads ``scipy.__config__``). Nothing is
    done where scipy.linalg or the registry is already imported.
    """
    if "numba.np.arraymath" in sys.modules or "scipy.linalg" in sys.modules:
        return
    stand_in = types.ModuleType(_BLAS_PROBE, "stands in for scipy's during numba's BLAS probe")
    sys.modules[_BLAS_PROBE] = stand_in
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        if sys.modules.get(_BLAS_PROBE) is stand_in:
            del sys.modules[_BLAS_PROBE]
