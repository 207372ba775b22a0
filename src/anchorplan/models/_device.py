"""Device uncertainty model (paper Fig. 3), extended with an affine range bias."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_serializer, model_validator

from anchorplan.models._types import Name, NonNegative, NonNegativeMetres, PositiveMetres, Real, without_defaults

#: Optional fields left out of a dump while they hold these values (off), so that files written
#: before they existed (and results of runs that do not use them) stay byte-identical.
OFF_VALUES: dict[str, Any] = {
    "max_range": None, "link_margin": None,
    "accuracy_distribution": "uniform", "accuracy_samples": None, "motion": None,
}

#: Motion terms left out of a dump while off (device files written before them stay byte-identical).
MOTION_OFF_VALUES: dict[str, Any] = {"outlier_sign": "long", "outlier_burst_length": 1.0, "outlier_shape": 1.0,
                                     "outlier_probability_incomplete": None}

#: Signs of the outlier excess (``MotionTerms.outlier_sign``), in the kernel's code order.
OUTLIER_SIGNS: tuple[str, ...] = ("long", "short", "both")

#: Ways the per-pair accuracy term is drawn (``DeviceModel.accuracy_distribution``).
ACCURACY_DISTRIBUTIONS: tuple[str, ...] = ("uniform", "normal", "empirical")
#: Distributions of the excess range of an outlier (``MotionTerms.outlier_distribution``).
OUTLIER_DISTRIBUTIONS: tuple[str, ...] = ("exponential", "uniform")


class MotionTerms(BaseModel):
    """Range-error terms of a tag ranging along a path (time series of epochs); each off by default.

    For epoch e at time t_e [s] and anchor k, with true trajectory p(t) [m]:

    * latency L: the range stamped t_e is the distance at t_e − L,
      d_e = ‖p(t_e − L) − a_k‖, so it lags by about radial speed × L;
    * motion scatter: the Gaussian σ of the device grows to
      σ_e = sqrt(σ(d)² + σ_m² + (σ_v · v_e)²), σ_m = ``sigma_in_motion`` counted only while the
      tag moves (speed v_e > ``stationary_speed``), σ_v = ``sigma_per_speed``;
    * serial correlation: each anchor–tag error is AR(1) along the epochs,
      w_e = ρ_e w_(e−1) + sqrt(1 − ρ_e²) z_e with ρ_e = exp(−(t_e − t_(e−1)) / τ), which keeps
      the marginal σ (τ = ``correlation_time``; 0: independent epochs);
    * outliers: with probability p per range an excess is added, exponential of mean
      ``outlier_scale`` (late multipath arrivals) or uniform over [0, ``outlier_scale``]; long
      (+, default), short (−: stale or corrupt records) or either with equal odds
      (``outlier_sign``). With ``outlier_burst_length`` b > 1 epochs the outliers of each anchor
      come in bursts: a two-state Markov chain along the epochs, on → on with probability
      1 − 1/b (bursts of geometric length, mean b), off → on with q = p / (b (1 − p)), so the
      stationary share of outliers stays p; the first epoch is on with probability p. With
      ``outlier_probability_incomplete`` p_i and the epochs that lack another anchor's range
      known (along a measured run: ``validate``) the outliers are tied to them: independent with
      p in complete epochs, and the chain above, with p_i and q_i = p_i / (b (1 − p_i)), through
      each stretch of incomplete epochs, started at share p_i and ending with the stretch (on
      the DW1000 runs a range is 30–100 × likelier an outlier in such an epoch, and 113 of 139
      bursts lie within one stretch).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    latency: NonNegative = Field(
        default=0.0, description="Range latency L [s]: the range stamped t is the distance at t − L."
    )
    sigma_in_motion: NonNegativeMetres = Field(
        default=0.0, description="σ_m [m] added in quadrature to the device σ while the tag moves."
    )
    sigma_per_speed: NonNegative = Field(
        default=0.0, description="σ_v [m per m/s]: σ_v × speed [m] added in quadrature to the device σ."
    )
    stationary_speed: NonNegative = Field(
        default=0.05, description="Speed [m/s] at or below which the tag counts as still (no sigma_in_motion)."
    )
    outlier_probability: NonNegative = Field(
        default=0.0, le=1.0, description="Probability p [-] that a range is an outlier (gains a positive excess)."
    )
    outlier_probability_incomplete: float | None = Field(
        default=None, ge=0.0, le=1.0,
        description="Probability p_i [-] that a range is an outlier in an epoch that lacks another anchor's range "
        "(where the caller says which epochs those are: validate, along a measured run); outlier_probability is then "
        "the probability in complete epochs; none: outlier_probability in every epoch.",
    )
    outlier_distribution: Literal["exponential", "uniform"] = Field(
        default="exponential",
        description="Outlier excess [m]: 'exponential' of mean outlier_scale (late multipath "
        "arrivals) or 'uniform' over [0, outlier_scale].",
    )
    outlier_scale: NonNegativeMetres = Field(
        default=0.0, description="Outlier scale s [m] of the excess: mean (exponential; Weibull scale with "
        "outlier_shape ≠ 1) or upper bound (uniform)."
    )
    outlier_shape: float = Field(
        default=1.0, gt=0.0,
        description="Weibull shape k [-] of an 'exponential' outlier excess: X = s (−ln(1 − u))^(1/k), survival "
        "exp(−(x/s)^k), mean s Γ(1 + 1/k) [m]; 1: exponential of mean s; k > 1: a mode at s ((k − 1)/k)^(1/k), "
        "fewer small excesses.",
    )
    outlier_sign: Literal["long", "short", "both"] = Field(
        default="long",
        description="Sign of the outlier excess: 'long' ranges (+), 'short' ranges (−) or 'both' (each sign with odds 1/2).",
    )
    outlier_burst_length: float = Field(
        default=1.0, ge=1.0,
        description="Mean burst length b [epochs] of one anchor's outliers; 1: independent ranges, > 1: a Markov "
        "on/off chain along the epochs with the same stationary share p.",
    )
    correlation_time: NonNegative = Field(
        default=0.0,
        description="AR(1) correlation time τ [s] of each anchor–tag error along time; ρ = exp(−Δt/τ) "
        "between epochs Δt [s] apart; 0: independent epochs.",
    )

    @model_serializer(mode="wrap")
    def _dump_without_off_terms(self, handler: Any) -> Any:
        return without_defaults(handler(self), MOTION_OFF_VALUES)

    @model_validator(mode="after")
    def _outliers_have_a_size(self) -> "MotionTerms":
        if self.outlier_probability > 0.0 and self.outlier_scale <= 0.0:
            raise ValueError("outlier_probability > 0 needs outlier_scale > 0 m")
        b = self.outlier_burst_length
        if b > 1.0 and self.outlier_probability > b / (b + 1.0):
            # off → on would need q = p / (b (1 − p)) > 1
            raise ValueError(f"outlier_probability ≤ b / (b + 1) = {b / (b + 1.0):.4g} with outlier_burst_length b = {b:g}")
        p_i = self.outlier_probability_incomplete
        if p_i is not None:
            if p_i > 0.0 and self.outlier_scale <= 0.0:
                raise ValueError("outlier_probability_incomplete > 0 needs outlier_scale > 0 m")
            if b > 1.0 and p_i > b / (b + 1.0):
                raise ValueError(f"outlier_probability_incomplete ≤ b / (b + 1) = {b / (b + 1.0):.4g} with outlier_burst_length b = {b:g}")
        return self


