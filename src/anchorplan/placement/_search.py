"""Placement search: choose N of the candidate places that minimise a screen objective.

Exact enumeration where the number of feasible subsets is small; otherwise two greedy
constructions — lazy greedy on the regularised log-det (the mean over tag points of
log det(δI + Σ_k u_k u_kᵀ/v_k) is monotone submodular in the chosen set, so without side
constraints greedy reaches 1 − 1/e of the best gain, Nemhauser et al. 1978) and plain greedy on
the objective itself — plus seeded random starts, each improved by exchange (swap) local search
to a 1-swap local optimum. Every full-size set the search scores is remembered; the finalists
are the best distinct ones.
"""

from __future__ import annotations

import heapq
import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from anchorplan.placement._constraints import Constraints, check_options
from anchorplan.placement._effects import check_effects
from anchorplan.placement._screen import ScreenResult, screen_indexed
from anchorplan.placement._screen_inputs import ScreenSetup, make_setup, pair_terms

#: Objectives (lower key is better for all; see :func:`objective_keys`).
OBJECTIVES: tuple[str, ...] = ("mean-error", "log-det", "coverage")
#: Added to −log-det of coplanar sets: the bound does not see their mirror ambiguity.
COPLANAR_LOG_DET_PENALTY = 1e3
#: Weight of mean error / threshold that breaks ties of the coverage objective (F = 1 for many).
COVERAGE_TIE_WEIGHT = 1e-6
#: A swap must improve the key by more than this (relative) to be taken.
IMPROVEMENT = 1e-12


@dataclass(frozen=True)
class Placement:
    """One screened placement of N anchors among the candidates.

    Attributes
    ----------
    indices : (n_anchors,) int array
        Into the candidates, sorted.
    positions : (n_anchors, 3) array [m]
    labels : (n_anchors,) array of str
        Face of each anchor.
    objective : str
    objective_value : float
        Predicted mean error [m] (failed tag points counted at √(8/π)·prior_std), mean log det J
        [-] or predicted F(threshold) [-].
    mean_error : float [m]
        Predicted mean error over the localized tag points.
    log_det : float [-]
    thresholds : tuple of float [m]
    predicted_fraction : tuple of float [-]
        Predicted F at each threshold.
    coplanar : bool
    ill_conditioned : int
        Tag points with an ill-conditioned bound.
    found_by : str
        "enumeration", "greedy-log-det", "greedy-objective", "restart-<k>" (its local search)
        or "swap-neighbour".
    n_evaluated : int
        Sets the search scored in all (the same for every finalist of one search).
    localized_fraction : float [-]
        Share of the tag points with at least 4 usable anchors (1 without pair effects).
    """

    indices: np.ndarray
    positions: np.ndarray
    labels: np.ndarray
    objective: str
    objective_value: float
    mean_error: float
    log_det: float
    thresholds: tuple[float, ...]
    predicted_fraction: tuple[float, ...]
    coplanar: bool
    ill_conditioned: int
    found_by: str
    n_evaluated: int
    localized_fraction: float = 1.0


def objective_keys(result: ScreenResult, objective: str, threshold: float | None) -> np.ndarray:
    """Search keys (lower is better) of screened placements.

    mean-error: E‖e‖ [m] with each failed tag point (fewer than 4 usable anchors) counted at
    the prior's error √(8/π)·prior_std; log-det: −mean log det J, a failed tag point at the
    prior's log det (+1e3 when coplanar); coverage: 1 − F(threshold), a failed tag point
    counting 0 in F, + 1e-6 · E‖e‖/threshold (the mean error breaks ties at F = 1).
    """
    if objective == "mean-error":
        return result.penalised_mean_error
    if objective == "log-det":
        return -result.log_det + COPLANAR_LOG_DET_PENALTY * result.coplanar
    return 1.0 - result.predicted_fraction[:, 0] + COVERAGE_TIE_WEIGHT * result.penalised_mean_error / threshold


