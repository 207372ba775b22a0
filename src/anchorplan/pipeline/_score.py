"""Scoring one outcome: the metrics of a combination from its fused positions (eq. 1–2, F_j).

Pure functions: errors in, numbers out. :func:`score_errors` gives F(ε) with its limits at
every threshold and the error statistics; :func:`geometry_notes` the weak-geometry warnings
of a layout; :func:`combination_row` one row of ``combinations.csv``; :func:`anchor_visibility`
the anchors in line of sight and in range of each tag point in an environment with walls.

A failed localization (NaN fused position: every solve of the tag point failed, or it had
fewer usable ranges than a 3-D solve needs) has error NaN, which the ECDF counts as above
every threshold (error +∞ for F): failures lower F. The error statistics are over the
localized tag points; ``localized_fraction`` (in an environment that is not a plain box) says
how many that is.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from anchorplan.geometry import outside_hull, planarity
from anchorplan.models._device import DeviceModel
from anchorplan.models._scenario import Scenario, Target
from anchorplan.statistics import ecdf, ecdf_limits, error_summary, expanded_uncertainty_of_mean, localization_errors

if TYPE_CHECKING:  # only annotated: importing _evaluate would load the solvers (and scipy.stats) for every reader of results
    from anchorplan.pipeline._evaluate import GroupOutcome

#: Anchors thinner than this [m] (smallest principal std) count as one plane.
COPLANAR_TOLERANCE = 1e-3

#: Coverage factor of the expanded uncertainty of a mean error (U = k·s/√n, k = 2: ≈ 95 %).
COVERAGE_FACTOR = 2.0


def threshold_label(threshold: float) -> str:
    """Column suffix for a threshold [m]: 0.6 → '0.6'."""
    return f"{threshold:g}"


def reported_thresholds(target: Target) -> list[float]:
    """Every threshold [m] at which F is reported: the CDF thresholds and the error thresholds."""
    return sorted(set(target.cdf_thresholds) | set(target.error_thresholds))


def score_errors(errors: np.ndarray, thresholds: list[float], target: Target) -> dict[str, float]:
    """F(ε) with its confidence limits at every threshold, and the error statistics.

    Parameters
    ----------
    errors : (n_tags,) array [m]
        Localization error per tag point (NaN: failed).
    thresholds : list of float [m]
    target : Target
        Gives the confidence-limit rule and level.

    Returns
    -------
    dict
        ``F_<ε>``, ``F_low_<ε>``, ``F_up_<ε>`` [-] per threshold; ``mean_error``, ``std_error``,
        ``median_error``, ``p95_error``, ``max_error`` [m], ``n_points``, ``n_failed``; and
        ``mean_error_expanded_uncertainty`` U = k·s/√n [m] (k = :data:`COVERAGE_FACTOR`).
    """
    fractions = ecdf(errors, np.asarray(thresholds))
    low, up = ecdf_limits(fractions, len(errors), target.confidence_limits, target.confidence)
    row: dict[str, float] = {}
    for t, f, lo, hi in zip(thresholds, fractions, low, up):
        label = threshold_label(t)
        row[f"F_{label}"], row[f"F_low_{label}"], row[f"F_up_{label}"] = float(f), float(lo), float(hi)
    row.update(error_summary(errors))
    row["mean_error_expanded_uncertainty"] = expanded_uncertainty_of_mean(errors, COVERAGE_FACTOR)
    return row


def layout_geometry(anchor_positions: np.ndarray, tag_positions: np.ndarray) -> tuple[float, float]:
    """(planarity [m], share of tag points outside the anchors' convex hull [-]) of a layout."""
    return planarity(anchor_positions), float(outside_hull(anchor_positions, tag_positions).mean())


def geometry_notes(thickness: float, outside: float, beyond_sigma: float, max_modelled_range: float,
                   n_nonconverged: int, n_solves: int) -> list[str]:
    """The warnings of one combination: coplanar anchors, tags outside the hull, ranges beyond
    the device's σ table, solves not converged."""
    notes = []
    if thickness < COPLANAR_TOLERANCE:
        notes.append("anchors coplanar: mirror solutions across their plane")
    if outside > 0:
        notes.append(f"{outside:.0%} of tag points outside the anchors' convex hull")
    if beyond_sigma > 0:
        notes.append(f"{beyond_sigma:.1%} of ranges beyond the σ table ({max_modelled_range:g} m): last σ used")
    if n_nonconverged:
        notes.append(f"{n_nonconverged} of {n_solves} solves not converged")
    return notes


def anchor_visibility(environment, anchor_positions: np.ndarray, tag_positions: np.ndarray,
                      device: DeviceModel) -> tuple[np.ndarray, np.ndarray]:
    """Anchors in line of sight and anchors in range of each tag point.

    Parameters
    ----------
    environment : Environment
        Gives ``path_effects`` (crossings and attenuation per pair).
    anchor_positions : (n_anchors, 3) array [m]
    tag_positions : (n_tags, 3) array [m]
    device : DeviceModel
        Its ``max_range`` [m] and ``link_margin`` [dB] decide which pairs are lost.

    Returns
    -------
    n_los : (n_tags,) int array [-]
        Anchors whose direct path crosses no wall or obstacle.
    n_in_range : (n_tags,) int array [-]
        Anchors that give a range (not lost: distance ≤ max_range, attenuation ≤ link_margin).
    """
    # ranging's kernels import numba: loaded where a run scores, not where a result is only
    # read (a figure writer imports this module for its labels)
    from anchorplan.ranging import ideal_ranges, lost_pairs

    effects = environment.path_effects(anchor_positions, tag_positions)
    lost = lost_pairs(ideal_ranges(anchor_positions, tag_positions), effects.attenuation,
                      device.max_range, device.link_margin)
    return (np.asarray(effects.crossings) == 0).sum(axis=1), (~lost).sum(axis=1)


def combination_row(
    scenario: Scenario,
    parameters: dict[str, Any],
    tag_positions: np.ndarray,
    anchor_positions: np.ndarray,
    device: DeviceModel,
    outcome: GroupOutcome,
    key: tuple[str, str],
    geometry: tuple[float, float] | None = None,
    visibility: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[dict[str, Any], np.ndarray, list[str]]:
    """One row of the combinations table, the per-tag errors and the warnings.

    Parameters
    ----------
    scenario : Scenario
    parameters : dict
        The combination's identifying columns (combination, arrangement, n_anchors, device,
        repeats, fusion, solver), copied first into the row.
    tag_positions : (n_tags, 3) array [m]
    anchor_positions : (n_anchors, 3) array [m]
    device : DeviceModel
        Its σ table's reach is named in the warning about ranges beyond it.
    outcome : GroupOutcome
    key : (fusion, solver)
    geometry : (planarity, outside share), optional
        Precomputed :func:`layout_geometry` (shared by the combinations of one layout).
    visibility : (n_los, n_in_range), optional
        :func:`anchor_visibility` of the layout, in an environment that is not a plain box: the
        row then gains ``localized_fraction`` [-] and the means over tag points of
        ``n_anchors_los`` and ``n_anchors_in_range`` [-].
    """
    thickness, outside = geometry if geometry is not None else layout_geometry(anchor_positions, tag_positions)
    estimated = outcome.positions[key]
    errors = localization_errors(tag_positions, estimated)
    n_anchors, n_repeats = int(parameters["n_anchors"]), int(parameters["repeats"])
    notes = geometry_notes(thickness, outside, outcome.beyond_sigma_fraction, device.max_modelled_range,
                           outcome.n_nonconverged[key], outcome.n_solves[key])
    row = dict(parameters)
    row.update(score_errors(errors, reported_thresholds(scenario.target), scenario.target))
    row["energy"] = scenario.energy.localization_energy(n_anchors, n_repeats)
    row["time"] = scenario.energy.localization_time(n_anchors, n_repeats)
    row["n_solves"] = outcome.n_solves[key]
    row["n_nonconverged"] = outcome.n_nonconverged[key]
    row["anchor_planarity"] = thickness
    row["tags_outside_hull"] = outside
    row["ranges_beyond_sigma_table"] = outcome.beyond_sigma_fraction
    if visibility is not None:
        row["localized_fraction"] = float(np.isfinite(errors).mean())
        row["n_anchors_los"] = float(np.mean(visibility[0]))
        row["n_anchors_in_range"] = float(np.mean(visibility[1]))
    row["warnings"] = "; ".join(notes)
    return row, errors, notes
