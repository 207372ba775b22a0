"""Synthetic experiments where the truth is known: ranges drawn with numpy, not with anchorplan."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ANCHORS = {"A1": [0.0, 0.0, 0.5], "A2": [20.0, 0.0, 2.5], "A3": [20.0, 10.0, 0.5], "A4": [0.0, 10.0, 2.5]}
STATIC_POINTS = {
    "P1": [4.0, 3.0, 1.2], "P2": [10.0, 5.0, 1.0], "P3": [16.0, 7.0, 1.4],
    "P4": [6.0, 8.0, 1.1], "P5": [14.0, 2.0, 1.3], "P6": [10.0, 9.0, 0.9],
}
SIGMA = 0.05


def device(sigma: float = SIGMA, offset: float = 0.0) -> dict:
    """An inline device: zero accuracy term, flat σ [m], optional bias offset [m]."""
    return {"name": f"synthetic-{sigma:g}", "accuracy": 0.0, "sigma_bin_edges": [0.0, 100.0], "sigma": [sigma], "bias_offset": offset}


def distances(points: np.ndarray) -> np.ndarray:
    anchors = np.array(list(ANCHORS.values()))
    return np.linalg.norm(np.asarray(points)[..., None, :] - anchors, axis=-1)


def write_static(folder: Path, *, sigma: float = SIGMA, model_sigma: float = SIGMA, epochs: int = 60,
                 seed: int = 0, with_sample: bool = True, tag_height: float | None = None) -> Path:
    """A static experiment: measured CSV with ``epochs`` epochs per point, experiment YAML.

    With ``tag_height`` every point is at that height and the experiment is planar.
    """
    rng = np.random.default_rng(seed)
    points = {k: [v[0], v[1], v[2] if tag_height is None else tag_height] for k, v in STATIC_POINTS.items()}
    rows = []
    for name, point in points.items():
        true = distances(np.array(point))
        for e in range(epochs):
            for anchor, r in zip(ANCHORS, true + rng.normal(0.0, sigma, true.size)):
                rows.append({"point": name, "anchor": anchor, "range": r, "sample": e})
    table = pd.DataFrame(rows)
    if not with_sample:
        table = table.drop(columns="sample")
    table.to_csv(folder / "static.csv", index=False)
    experiment = {
        "name": "synthetic-static", "anchors": ANCHORS, "device": device(model_sigma), "solver": "levenberg-marquardt",
        "simulation": {"bias_realisations": 20, "seed": 1},
        "static": {"points": points, "measurements": "static.csv"},
    }
    if tag_height is not None:
        experiment["tag_height"] = tag_height
    path = folder / "static.yaml"
    path.write_text(yaml.safe_dump(experiment, sort_keys=False))
    return path


def route_position(t: np.ndarray) -> np.ndarray:
    """A drive at 1 m/s: (2, 2) → (18, 2) in 16 s, stand 6 s, (18, 2) → (18, 8) in 6 s; z = 1 m."""
    t = np.asarray(t, float)
    x = np.where(t < 16.0, 2.0 + t, 18.0)
    y = np.where(t < 22.0, 2.0, 2.0 + np.clip(t - 22.0, 0.0, 6.0))
    return np.column_stack([x, y, np.full(t.shape, 1.0)])


def write_dynamic(folder: Path, *, sigma: float = SIGMA, model_sigma: float = SIGMA, offset: float = 0.0,
                  model_offset: float = 0.0, seed: int = 0, latency: float = 0.0,
                  model_motion: dict | None = None, runs: int = 1) -> Path:
    """A planar dynamic run: RTK-like truth at 8 Hz, ranging rounds at 10 Hz staggered by 2 ms.

    ``latency`` [s]: a range stamped t is the distance at t − latency; ``model_motion``: the
    experiment device's ``motion:`` terms; ``runs``: simulated runs (``simulation.run_realisations``).
    """
    rng = np.random.default_rng(seed)
    truth_time = np.arange(0.0, 28.0 + 1e-9, 0.125)
    truth = route_position(truth_time)
    pd.DataFrame({"time": truth_time, "x": truth[:, 0], "y": truth[:, 1], "z": truth[:, 2]}).to_csv(folder / "truth.csv", index=False)
    rounds = np.arange(0.05, 27.9, 0.1)
    stagger = 0.002 * np.arange(len(ANCHORS))
    times = (rounds[:, None] + stagger[None, :]).ravel()
    anchor_names = np.tile(list(ANCHORS), rounds.size)
    anchors = np.array([ANCHORS[a] for a in anchor_names])
    true = np.linalg.norm(route_position(times - latency) - anchors, axis=1)
    measured = true + offset + rng.normal(0.0, sigma, true.size)
    pd.DataFrame({"time": times, "anchor": anchor_names, "range": measured}).to_csv(folder / "ranges.csv", index=False)
    experiment = {
        "name": "synthetic-dynamic", "anchors": ANCHORS,
        "device": {**device(model_sigma, model_offset), **({} if model_motion is None else {"motion": model_motion})},
        "solver": "levenberg-marquardt", "tag_height": 1.0,
        "simulation": {"bias_realisations": 20, "seed": 2, **({"run_realisations": runs} if runs > 1 else {})},
        "dynamic": {
            "trajectory": "truth.csv", "measurements": "ranges.csv", "epoch_window": 0.05,
            "waypoints": {"W1": {"x": 18.0, "y": 2.0, "z": 1.0, "start_time": 16.2, "end_time": 21.8}},
            "paths": {"east": {"from": [2.0, 2.0, 1.0], "to": [18.0, 2.0, 1.0]},
                      "north": {"from": "W1", "to": [18.0, 8.0, 1.0]}},
            "corridor": 0.5,
        },
    }
    path = folder / "dynamic.yaml"
    path.write_text(yaml.safe_dump(experiment, sort_keys=False))
    return path
