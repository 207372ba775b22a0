"""The paper's case study (Section V): which runs it is, and Tables IV–V beside this run's values."""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from anchorplan.analysis._variants import by_anchors
from anchorplan.models._scenario import Scenario
from anchorplan.pipeline._paper_configurations import (
    FEWEST_ANCHORS,
    MOST_ANCHORS,
    PAPER_DEVICES,
    PAPER_TABLE_THRESHOLD,
    PAPER_TABLES,
    comparison_verdicts,
)
from anchorplan.pipeline._score import threshold_label


#: What the paper's Section V-B reports, quoted for the side-by-side report (reference text).
PAPER_FINDINGS: tuple[str, ...] = (
    "Configuration 2 wins with few anchors (for 4 and 5 anchors with DecaWave, 4 to 6 with BeSpoon and "
    "Ubisense); with more anchors (> 7) the two configurations are compatible.",
    "Configuration 1 improves monotonically with the number of anchors, for every device; a mean error of "
    "about 30 cm needs seven anchors.",
    "Configuration 2 is scarcely affected by the number of anchors: its result with four anchors is compatible "
    "with those up to 10 (DecaWave) and 11 anchors (BeSpoon, Ubisense).",
    "Ubisense is the worst device: in configuration 1 always worse than DecaWave and BeSpoon, which are "
    "compatible from 6 anchors on; in configuration 2 DecaWave and BeSpoon are always compatible and Ubisense "
    "is compatible with them for 4 to 9 anchors.",
)

#: The paper's Finding 1 per device: the anchor counts at which configuration 2 is better (reference text).
PAPER_CONFIGURATION_2_WINS: dict[str, str] = {"DecaWave": "4–5", "BeSpoon": "4–6", "Ubisense": "4–6"}

#: The paper's Finding 4 per configuration: the anchor counts at which devices are compatible (reference text).
PAPER_DEVICE_COMPATIBILITY: dict[str, dict[str, str]] = {
    "configuration-1": {"DecaWave–BeSpoon": "6–12", "Ubisense–others": "none"},
    "configuration-2": {"DecaWave–BeSpoon": "4–12", "Ubisense–others": "4–9"},
}

#: The paper's Finding 3 per device: configuration 2 with 4 anchors is compatible up to this N (reference).
PAPER_FLAT_UP_TO: dict[str, int] = {"DecaWave": 10, "BeSpoon": 11, "Ubisense": 11}


#: The paper's example of Finding 2: a mean error of about this much [m] needs this many anchors.
PAPER_EXAMPLE_MEAN_ERROR = 0.30
PAPER_EXAMPLE_ANCHORS = 7


def is_paper_case_study(scenario: Scenario) -> bool:
    """Whether a scenario is the paper's Section V study: named so, or configurations 1 and 2 with the three presets."""
    strategies = {arrangement.strategy for arrangement in scenario.arrangements}
    devices = {device.name for device in scenario.devices}
    return scenario.name == "paper-case-study" or (
        {"configuration-1", "configuration-2"} <= strategies and set(PAPER_DEVICES.values()) <= devices
    )


def count_ranges(counts: Sequence[int]) -> str:
    """Anchor counts as ranges: ``[4, 5, 6, 9]`` → ``"4–6, 9"``; empty → ``"none"``."""
    values = sorted(int(n) for n in counts)
    if not values:
        return "none"
    parts, start = [], values[0]
    for previous, current in zip(values, values[1:] + [None]):
        if current is None or current != previous + 1:
            parts.append(f"{start}" if start == previous else f"{start}–{previous}")
            start = current
    return ", ".join(parts)


def same_count_verdicts(x_rows: pd.DataFrame, y_rows: pd.DataFrame) -> pd.DataFrame:
    """E_n and verdicts of x against y at equal N only (the diagonal of a comparison map).

    Returns
    -------
    pandas.DataFrame
        ``n_anchors``, ``normalized_error`` [-] and ``verdict`` (+1 x better, 0 compatible, −1 y better)
        for every N both have.
    """
    # the three columns compared only: the rows hold every column of the combinations table
    columns = ["n_anchors", "mean_error", "mean_error_expanded_uncertainty"]
    x = by_anchors(x_rows[columns]).set_index("n_anchors")
    y = by_anchors(y_rows[columns]).set_index("n_anchors")
    common = x.index.intersection(y.index)
    x, y = x.loc[common], y.loc[common]
    en, verdicts = comparison_verdicts(x["mean_error"].to_numpy(), x["mean_error_expanded_uncertainty"].to_numpy(),
                                       y["mean_error"].to_numpy(), y["mean_error_expanded_uncertainty"].to_numpy())
    return pd.DataFrame({"n_anchors": common.to_numpy(), "normalized_error": np.diag(en), "verdict": np.diag(verdicts)})


