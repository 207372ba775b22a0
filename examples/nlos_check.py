"""The NLOS model against real data: a calibrated NLOS condition as a stand-in material.

Calibrates the DW1000 static LOS and NLOS ranges (shared data set ``dw1000-outdoor``, see
docs/validation.md) on half of the measurement setups (a setup: one anchor height and one
separation, measured in both conditions), then predicts the other half: a site with one
obstacle whose material stands in for the NLOS condition (``Material.device``), a pair per
held-out setup whose straight path crosses it and one whose path is clear, ranges simulated
through the pipeline's wall model (:func:`anchorplan.ranging.ranges_through_walls`). The
figure compared is the NLOS − LOS mean range error over the held-out setups,

    Δ = mean_g (ē_NLOS,g − ē_LOS,g),   ē_c,g = mean range error of setup g in condition c [m],

measured (outliers dropped by the calibration's own rule; 95 % t-interval over the setups) and
simulated (mean over ``--realisations`` independent draws of the per-pair accuracy term).

    python examples/nlos_check.py [DATASET | ranges.csv] [--seed 0] [--realisations 200]

DATASET is the folder of the shared data set (default /work/shared/data/dw1000-outdoor); a
CSV in the calibration format (true_distance, range, anchor, condition) works as well, e.g.
tests/data/dw1000_static_slice.csv.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from anchorplan.calibration import calibrate_device
from anchorplan.calibration._outliers import reject_outliers
from anchorplan.environment import SiteEnvironment
from anchorplan.environment._site import Site
from anchorplan.ranging import combination_keys, ideal_ranges, perturb_ranges, ranges_through_walls, tag_keys

DEFAULT_DATASET = Path("/work/shared/data/dw1000-outdoor")
#: Height of the tag in the static measurements [m] (the data set's README).
TAG_HEIGHT = 1.0


@dataclass(frozen=True)
class Check:
    """Measured and simulated NLOS − LOS mean range error over the held-out setups [m]."""

    measured: float
    low: float
    high: float
    simulated: float
    n_calibration: int
    n_held_out: int

    @property
    def within(self) -> bool:
        """Whether the simulated difference lies in the measured confidence interval."""
        return self.low <= self.simulated <= self.high


def load_table(source: Path) -> pd.DataFrame:
    """Calibration-format ranges: a CSV as it is, or the data set folder converted."""
    if source.is_file():
        return pd.read_csv(source)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from dw1000_outdoor import convert_static  # the one converter of the data set's static files

    with tempfile.TemporaryDirectory() as folder:
        target = Path(folder) / "static.csv"
        convert_static(source, target)
        return pd.read_csv(target)


def split_setups(table: pd.DataFrame, seed: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Half the setups measured in both conditions for calibration, the other half held out."""
    setups = table.groupby(["anchor", "true_distance"])["condition"].nunique()
    both = setups[setups == 2].index.to_frame(index=False)
    chosen = np.random.default_rng(seed).permutation(len(both))[: len(both) // 2]
    calibration = both.iloc[np.sort(chosen)]
    key = pd.MultiIndex.from_frame(table[["anchor", "true_distance"]])
    in_calibration = key.isin(pd.MultiIndex.from_frame(calibration))
    in_both = key.isin(pd.MultiIndex.from_frame(both))
    return table[in_calibration].reset_index(drop=True), table[in_both & ~in_calibration].reset_index(drop=True)


def point_errors(table: pd.DataFrame) -> pd.DataFrame:
    """Mean range error [m] per (setup, condition), outliers dropped by the calibration's rule."""
    groups = table.groupby(["condition", "anchor", "true_distance"]).ngroup().to_numpy()
    keep = reject_outliers(table["range"].to_numpy(float), groups).keep
    kept = table[keep].assign(error=lambda t: t["range"] - t["true_distance"])
    return kept.groupby(["anchor", "true_distance", "condition"])["error"].mean().unstack("condition")


def stand_in_site(nlos_device, extent: float) -> SiteEnvironment:
    """A flat open site with one obstacle across y ∈ [0.5, 4] m at x = 1 m, whose material is
    the NLOS condition: paths along y = 2 m cross it, paths along y = −2 m do not."""
    return SiteEnvironment(Site(
        outline=((-2.0, -6.0), (extent, -6.0), (extent, 6.0), (-2.0, 6.0)),
        height=4.0,
        obstacles=({"id": "nlos", "polygon": ((0.9, 0.5), (1.1, 0.5), (1.1, 4.0), (0.9, 4.0)),
                    "z": (0.0, 4.0), "material": "nlos-condition"},),
        materials={"nlos-condition": {"name": "nlos-condition", "device": nlos_device,
                                      "source": "anchorplan calibrate, NLOS condition"}},
        anchor_places={"walls": ()},
    ))


def simulated_difference(held_out: pd.DataFrame, los, nlos, realisations: int, seed: int) -> float:
    """Simulated Δ [m]: per held-out setup, a crossing and a clear pair at its anchor height and
    distance, ``realisations`` draws each (per-pair accuracy, 20 repeats), the LOS device the
    scenario's and the NLOS condition the obstacle's stand-in."""
    setups = held_out[["anchor", "true_distance"]].drop_duplicates().to_numpy()
    heights = np.array([float(a.split("@")[1].removesuffix("cm")) / 100.0 for a in setups[:, 0]])
    distances = setups[:, 1].astype(float)
    separation = np.sqrt(np.maximum(distances**2 - (heights - TAG_HEIGHT) ** 2, 0.0))
    environment = stand_in_site(nlos, float(separation.max()) + 2.0)
    differences = []
    key = combination_keys(seed, 1)[0]
    for index, (height, across) in enumerate(zip(heights, separation)):
        anchors = np.array([[0.0, 2.0, height], [0.0, -2.0, height]])
        tags = np.repeat([[across, 2.0, TAG_HEIGHT], [across, -2.0, TAG_HEIGHT]], realisations, axis=0)
        keys = tag_keys(key, index * 2 * realisations + np.arange(len(tags)))
        effects = environment.path_effects(anchors, tags)
        ranges = ranges_through_walls(ideal_ranges(anchors, tags), los, 20, keys, "per-pair", effects,
                                      perturb_ranges, environment.stand_in_devices)
        error = ranges.mean(axis=1) - ideal_ranges(anchors, tags)
        crossing, clear = error[:realisations, 0], error[realisations:, 1]  # each tag with its own anchor
        assert effects.crossings[:realisations, 0].all() and not effects.crossings[realisations:, 1].any()
        differences.append(crossing.mean() - clear.mean())
    return float(np.mean(differences))


def nlos_check(table: pd.DataFrame, seed: int = 0, realisations: int = 200, confidence: float = 0.95) -> Check:
    """Calibrate on half the setups, predict the other half's NLOS − LOS mean range error."""
    calibration, held_out = split_setups(table, seed)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "calibration.csv"
        calibration.to_csv(path, index=False)
        fitted = calibrate_device(path, name="dw1000-static", seed=seed)
    los, nlos = fitted.device("LOS"), fitted.device("NLOS")
    points = point_errors(held_out)
    difference = (points["NLOS"] - points["LOS"]).to_numpy()
    n = difference.size
    half = stats.t.ppf(0.5 + confidence / 2, n - 1) * difference.std(ddof=1) / np.sqrt(n)
    measured = float(difference.mean())
    simulated = simulated_difference(held_out, los, nlos, realisations, seed)
    n_calibration = calibration.groupby(["anchor", "true_distance"]).ngroups
    return Check(measured, measured - half, measured + half, simulated, n_calibration, n)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", nargs="?", type=Path, default=DEFAULT_DATASET)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--realisations", type=int, default=200)
    args = parser.parse_args(argv)
    check = nlos_check(load_table(args.source), args.seed, args.realisations)
    print(f"setups: {check.n_calibration} calibrated, {check.n_held_out} held out (seed {args.seed})")
    print(f"measured  NLOS − LOS mean range error: {check.measured * 100:+.2f} cm "
          f"(95 % CI {check.low * 100:+.2f} … {check.high * 100:+.2f} cm)")
    print(f"simulated NLOS − LOS mean range error: {check.simulated * 100:+.2f} cm "
          f"({'within' if check.within else 'OUTSIDE'} the interval)")
    return 0 if check.within else 1


if __name__ == "__main__":
    raise SystemExit(main())
