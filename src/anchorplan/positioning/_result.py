"""The value every solver returns: positions plus per-solve diagnostics."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


@dataclass(frozen=True)
class LocateResult:
    """Estimated tag positions and per-solve diagnostics.

    Attributes
    ----------
    positions : (..., 3) float64 array [m]
        Estimated tag positions.
    converged : (...) bool array
        True where the solver's stopping rule was met (see each solver's docstring).
    iterations : (...) int64 array
        Iterations spent per solve; ``-1`` where a plug-in did not report them.
    cost : (...) float64 array [m²]
        ``Σ_k (‖p − a_k‖ − r_k)²`` over the problem's usable (non-NaN) ranges at the returned
        position; NaN for an unlocalizable problem.
    unlocalizable : (...) bool array or None
        True where the problem had fewer usable ranges than the solve needs (4 in 3-D, 3 for a
        planar solve; see ``required_anchors``): position NaN, ``converged`` False, cost NaN,
        0 iterations. ``None`` (a plug-in's own result) counts as none.
    """

    positions: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    cost: np.ndarray
    unlocalizable: np.ndarray | None = None

    @property
    def n_unlocalizable(self) -> int:
        """Number of unlocalizable problems (too few usable ranges) [-]."""
        return 0 if self.unlocalizable is None else int(np.count_nonzero(self.unlocalizable))

    def reshape(self, batch_shape: tuple[int, ...]) -> LocateResult:
        """Return the same result with leading batch shape ``batch_shape``.

        Parameters
        ----------
        batch_shape : tuple of int
            New leading shape; its product must equal the number of solves.

        Returns
        -------
        LocateResult
            Positions ``batch_shape + (3,)``, diagnostics ``batch_shape``.
        """
        return LocateResult(
            positions=self.positions.reshape(batch_shape + (3,)),
            converged=self.converged.reshape(batch_shape),
            iterations=self.iterations.reshape(batch_shape),
            cost=self.cost.reshape(batch_shape),
            unlocalizable=None if self.unlocalizable is None else self.unlocalizable.reshape(batch_shape),
        )


def mark_unlocalizable(result: LocateResult, unlocalizable: np.ndarray) -> LocateResult:
    """``result`` with the unlocalizable problems set to NaN position and cost, not converged, 0 iterations.

    Parameters
    ----------
    result : LocateResult
        Flat ``(M,)`` result; entries of unlocalizable problems may be garbage (a kernel skips them).
    unlocalizable : (M,) bool array
        Problems with too few usable ranges (see ``unlocalizable_mask``).

    Returns
    -------
    LocateResult
        New arrays where some problem is unlocalizable (the given ones otherwise), with
        ``unlocalizable`` attached.
    """
    if not unlocalizable.any():
        return replace(result, unlocalizable=unlocalizable)
    return LocateResult(
        positions=np.where(unlocalizable[:, None], np.nan, result.positions),
        converged=result.converged & ~unlocalizable,
        iterations=np.where(unlocalizable, 0, result.iterations),
        cost=np.where(unlocalizable, np.nan, result.cost),
        unlocalizable=unlocalizable,
    )
