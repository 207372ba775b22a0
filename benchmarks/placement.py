"""Placement screen throughput, search time per N, optimality gap against exhaustive enumeration.

    python benchmarks/placement.py            # full: 100 000 placements, N = 4..12, 20 gap instances
    python benchmarks/placement.py --quick    # smoke test: 20 000 placements, N = 4, 8, 4 gap instances
    python benchmarks/placement.py --screen   # only the screen throughput (with and without site effects)

One process. The paper's room (15 × 15 × 3 m), 216 tag points on the 6 × 6 × 6 cell-centre grid,
candidates on the four walls every 1 m at heights 0.5, 1.5, 2.5 m and a 3 m ceiling grid,
DecaWave TREK1000, R = 100 repeats, 'per-pair' bias. Targets (issue 8): screen ≥ 100 000
placements/s (216 tags, 8 anchors, 2 cores); search within 2 % of the exhaustive optimum on
≥ 19 of 20 random instances (30–40 candidates, N = 4–6), with a Monte-Carlo F(ε) compatible with
the optimum's.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
from scipy.special import erf

import anchorplan as ap
from anchorplan.geometry import tag_grid
from anchorplan.placement import PairEffects, screen_placements, search_placements
from anchorplan.placement._constraints import check_options
from anchorplan.placement._rules import half_sphere_rule
from anchorplan.placement._screen import make_setup, pair_terms, screen_indexed
from anchorplan.placement._search import OBJECTIVES, _Problem, objective_keys
from anchorplan.ranging import perturb_ranges, tag_keys

DEVICE = ap.get_device_preset("decawave-trek1000")
ROOM = np.array([15.0, 15.0, 3.0])
REPEATS = 100


def paper_candidates() -> tuple[np.ndarray, np.ndarray]:
    """Walls every 1 m at three heights, ceiling every 3 m: (n, 3) [m] and face labels."""
    points, labels = [], []
    along = np.arange(0.0, 15.01, 1.0)
    for z in (0.5, 1.5, 2.5):
        for x in along:
            points += [(x, 0.0, z), (x, 15.0, z)]
            labels += ["y-min", "y-max"]
        for y in along[1:-1]:
            points += [(0.0, y, z), (15.0, y, z)]
            labels += ["x-min", "x-max"]
    for x in np.arange(1.5, 15.0, 3.0):
        for y in np.arange(1.5, 15.0, 3.0):
            points.append((x, y, 3.0))
            labels.append("z-max")
    return np.array(points), np.array(labels, dtype=object)


def numpy_screen(anchor_sets, tags, device, repeats, chunk=250):
    """The screen's mean-error formula in plain numpy (same rule, same prior, same penalty)."""
    setup = make_setup(tags, device, repeats, "per-pair", None)
    dirs, weights = half_sphere_rule(setup.sphere_order)
    out = np.empty(len(anchor_sets))
    for start in range(0, len(anchor_sets), chunk):
        sets = anchor_sets[start:start + chunk]
        diff = tags[None, :, None, :] - sets[:, None, :, :]
        d = np.linalg.norm(diff, axis=-1)
        u = diff / d[..., None]
        v = device.accuracy**2 / 3 + device.sigma_at(d) ** 2 / repeats
        info = np.einsum("ptki,ptkj,ptk->ptij", u, u, 1.0 / v) + setup.delta * np.eye(3)
        cov = np.linalg.inv(info)
        q = np.einsum("mi,ptij,mj->ptm", dirs, cov, dirs)
        mean = np.sqrt(8 / np.pi) * np.sqrt(q) @ weights
        centre = sets.mean(axis=1)
        values, vectors = np.linalg.eigh(np.einsum("pki,pkj->pij", sets - centre[:, None], sets - centre[:, None]))
        coplanar = np.sqrt(np.maximum(values[:, 0], 0) / sets.shape[1]) <= setup.coplanar_tolerance
        mirror = 2 * np.abs(np.einsum("pi,pti->pt", vectors[:, :, 0], tags[None] - centre[:, None]))
        mean = np.where(coplanar[:, None], 0.5 * mean + 0.5 * np.maximum(mean, mirror), mean)
        out[start:start + chunk] = mean.mean(axis=1)
    return out


def timed(function, *args, **kwargs):
    wall, cpu = time.perf_counter(), time.process_time()
    result = function(*args, **kwargs)
    return result, time.perf_counter() - wall, time.process_time() - cpu