class _Problem:
    """Candidates, their pair terms and the constraints of one search (one N)."""

    def __init__(self, candidates, labels, setup: ScreenSetup, pairs, constraints: Constraints,
                 objective: str, threshold: float | None):
        self.candidates = candidates
        self.labels = labels
        self.setup = setup
        self.pairs = pairs
        self.c = constraints
        self.objective = objective
        self.threshold = threshold
        self._sets: list[np.ndarray] = []
        self._keys: list[np.ndarray] = []
        self.n_evaluated = 0

    def keys(self, sets: np.ndarray) -> np.ndarray:
        """Keys of index sets (n_sets, n_chosen); full-size sets are remembered."""
        if len(sets) == 0:
            return np.empty(0)
        keys = objective_keys(screen_indexed(self.pairs, sets, self.setup), self.objective, self.threshold)
        self.n_evaluated += len(sets)
        if sets.shape[1] == self.c.n_anchors:
            self._sets.append(np.sort(sets, axis=1))
            self._keys.append(keys)
        return keys

    def greedy_log_det(self) -> list[int] | None:
        """Lazy greedy on the mean log det of J + δI (stale gains are upper bounds: submodular)."""
        chosen = list(self.c.fixed)
        info = self.setup.delta * np.eye(3)[None].repeat(len(self.setup.tag_positions), 0)
        terms = self.pairs.terms
        for k in chosen:
            info = info + _matrices(terms[k])
        base = _mean_log_det(info)
        heap = [(-math.inf, c) for c in range(len(self.candidates))]
        heapq.heapify(heap)
        fresh: dict[int, int] = {}
        while len(chosen) < self.c.n_anchors:
            allowed = self.c.allowed(chosen)
            while heap and not allowed[heap[0][1]]:
                heapq.heappop(heap)  # feasibility only shrinks as the set grows
            if not heap:
                return None
            gain, c = heap[0]
            if fresh.get(c) == len(chosen):
                heapq.heappop(heap)
                chosen.append(c)
                info = info + _matrices(terms[c])
                base = _mean_log_det(info)
                continue
            heapq.heapreplace(heap, (-(_mean_log_det(info + _matrices(terms[c])) - base), c))
            fresh[c] = len(chosen)
        return chosen

    def greedy_objective(self) -> list[int] | None:
        """Greedy forward selection on the objective's key itself."""
        chosen = list(self.c.fixed)
        while len(chosen) < self.c.n_anchors:
            options = np.flatnonzero(self.c.allowed(chosen))
            if len(options) == 0:
                return None
            sets = np.empty((len(options), len(chosen) + 1), dtype=np.int64)
            sets[:, :-1] = chosen
            sets[:, -1] = options
            chosen.append(int(options[np.argmin(self.keys(sets))]))
        return chosen

    def random_start(self, rng: np.random.Generator) -> list[int] | None:
        """A feasible set filled by uniform random picks."""
        chosen = list(self.c.fixed)
        while len(chosen) < self.c.n_anchors:
            options = np.flatnonzero(self.c.allowed(chosen))
            if len(options) == 0:
                return None
            chosen.append(int(options[rng.integers(len(options))]))
        return chosen

    def swap(self, chosen: list[int]) -> tuple[list[int], float]:
        """Exchange local search of one start (see :meth:`local_search`)."""
        return self.local_search([chosen])[0]

    def local_search(self, starts: list[list[int]]) -> list[tuple[list[int], float]]:
        """Exchange local search of several starts to 1-swap local optima.

        Cyclic over the chosen anchors (as RELOCATE's coordinate descent): each in turn is
        replaced by the best feasible candidate if that improves the key; a start stops after a
        full cycle without a move, where no single swap improves. The starts advance in
        lockstep so that one screen call scores all their neighbours (each start's path is the
        one it would take alone: a set's key does not depend on its batch).
        """
        current = [list(start) for start in starts]
        keys = [float(k) for k in self.keys(np.array(current, dtype=np.int64))]
        movable = list(range(len(self.c.fixed), self.c.n_anchors))
        unmoved = [0] * len(current)
        turn = [0] * len(current)
        active = [bool(movable)] * len(current)
        while any(active):
            blocks, owners = [], []
            for s in range(len(current)):
                if not active[s]:
                    continue
                i = movable[turn[s] % len(movable)]
                turn[s] += 1
                unmoved[s] += 1
                rest = current[s][:i] + current[s][i + 1:]
                options = np.flatnonzero(self.c.allowed(rest))
                options = options[options != current[s][i]]
                if len(options):
                    sets = np.tile(np.asarray(current[s], dtype=np.int64), (len(options), 1))
                    sets[:, i] = options
                    blocks.append(sets)
                    owners.append(s)
            if blocks:
                scored = self.keys(np.concatenate(blocks))
                start = 0
                for s, sets in zip(owners, blocks):
                    block_keys = scored[start:start + len(sets)]
                    start += len(sets)
                    best = int(np.argmin(block_keys))
                    if block_keys[best] < keys[s] - IMPROVEMENT * max(abs(keys[s]), 1e-300):
                        current[s], keys[s] = sets[best].tolist(), float(block_keys[best])
                        unmoved[s] = 1  # this position is settled until the others have had a turn
            for s in range(len(current)):
                active[s] = active[s] and unmoved[s] < len(movable)
        return list(zip(current, keys))

    def enumerate(self) -> int:
        """Score every feasible set (fixed anchors plus any free ones); returns how many."""
        free = self.c.n_anchors - len(self.c.fixed)
        pool = np.flatnonzero(self.c.allowed(list(self.c.fixed)))
        combos = np.array(list(itertools.combinations(pool.tolist(), free)), dtype=np.int64).reshape(-1, free)
        combos = combos[self.c.feasible_rows(combos)]
        sets = np.column_stack([np.tile(np.asarray(self.c.fixed, dtype=np.int64), (len(combos), 1)), combos])
        for start in range(0, len(sets), 8192):
            self.keys(sets[start:start + 8192])
        return len(sets)

    def finalists(self, count: int) -> list[tuple[tuple[int, ...], float]]:
        """The ``count`` best full-size sets seen, distinct in their key (ties: lowest indices).

        Sets whose key equals a better one's to 1e-9 (relative) are skipped: in a symmetric room
        they are mirror or rotated copies of one layout, and confirming copies by Monte-Carlo
        would tell nothing new.
        """
        if not self._sets:
            return []
        sets = np.concatenate(self._sets)
        keys = np.concatenate(self._keys)
        order = np.lexsort(tuple(sets[:, j] for j in range(sets.shape[1] - 1, -1, -1)) + (keys,))
        best: list[tuple[tuple[int, ...], float]] = []
        for index in order:
            key = float(keys[index])
            if best and abs(key - best[-1][1]) <= 1e-9 * max(abs(key), 1e-300):
                continue
            best.append((tuple(int(i) for i in sets[index]), key))
            if len(best) == count:
                break
        return best


