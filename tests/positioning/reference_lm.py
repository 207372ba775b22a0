"""Pure-Python Levenberg–Marquardt, one problem at a time: the reference the compiled kernel must match.

Same algorithm, constants and stopping rule as ``anchorplan.positioning._least_squares``
(exact Hessian of ½ Σ e_k², Nielsen damping with a floor, trust-region cap on the step length,
dense solve), written plainly with numpy.
"""

from __future__ import annotations

import numpy as np

from anchorplan.positioning._lsq_common import (
    DAMPING_FLOOR,
    GTOL,
    INITIAL_DAMPING,
    MAX_ITERATIONS,
    NOISE_FACTOR,
    STEP_BACK,
    TRUST_GROW,
    TRUST_RADIUS,
    TRUST_SHRINK,
    XTOL,
)


def _evaluate(p: np.ndarray, anchors: np.ndarray, ranges: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    delta = p - anchors
    distance = np.sqrt(np.sum(delta * delta, axis=1))
    residual = distance - ranges
    unit = delta / distance[:, None]
    gradient = unit.T @ residual
    weights = ranges / distance**3
    diagonal = float(np.sum(residual / distance))
    hessian = (delta * weights[:, None]).T @ delta + diagonal * np.eye(3)
    return float(residual @ residual), gradient, hessian, diagonal


def levenberg_marquardt_reference(
    anchors: np.ndarray,
    ranges: np.ndarray,
    initial: np.ndarray,
    bounds: np.ndarray | None = None,
    max_iterations: int = MAX_ITERATIONS,
    xtol: float = XTOL,
    gtol: float = GTOL,
    initial_damping: float = INITIAL_DAMPING,
) -> tuple[np.ndarray, bool, int, float]:
    """Solve one problem; returns (position [m], converged, iterations, cost [m²])."""
    clip = (lambda q: np.clip(q, bounds[0], bounds[1])) if bounds is not None else (lambda q: q)
    p = clip(np.asarray(initial, dtype=float))
    cost, g, h, diagonal = _evaluate(p, anchors, ranges)
    count = 0
    done = False
    if np.isfinite(cost):
        mu = initial_damping * max(h[0, 0], h[1, 1], h[2, 2], 1e-12)
        nu = 2.0
        diagonal_length = float(np.linalg.norm(anchors.max(axis=0) - anchors.min(axis=0)))
        delta = TRUST_RADIUS * diagonal_length if diagonal_length > 0.0 else 1.0
        while count < max_iterations:
            if np.max(np.abs(g)) <= gtol:
                done = True
                break
            count += 1
            damped = h + mu * np.eye(3)
            if not np.all(np.linalg.eigvalsh(damped) > 0):
                mu = max(mu * nu, -2.0 * diagonal)
                nu *= 2.0
                continue
            step = np.linalg.solve(damped, -g)
            step_length = float(np.max(np.abs(step)))
            capped = step_length > delta
            if capped:
                step = step * (delta / step_length)
                step_length = delta
            if bounds is not None:
                with np.errstate(divide="ignore", invalid="ignore"):
                    to_wall = np.where(
                        step > 0, (bounds[1] - p) / step, np.where(step < 0, (bounds[0] - p) / step, np.inf)
                    )
                fraction = np.min(to_wall)
                if fraction < 1.0 and fraction * np.linalg.norm(step) > xtol * np.sqrt(1.0 + p @ p):
                    step = step * (STEP_BACK * fraction)
            step = clip(p + step) - p
            if np.linalg.norm(step) <= xtol * np.sqrt(1.0 + p @ p):
                done = True
                break
            predicted = -(g @ step) - 0.5 * step @ h @ step
            trial = p + step
            new_cost, new_g, new_h, new_diagonal = _evaluate(trial, anchors, ranges)
            actual = 0.5 * (cost - new_cost)
            length = 1.0 + np.linalg.norm(p) + np.max(np.linalg.norm(anchors, axis=1))
            noise = NOISE_FACTOR * (cost + np.sqrt(len(anchors) * cost) * length)
            if predicted > 0 and (actual > 0 or (predicted <= noise and actual >= -noise)):
                gain = max(actual / predicted, 0.0)
                p, cost, g, h, diagonal = trial, new_cost, new_g, new_h, new_diagonal
                floor = DAMPING_FLOOR if diagonal >= 0.0 else 1.0 / 3.0
                mu *= max(floor, 1.0 - (2.0 * gain - 1.0) ** 3)
                nu = 2.0
                if capped and gain > 0.75:
                    delta *= TRUST_GROW
                if predicted <= noise:
                    done = True
                    break
            else:
                delta = TRUST_SHRINK * step_length
                if not capped:
                    mu *= nu
                    nu *= 2.0
    return p, done, count, cost
