"""Moving tags: the track each tag point's repeats follow (speed, update rate, track kind)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from anchorplan.models._types import Frozen, NonNegative, Real


class TagMotion(Frozen):
    """Tags that move while they range: each repeat becomes one epoch along a track.

    Repeat r is the epoch at t_r = r / update_rate [s]. Each tag point's track passes through
    it at constant ``speed`` and is centred on it (the mean of the epochs' true positions is the
    tag point), so the fused error compares the estimates with the true position at each epoch:
    'mean-position' gives |mean_r (p̂_r − p_r)|; with ``repeats: [1]`` that is the single-epoch
    error a moving tag sees ('mean-range' averages the ranges along the track and compares
    the one solve with the tag point, the track's centre). 'straight': along ``heading`` in the x–y plane; 'random-walk': from
    a random heading that turns by N(0, turn²) per epoch (tracks may leave the tag region).
    The device's ``motion`` terms (latency, motion σ, outliers, correlation time) act on it.
    """

    speed: NonNegative = Field(description="Tag speed [m/s], constant along the track.")
    update_rate: Annotated[Real, Field(gt=0.0)] = Field(
        default=10.0, description="Localizations per second [Hz]: epoch r is at t = r / update_rate [s]."
    )
    path: Literal["straight", "random-walk"] = Field(
        default="straight", description="Track kind [-]: a straight line along heading, or a random walk."
    )
    heading: Real = Field(
        default=0.0, description="Direction of straight tracks [deg], in the x–y plane, counter-clockwise from +x."
    )
    turn: NonNegative = Field(
        default=30.0, description="Random walk: standard deviation of the heading change per epoch [deg]."
    )