def screen_throughput(n_placements: int, n_baseline: int, tags, candidates) -> None:
    rng = np.random.default_rng(2024)
    grid_index = np.array([rng.choice(len(candidates), 8, replace=False) for _ in range(n_placements)])
    grid_sets = candidates[grid_index]
    wall_sets = rng.uniform([0, 0, 0.3], [15, 15, 2.9], size=(n_baseline, 8, 3))
    side = rng.integers(0, 4, size=(n_baseline, 8))
    wall_sets[..., 0] = np.where(side == 0, 0.0, np.where(side == 1, 15.0, wall_sets[..., 0]))
    wall_sets[..., 1] = np.where(side == 2, 0.0, np.where(side == 3, 15.0, wall_sets[..., 1]))
    screen_placements(grid_sets[:100], tags, DEVICE, REPEATS, thresholds=[0.3])  # compile / load cache
    import numba

    print(f"screen: 216 tag points, 8 anchors, numba threads: {numba.get_num_threads()}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f} (rates in one run; cpu pl./s = placements / process CPU s)")
    print(f"{'case':46s} {'placements/s':>13s} {'cpu pl./s':>11s} {'x numpy':>8s} {'max |rel diff|':>15s}")
    baseline, wall, cpu = timed(numpy_screen, grid_sets[:n_baseline], tags, DEVICE, REPEATS)
    numpy_rate, numpy_cpu_rate = n_baseline / wall, n_baseline / cpu
    print(f"{'plain numpy, same formula':46s} {numpy_rate:13,.0f} {numpy_cpu_rate:11,.0f} {1:8.0f}")
    for label, sets, thresholds, runs in (
        ("screen, grid candidates, mean error", grid_sets, None, 3),
        ("screen, grid candidates, + F(0.3), F(0.6)", grid_sets, [0.3, 0.6], 3),
        # Distinct anchors: each placement computes its own 1 728 pair terms in numpy.
        ("screen, every anchor distinct, mean error", wall_sets[:n_baseline], None, 1),
    ):
        best = None
        for _ in range(runs):
            result, wall, cpu = timed(screen_placements, sets, tags, DEVICE, REPEATS, thresholds=thresholds)
            if best is None or wall < best[0]:
                best = (wall, cpu)
        diff = np.abs(result.mean_error[:n_baseline] / baseline - 1).max() if sets is grid_sets else float("nan")
        rate = len(sets) / best[0]
        print(f"{label:46s} {rate:13,.0f} {len(sets) / best[1]:11,.0f} {rate / numpy_rate:8.0f} {diff:15.1e}")
    effects_ratio(grid_index, tags, candidates)


def site_effects(tags, candidates, nlos: float, lost: float, seed: int = 7) -> PairEffects:
    """Random per-pair effects: a ``nlos`` share of the pairs behind walls (bias 0–0.4 m, added σ
    0–0.35 m: UTIL's wooden shelf to metal), a ``lost`` share unusable."""
    rng = np.random.default_rng(seed)
    shape = (len(tags), len(candidates))
    behind = rng.random(shape) < nlos
    return PairEffects(np.where(behind, rng.uniform(0, 0.4, shape), 0.0),
                       np.where(behind, rng.uniform(0, 0.35, shape), 0.0), rng.random(shape) >= lost)


def effects_ratio(grid_index, tags, candidates, runs: int = 3) -> None:
    """The search's screen path (pair terms of the candidates once, placements as index sets)
    without and with site effects, in one process: the cost of the mask and the NLOS bias."""
    grid_index = grid_index[:20_000]
    print(f"\nscreen as the search calls it (candidate pair terms once, {len(grid_index):,} index sets of 8), "
          "without and with per-pair site effects; ratios of wall and of CPU rates to 'no effects'")
    print(f"{'case':62s} {'placements/s':>13s} {'cpu pl./s':>11s} {'wall ratio':>10s} {'cpu ratio':>9s}")
    cases = (("mean error", None), ("+ F(0.3), F(0.6)", [0.3, 0.6]))
    for label, thresholds in cases:
        setup = make_setup(tags, DEVICE, REPEATS, "per-pair", thresholds)
        rates = {}
        for name, effects in (("no effects", None),
                              ("zero effects, all usable (mask on)", PairEffects.none(len(tags), len(candidates))),
                              ("30 % NLOS σ, no bias, 10 % lost", _no_bias(site_effects(tags, candidates, 0.3, 0.1))),
                              ("30 % NLOS σ + bias, 10 % lost", site_effects(tags, candidates, 0.3, 0.1))):
            pairs = pair_terms(candidates, setup.tag_positions, DEVICE, REPEATS, "per-pair", effects)
            screen_indexed(pairs, grid_index[:100], setup)  # compile / load cache
            best = None
            for _ in range(runs):
                _, wall, cpu = timed(screen_indexed, pairs, grid_index, setup)
                if best is None or wall < best[0]:
                    best = (wall, cpu)
            rates[name] = (len(grid_index) / best[0], len(grid_index) / best[1])
            wall_ratio, cpu_ratio = (rates[name][i] / rates["no effects"][i] for i in (0, 1))
            print(f"{label + ', ' + name:62s} {rates[name][0]:13,.0f} {rates[name][1]:11,.0f} {wall_ratio:10.2f} "
                  f"{cpu_ratio:9.2f}")