def paper_tables(subset: pd.DataFrame, configurations: Sequence[tuple[str, str, str]],
                 devices: Sequence[tuple[str, str]]) -> pd.DataFrame:
    """Tables IV–V: the paper's F (F_low, F_up) at ε_th = 0.6 m beside this run's [%].

    Parameters
    ----------
    subset : pandas.DataFrame
        Combination rows of one repeats, fusion and solver.
    configurations : sequence of (table number, arrangement, strategy)
        E.g. ``("IV", "configuration-1", "configuration-1")``.
    devices : sequence of (paper's column name, device name)

    Returns
    -------
    pandas.DataFrame
        One row per (table, N, device), N ascending within a table: ``table``, ``arrangement``,
        ``n_anchors``, ``device`` (the paper's name), ``paper_F``, ``paper_F_low``, ``paper_F_up``
        [%] (NaN where the paper prints none) and ``F``, ``F_low``, ``F_up`` [%] of this run.
    """
    label = threshold_label(PAPER_TABLE_THRESHOLD)
    blocks = []
    for number, arrangement, strategy in configurations:
        for paper, device in devices:
            rows = by_anchors(subset[(subset["arrangement"] == arrangement) & (subset["device"] == device)])
            printed = dict(zip(range(FEWEST_ANCHORS, MOST_ANCHORS + 1), PAPER_TABLES[strategy][paper]))
            n = rows["n_anchors"].to_numpy()
            paper_values = np.array([printed.get(int(k), (np.nan,) * 3) for k in n], float).reshape(len(n), 3)
            blocks.append(pd.DataFrame({
                "table": number, "arrangement": arrangement, "n_anchors": n, "device": paper,
                "paper_F": paper_values[:, 0], "paper_F_low": paper_values[:, 1], "paper_F_up": paper_values[:, 2],
                "F": 100 * rows[f"F_{label}"].to_numpy(), "F_low": 100 * rows[f"F_low_{label}"].to_numpy(),
                "F_up": 100 * rows[f"F_up_{label}"].to_numpy(),
                "_device": len(blocks),
            }))
    if not blocks:
        return pd.DataFrame(columns=["table", "arrangement", "n_anchors", "device", "paper_F", "paper_F_low",
                                     "paper_F_up", "F", "F_low", "F_up"])
    data = pd.concat(blocks, ignore_index=True)
    order = {number: i for i, (number, _, _) in enumerate(configurations)}
    data = data.assign(_table=data["table"].map(order)).sort_values(["_table", "n_anchors", "_device"], kind="stable")
    return data.drop(columns=["_table", "_device"]).reset_index(drop=True)


def paper_selection(table: pd.DataFrame, scenario: Scenario) -> tuple[pd.DataFrame, tuple[tuple[str, str, str], ...],
                                                                     tuple[tuple[str, str], ...]] | None:
    """What the side-by-side report reads: the rows of the scenario's first repeats, fusion and solver,
    the (table, arrangement, strategy) of configurations 1 and 2, and (paper name, device) of the presets.

    None when the run lacks configuration 1, configuration 2 or the paper's devices.
    """
    sim = scenario.simulation
    subset = table[(table["repeats"] == sim.repeats[0]) & (table["fusion"] == sim.fusion[0]) & (table["solver"] == sim.solvers[0])]
    names = {}
    for strategy in ("configuration-1", "configuration-2"):
        names[strategy] = next((a.name for a in scenario.arrangements if a.strategy == strategy), None)
    devices = tuple((paper, preset) for paper, preset in PAPER_DEVICES.items() if preset in set(subset["device"]))
    if None in names.values() or not devices:
        return None
    configurations = (("IV", names["configuration-1"], "configuration-1"), ("V", names["configuration-2"], "configuration-2"))
    return subset, configurations, devices