class DeviceModel(BaseModel):
    """Ranging uncertainty of one UWB device (anchor–tag pair), after paper Fig. 3.

    A perturbed range is built in three steps from the ideal range ``r_ideal``:

    1. systematic bias ``r_ideal + bias_offset + bias_scale * r_ideal`` (zero for presets);
    2. accuracy: ``r_bias`` drawn uniformly within ``± accuracy`` around it;
    3. repeatability: ``r_pert`` drawn from a Gaussian of mean ``r_bias`` and standard
       deviation ``sigma(r_ideal)``, piecewise constant over ``sigma_bin_edges``.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    name: Name = Field(description="Device identifier (≤ 64 characters, no '/'), e.g. 'decawave-trek1000'.")
    description: str = Field(default="", description="Free text: what device, which conditions.")
    accuracy: NonNegativeMetres = Field(
        description="Accuracy A [m]: half-width of the uniform draw of r_bias around the ideal range."
    )
    sigma_bin_edges: tuple[NonNegativeMetres, ...] = Field(
        description="Distance bin edges [m], increasing, starting at 0; n_bins + 1 values."
    )
    sigma: tuple[NonNegativeMetres, ...] = Field(
        description="Repeatability σ [m] per distance bin; n_bins values. Beyond the last edge "
        "the last σ is used and the run reports a warning."
    )
    bias_offset: Real = Field(default=0.0, description="Affine bias offset [m] added to every range.")
    bias_scale: Real = Field(
        default=0.0,
        description="Affine bias scale [-]: ranges gain bias_scale × r_ideal [m]; > −1, or biased "
        "ranges would shrink with distance and turn negative.",
    )
    max_range: PositiveMetres | None = Field(
        default=None,
        description="Maximum range [m]: a pair farther apart than this gives no range (lost); none: no limit.",
    )
    link_margin: NonNegative | None = Field(
        default=None,
        description="Link margin [dB]: a pair whose walls and obstacles attenuate the direct path by more than "
        "this gives no range (lost); none: no limit.",
    )
    accuracy_distribution: Literal["uniform", "normal", "empirical"] = Field(
        default="uniform",
        description="Distribution [-] of the accuracy term around the biased range: 'uniform' on ± A "
        "(the paper's); 'normal' with σ = A/√3 [m] (the uniform's variance); 'empirical': resampled "
        "from accuracy_samples [m] (A then unused).",
    )
    accuracy_samples: tuple[Real, ...] | None = Field(
        default=None,
        description="Accuracy-term samples [m] for 'empirical': the calibration points' mean errors "
        "from the bias line (written by `anchorplan calibrate`).",
    )
    motion: MotionTerms | None = Field(
        default=None,
        description="Terms of a moving tag (latency [s], motion σ [m], outliers, correlation time [s]); "
        "used for time series (dynamic validation, scenarios with `motion:`). None: none.",
    )
    source: str = Field(default="", description="Where the numbers come from (citation, file, fit).")
    calibration: dict[str, Any] | None = Field(
        default=None,
        description="Fit report written by `anchorplan calibrate`: confidence intervals [m], "
        "sample counts, outliers dropped. Informative only; the simulator ignores it.",
    )

    @field_validator("bias_scale")
    @classmethod
    def _ranges_grow(cls, scale: float) -> float:
        if scale <= -1.0:
            raise ValueError(
                f"must be > -1: with {scale:g} the biased range (1 + bias_scale)·r + bias_offset "
                "shrinks as the distance r grows, and is negative for every distance beyond the offset"
            )
        return scale

    @model_validator(mode="after")
    def _check_bins(self) -> "DeviceModel":
        edges, sigma = self.sigma_bin_edges, self.sigma
        if len(edges) != len(sigma) + 1:
            raise ValueError(
                f"sigma_bin_edges has {len(edges)} values and sigma {len(sigma)}: "
                "edges must have exactly one value more than sigma"
            )
        if edges[0] != 0.0:
            raise ValueError(f"sigma_bin_edges must start at 0 m, got {edges[0]}")
        if any(b <= a for a, b in zip(edges, edges[1:])):
            raise ValueError(f"sigma_bin_edges must increase strictly, got {list(edges)}")
        if self.accuracy_distribution == "empirical" and not self.accuracy_samples:
            raise ValueError("accuracy_distribution 'empirical' needs accuracy_samples (at least one value [m])")
        return self

    @model_serializer(mode="wrap")
    def _dump_without_off_terms(self, handler: Any) -> Any:
        return without_defaults(handler(self), OFF_VALUES)

    @property
    def has_range_limits(self) -> bool:
        """Whether some pairs may be lost (a maximum range or a link margin is set)."""
        return self.max_range is not None or self.link_margin is not None

    @property
    def max_modelled_range(self) -> float:
        """Last bin edge [m]: ranges beyond it reuse the last σ."""
        return float(self.sigma_bin_edges[-1])

    def sigma_at(self, distance: np.ndarray) -> np.ndarray:
        """Repeatability σ [m] at each ideal range ``distance`` [m] (any shape)."""
        edges = np.asarray(self.sigma_bin_edges)
        index = np.clip(np.searchsorted(edges, distance, side="right") - 1, 0, len(self.sigma) - 1)
        return np.asarray(self.sigma)[index]

    def biased(self, distance: np.ndarray) -> np.ndarray:
        """Range [m] after the systematic affine bias, before the random terms."""
        return distance + self.bias_offset + self.bias_scale * distance


def load_device_file(path: str | Path, condition: str | None = None) -> DeviceModel:
    """Load a device YAML file (the format `anchorplan calibrate` writes).

    The file is either one device (the fields of :class:`DeviceModel`) or, for a calibration
    fitted per propagation condition, ``{"conditions": {"LOS": {...}, "NLOS": {...}}}``; then
    ``condition`` picks one (required when there are several).
    """
    from anchorplan._errors import InputError
    from anchorplan.models._loading import read_yaml, validate_model

    data = read_yaml(path)
    if isinstance(data, dict) and "conditions" in data:
        conditions = data["conditions"]
        if not isinstance(conditions, dict) or not conditions:
            raise InputError("conditions", None, "must map condition names to devices", str(path))
        if condition is None:
            if len(conditions) > 1:
                raise InputError(
                    "condition", None,
                    f"the file holds several conditions ({', '.join(map(str, conditions))}); name one",
                    str(path),
                )
            condition = next(iter(conditions))
        if condition not in conditions:
            raise InputError(
                "condition", condition,
                f"not in the file; valid conditions are: {', '.join(map(str, conditions))}",
                str(path),
            )
        return validate_model(DeviceModel, conditions[condition], f"{path} [{condition}]")
    if condition is not None:
        raise InputError("condition", condition, "the file holds a single device, no conditions", str(path))
    return validate_model(DeviceModel, data, str(path))


class DeviceFile(BaseModel):
    """A device described in a YAML file of one's own (e.g. written by `anchorplan calibrate`)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    file: str = Field(description="Path of the device YAML; relative paths start at the referring file's folder.")
    condition: str | None = Field(default=None, description="Condition to use when the file holds several (e.g. LOS).")


def resolve_device(spec: Any, base_dir: str | Path = ".") -> Any:
    """A device model from a preset name, a ``{file, condition}`` mapping, or as given.

    Inline mappings and :class:`DeviceModel` objects are returned unchanged for pydantic to
    validate. Raises :class:`~anchorplan.InputError` for an unknown preset or a bad file.
    """
    from anchorplan.models._loading import validate_model
    from anchorplan.models._presets import get_device_preset

    if isinstance(spec, str):
        return get_device_preset(spec)
    if isinstance(spec, dict) and "file" in spec:
        reference = validate_model(DeviceFile, spec)
        path = Path(reference.file)
        return load_device_file(path if path.is_absolute() else Path(base_dir) / path, reference.condition)
    return spec