def _no_bias(effects: PairEffects) -> PairEffects:
    return PairEffects(np.zeros_like(effects.bias), effects.sigma, effects.usable)


def greedy_comparison(problem: _Problem) -> dict[str, float]:
    """Keys after each construction, before and after swap."""
    out = {}
    for name, build in (("log-det", problem.greedy_log_det), ("objective", problem.greedy_objective)):
        start = build()
        out[name] = float(problem.keys(np.array([start]))[0])
        out[name + "+swap"] = problem.swap(start)[1]
    return out


def search_times(tags, candidates, labels, sizes) -> None:
    print(f"\nsearch: {len(candidates)} candidates, 216 tag points, objective mean-error, restarts 4, finalists 5")
    print(f"{'N':>3s} {'time s':>7s} {'evaluated':>10s} {'best mean m':>12s} {'F(0.3)':>7s}  {'found by':16s}"
          f" {'greedy logdet':>13s} {'+swap':>7s} {'greedy obj':>10s} {'+swap':>7s}")
    setup = make_setup(tags, DEVICE, REPEATS, "per-pair", None)
    pairs = pair_terms(candidates, setup.tag_positions, DEVICE, REPEATS, "per-pair")
    for n in sizes:
        found, wall, _ = timed(search_placements, candidates, labels, tags, DEVICE, REPEATS, n, threshold=[0.3])
        constraints = check_options(candidates, labels, n, "mean-error", OBJECTIVES, (), 1, 0, 0, 0.0, (), None)
        problem = _Problem(candidates, labels, setup, pairs, constraints, "mean-error", None)
        greedy = greedy_comparison(problem)
        top = found[0]
        print(f"{n:3d} {wall:7.2f} {top.n_evaluated:10,d} {top.mean_error:12.4f} {top.predicted_fraction[0]:7.3f}  "
              f"{top.found_by:16s} {greedy['log-det']:13.4f} {greedy['log-det+swap']:7.4f} "
              f"{greedy['objective']:10.4f} {greedy['objective+swap']:7.4f}")


def simulated_fraction(anchors, tags, threshold, key) -> tuple[float, float, float]:
    """Monte-Carlo F(threshold) with its 95 % limits (real perturbation, LM, mean-position fusion)."""
    ideal = ap.ideal_ranges(anchors, tags)
    ranges = perturb_ranges(ideal, DEVICE, 10, tag_keys(key, np.arange(len(tags))), "per-pair")
    errors = np.linalg.norm(ap.locate(anchors, ranges).mean(axis=1) - tags, axis=1)
    fraction = float((errors <= threshold).mean())
    low, high = ap.ecdf_limits(np.array([fraction]), len(tags))
    return fraction, float(low[0]), float(high[0])