def _matrices(term: np.ndarray) -> np.ndarray:
    """(n_tags, 3, 3) information matrices [1/m²] from one anchor's (9, n_tags) pair terms."""
    xx, yy, zz, xy, xz, yz = term[:6]
    return np.stack([np.stack([xx, xy, xz], -1), np.stack([xy, yy, yz], -1), np.stack([xz, yz, zz], -1)], -2)


def _mean_log_det(info: np.ndarray) -> float:
    return float(np.linalg.slogdet(info)[1].mean())


def search_placements(
    candidates: np.ndarray,
    candidate_labels: np.ndarray,
    tag_positions: np.ndarray,
    device,
    n_repeats: int,
    n_anchors: int,
    *,
    bias_mode: str = "per-pair",
    objective: str = "mean-error",
    threshold=None,
    finalists: int = 5,
    restarts: int = 4,
    enumeration_limit: int = 20000,
    min_spacing: float = 0.0,
    fixed=(),
    max_per_face: int | None = None,
    seed: int = 0,
    prior_std: float | None = None,
    pair_effects=None,
    bounds=None,
) -> list[Placement]:
    """The best distinct placements of ``n_anchors`` anchors among the candidates (module doc).

    Parameters
    ----------
    candidates : (n_candidates, 3) array [m]
        Candidate anchor places (only these faces / areas are allowed).
    candidate_labels : (n_candidates,) array of str
        Face of each candidate (e.g. ``Candidates.planes``), for ``max_per_face``.
    tag_positions : (n_tags, 3) array [m]
    device : DeviceModel
    n_repeats : int
    n_anchors : int
        Anchors to place, fixed ones included.
    bias_mode : {"per-pair", "per-measurement"}
    objective : {"mean-error", "log-det", "coverage"}
        Minimise the predicted mean error, maximise the mean log det of J, or maximise the
        predicted F at the (first) threshold.
    threshold : float or sequence of float [m], optional
        Error threshold(s) ε: the finalists report F(ε); "coverage" optimises the first.
    finalists : int
        Distinct placements returned, best first (≥ 1).
    restarts : int
        Seeded random starts, each improved by swap local search (≥ 0).
    enumeration_limit : int
        Enumerate exactly when C(free candidates, free anchors) is at most this.
    min_spacing : float [m]
        Minimum distance between any two chosen anchors.
    fixed : sequence of int
        Indices of candidates that every placement keeps (existing anchors).
    max_per_face : int, optional
        Most anchors on one face label.
    seed : int
        Seed of the random starts: the same inputs and seed give the same placements.
    prior_std : float [m], optional
        See :func:`screen_placements`.
    pair_effects : PairEffects, optional
        What the site adds to each (tag point, candidate) pair, arrays (n_tags, n_candidates):
        path bias [m], added σ [m] (in quadrature with σ(d)), usable (bool; False: no range).
        Default: none (every pair a clear line of sight in range).
    bounds : (2, 3) array [m], optional
        The bounded solver's box: see :func:`screen_placements`.

    Returns
    -------
    list of Placement
        Up to ``finalists`` distinct placements, best first.

    Raises
    ------
    InputError
        Unknown objective, ``finalists < 1``, a fixed index out of range, constraints that
        leave no feasible placement (fields ``options.*``).
    """
    cands = np.ascontiguousarray(candidates, dtype=float)
    labels = np.asarray(candidate_labels, dtype=object)
    thresholds = () if threshold is None else tuple(float(x) for x in np.atleast_1d(threshold))
    constraints = check_options(cands, labels, n_anchors, objective, OBJECTIVES, thresholds, finalists, restarts,
                                enumeration_limit, min_spacing, fixed, max_per_face)
    first = thresholds[0] if thresholds else None
    setup = make_setup(tag_positions, device, n_repeats, bias_mode, [first] if objective == "coverage" else None,
                       prior_std, bounds=bounds)
    effects = None if pair_effects is None else check_effects(pair_effects, len(setup.tag_positions), len(cands))
    pairs = pair_terms(cands, setup.tag_positions, device, int(n_repeats), bias_mode, effects)
    problem = _Problem(cands, labels, setup, pairs, constraints, objective, first)

    origin: dict[tuple[int, ...], str] = {}
    free = n_anchors - len(constraints.fixed)
    n_pool = int(constraints.allowed(list(constraints.fixed)).sum())
    if math.comb(n_pool, free) <= enumeration_limit:
        problem.enumerate()
        origin_default = "enumeration"
    else:
        origin_default = "swap-neighbour"
        rng = np.random.default_rng([int(seed), int(n_anchors)])
        starts = [("greedy-log-det", problem.greedy_log_det()), ("greedy-objective", problem.greedy_objective())]
        starts += [(f"restart-{k}", problem.random_start(rng)) for k in range(restarts)]
        starts = [(name, start) for name, start in starts if start is not None]
        optima = problem.local_search([start for _, start in starts]) if starts else []
        for (name, _), (optimum, _) in zip(starts, optima):
            origin.setdefault(tuple(sorted(optimum)), name)
    best = problem.finalists(finalists)
    if not best:
        constraints.refuse_infeasible()
    return _describe(problem, best, origin, origin_default, thresholds)


def _describe(problem: _Problem, best, origin, origin_default: str, thresholds: tuple[float, ...]) -> list[Placement]:
    """Finalists as :class:`Placement`, re-screened at every threshold."""
    sets = np.array([row for row, _ in best], dtype=np.int64)
    levels = np.asarray(thresholds, dtype=float)
    result = screen_indexed(problem.pairs, sets, replace(problem.setup, thresholds=levels))
    out = []
    for i, (row, key) in enumerate(best):
        if problem.objective == "mean-error":
            value = float(result.penalised_mean_error[i])
        elif problem.objective == "log-det":
            value = float(result.log_det[i])
        else:
            value = float(result.predicted_fraction[i, 0])
        indices = np.asarray(row, dtype=np.int64)
        out.append(Placement(
            indices, problem.candidates[indices], problem.labels[indices], problem.objective, value,
            float(result.mean_error[i]), float(result.log_det[i]), thresholds,
            tuple(float(f) for f in result.predicted_fraction[i]), bool(result.coplanar[i]),
            int(result.ill_conditioned[i]), origin.get(tuple(row), origin_default), problem.n_evaluated,
            float(result.localized_fraction[i]),
        ))
    return out
