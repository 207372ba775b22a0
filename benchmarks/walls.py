"""Wall-crossing throughput: pair checks per second (anchor–tag paths × walls) of the numba
kernel beside shapely's vectorised ``shapely.intersects`` on the same problem, in one process.

    python benchmarks/walls.py            # 250 walls, 200 anchors × 1 000 tags (50 M checks)
    python benchmarks/walls.py --quick    # 250 walls, 100 anchors × 200 tags (5 M checks)

The plan: 250 random walls 1–12 m long over 50 × 50 m, random anchors and tags (the same seed
each run). Both sides answer the same question for every (path, wall): does the path's plan view
meet the wall's centre line; the kernel also measures the path inside each crossed wall's slab,
height-aware. The kernel is timed after a warm-up call (numba compiles on first use, or loads
its cache), best of three; shapely once, on the same problem. Target (issue 9): ≥ 10 million pair checks/s on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import shapely

from anchorplan.environment._crossing import path_materials

TARGET = 10e6


def plan(n_walls: int, n_anchors: int, n_tags: int, seed: int = 20261215):
    """Random walls (W, 4), half thicknesses (W,), anchors (K, 3) and tags (T, 3) [m]."""
    rng = np.random.default_rng(seed)
    starts = rng.uniform(0.0, 50.0, (n_walls, 2))
    angles = rng.uniform(0.0, 2 * np.pi, n_walls)
    lengths = rng.uniform(1.0, 12.0, n_walls)
    ends = np.column_stack([starts, starts + lengths[:, None] * np.column_stack([np.cos(angles), np.sin(angles)])])
    half = rng.uniform(0.02, 0.15, n_walls)
    anchors = np.column_stack([rng.uniform(0, 50, (n_anchors, 2)), rng.uniform(2.0, 3.0, n_anchors)])
    tags = np.column_stack([rng.uniform(0, 50, (n_tags, 2)), rng.uniform(0.5, 2.0, n_tags)])
    return ends, half, anchors, tags


def kernel(ends, half, anchors, tags, n_materials=8):
    n_walls = len(ends)
    material = (np.arange(n_walls) % n_materials).astype(np.int64)
    return path_materials(
        anchors, tags, ends, half, np.tile([0.0, 3.0], (n_walls, 1)), material,
        np.zeros(n_walls + 1, np.int64), np.empty((0, 4)), np.zeros(1, np.int64), np.empty(0), np.empty(0),
        np.empty((0, 2)), np.empty(0, np.int64), n_materials, np.zeros(n_materials, bool),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    n_walls, n_anchors, n_tags = (250, 100, 200) if args.quick else (250, 200, 1000)
    ends, half, anchors, tags = plan(n_walls, n_anchors, n_tags)
    checks = n_walls * n_anchors * n_tags
    started = time.perf_counter()
    kernel(ends, half, anchors, tags[:2])
    first_call = time.perf_counter() - started
    best = np.inf
    for _ in range(3):
        started = time.perf_counter()
        _, counts, _ = kernel(ends, half, anchors, tags)
        best = min(best, time.perf_counter() - started)
    rate = checks / best

    walls = shapely.linestrings(ends.reshape(-1, 2, 2))
    shapely_tags = tags
    paths = shapely.linestrings(np.stack([np.repeat(anchors[None, :, :2], len(shapely_tags), 0),
                                          np.repeat(shapely_tags[:, None, :2], n_anchors, 1)], axis=2).reshape(-1, 2, 2))
    started = time.perf_counter()
    crossed = shapely.intersects(paths[:, None], walls[None, :])
    shapely_time = time.perf_counter() - started
    shapely_rate = crossed.size / shapely_time
    # the same answer: walls crossed per path
    agree = np.array_equal(counts.reshape(-1, counts.shape[-1]).sum(axis=1), crossed.sum(axis=1))

    print(f"cores: {os.cpu_count()}, numba threads: {__import__('numba').get_num_threads()}")
    print(f"problem: {n_walls} walls × {n_anchors} anchors × {n_tags} tags = {checks:,} pair checks")
    print(f"kernel first call (compile or cache load): {first_call:.2f} s")
    print(f"kernel:  {best:.3f} s  → {rate / 1e6:.1f} M pair checks/s (target ≥ {TARGET / 1e6:.0f} M: {'met' if rate >= TARGET else 'MISSED'})")
    print(f"shapely: {shapely_time:.3f} s for {crossed.size:,} checks → {shapely_rate / 1e6:.2f} M pair checks/s")
    print(f"ratio kernel / shapely: {rate / shapely_rate:.1f}×; walls crossed per path agree: {agree}")


if __name__ == "__main__":
    main()