def gap_study(n_instances: int) -> None:
    room = np.array([10.0, 8.0, 3.0])
    tags = tag_grid(np.zeros(3), room, (4, 4, 3))
    check_tags = tag_grid(np.zeros(3), room, (12, 10, 5))
    print(f"\noptimality gap: {n_instances} random instances, 10 x 8 x 3 m room, 48 tag points, DecaWave, R = 10;"
          " search with enumeration off (restarts 4) against exhaustive enumeration")
    print(f"{'#':>2s} {'cand':>4s} {'N':>2s} {'subsets':>8s} {'optimum m':>10s} {'search m':>9s} {'gap %':>6s}"
          f" {'found by':16s} {'enum s':>6s} {'search s':>8s} {'MC F(0.2) opt [95%]':>22s} {'MC F(0.2) search':>16s} ok")
    within, compatible, wins = 0, 0, {"greedy-log-det": 0, "greedy-objective": 0, "restart": 0, "swap-neighbour": 0}
    for i in range(n_instances):
        rng = np.random.default_rng(100 + i)
        n_anchors = 4 + i % 3
        n_candidates = {4: 40, 5: 36, 6: 30}[n_anchors]
        face = rng.integers(0, 5, n_candidates)
        points = rng.uniform([0, 0, 0.3], [10, 8, 2.9], size=(n_candidates, 3))
        for f, (axis, value) in enumerate([(1, 0.0), (1, 8.0), (0, 0.0), (0, 10.0), (2, 3.0)]):
            points[face == f, axis] = value
        labels = np.array(["y-min", "y-max", "x-min", "x-max", "z-max"], dtype=object)[face]
        exact, t_enum, _ = timed(search_placements, points, labels, tags, DEVICE, 10, n_anchors,
                                 enumeration_limit=10**7, finalists=1)
        found, t_search, _ = timed(search_placements, points, labels, tags, DEVICE, 10, n_anchors,
                                   enumeration_limit=0, seed=i, finalists=1)
        gap = found[0].objective_value / exact[0].objective_value - 1
        within += gap <= 0.02
        origin = found[0].found_by.split("-")[0] if found[0].found_by.startswith("restart") else found[0].found_by
        wins[origin] = wins.get(origin, 0) + 1
        f_opt = simulated_fraction(exact[0].positions, check_tags, 0.2, 7 + i)
        f_search = simulated_fraction(found[0].positions, check_tags, 0.2, 7 + i)
        ok = f_opt[1] <= f_search[0] <= f_opt[2]
        compatible += ok
        print(f"{i:2d} {n_candidates:4d} {n_anchors:2d} {math.comb(n_candidates, n_anchors):8,d} "
              f"{exact[0].objective_value:10.4f} {found[0].objective_value:9.4f} {100 * gap:6.2f} "
              f"{found[0].found_by:16s} {t_enum:6.1f} {t_search:8.2f} "
              f"{f_opt[0]:8.3f} [{f_opt[1]:.3f}, {f_opt[2]:.3f}] {f_search[0]:16.3f} {'yes' if ok else 'NO'}")
    print(f"within 2 %: {within}/{n_instances} (target ≥ 19/20); MC F compatible: {compatible}/{n_instances}; "
          f"best found by: {wins}")


def end_to_end() -> None:
    """`anchorplan design paper-case-study-optimized` as a user runs it (process start to files
    written, figures and report included), beside the fixed-pattern case study with the same
    solver in the same run; numba's cache is warmed by a first, untimed run of each."""
    import os
    import resource
    import subprocess
    import sys
    import tempfile

    def run(arguments: list[str], folder: str) -> tuple[float, float]:
        command = [sys.executable, "-c", "from anchorplan.frontends.cli import main; main()", "design", *arguments,
                   "--out", folder, "--no-resume"]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)

    print("\n## end to end (process start to files written, figures and report included)")
    with tempfile.TemporaryDirectory() as scratch:
        rows = []
        for label, arguments in (("paper-case-study, levenberg-marquardt", ["paper-case-study", "--solver",
                                                                             "levenberg-marquardt"]),
                                 ("paper-case-study-optimized", ["paper-case-study-optimized"])):
            run(arguments, f"{scratch}/warm")
            wall, cpu = run(arguments, f"{scratch}/timed")
            rows.append((label, wall, cpu))
            print(f"{label:40s} {wall:7.1f} s wall {cpu:7.1f} s CPU")
        print(f"optimized / fixed patterns: {rows[1][1] / rows[0][1]:.1f} x wall, {rows[1][2] / rows[0][2]:.1f} x CPU "
              f"(target: optimized < 60 s wall)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="smaller runs (smoke test)")
    parser.add_argument("--end-to-end", action="store_true", help="only the end-to-end run of paper-case-study-optimized")
    parser.add_argument("--screen", action="store_true", help="only the screen throughput, with and without site effects")
    args = parser.parse_args()
    if args.end_to_end:
        end_to_end()
        return
    tags = tag_grid(np.zeros(3), ROOM, (6, 6, 6))
    candidates, labels = paper_candidates()
    screen_throughput(20_000 if args.quick else 100_000, 1_000 if args.quick else 5_000, tags, candidates)
    if args.screen:
        return
    search_times(tags, candidates, labels, [4, 8] if args.quick else list(range(4, 13)))
    gap_study(4 if args.quick else 20)
    end_to_end()


if __name__ == "__main__":
    main()
