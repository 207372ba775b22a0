"""A fitted :class:`~anchorplan.calibration._dynamic.MotionFit` as a device file's terms."""

from __future__ import annotations

import numpy as np

from anchorplan.calibration._dynamic import MotionFit
from anchorplan.models._device import DeviceModel, MotionTerms


MAX_CORRELATION_TIME = 3600.0
"""A correlation time [s] written to a device file when ρ₁ ≥ 1 (errors that do not decorrelate within the run)."""


def motion_terms(fit: MotionFit) -> MotionTerms:
    """The fit as the simulator's :class:`~anchorplan.models.MotionTerms`.

    latency clipped at 0 s (the simulator's range); sigma_in_motion as fitted (the
    independent part beyond the static σ); correlation time as fitted (ρ₁ ≥ 1:
    ``MAX_CORRELATION_TIME``). Outliers: the simulator has one outlier process, exponential
    excess of one sign, so the device gets the *dominant* tail (:meth:`MotionFit.dominant_tail`,
    the larger mean excess per range) with its probability, scale, Weibull shape (1 unless
    fitted), sign ('long' for the positive tail, 'short' for the negative one) and burst length
    (the fitted b̂, at least 1; 1 when it is unknown); the other tail's share stays in the fit
    report. A fit with ``outlier_incomplete`` gives the tail's probability in complete epochs
    as ``outlier_probability`` and in epochs lacking a range as
    ``outlier_probability_incomplete``. Bursts need p ≤ b / (b + 1) (both p's); a larger p
    (not a real outlier process) keeps independent ranges.
    """
    tail = fit.dominant_tail()
    p = getattr(fit, f"{tail}_probability").value
    scale = getattr(fit, f"{tail}_scale").value
    tau = fit.correlation_time.value
    burst = getattr(fit, f"{tail}_burst_length").value
    shape = getattr(fit, f"{tail}_shape").value
    p_i = None
    if f"{tail}_probability_incomplete" in fit.by_epochs:
        # the tail's rate split by the epochs' completeness: p in complete epochs, p_i in the others
        split_c, split_i = fit.by_epochs[f"{tail}_probability_complete"].value, fit.by_epochs[f"{tail}_probability_incomplete"].value
        if np.isfinite(split_c) and np.isfinite(split_i):
            p, p_i = split_c, split_i
    burst = (float(burst) if np.isfinite(burst) and burst > 1.0 and max(p, p_i or 0.0) <= burst / (burst + 1.0)
             else 1.0)
    has_size = np.isfinite(scale) and (p > 0 or (p_i or 0.0) > 0)
    return MotionTerms(
        latency=max(float(fit.latency.value), 0.0),
        sigma_in_motion=float(np.nan_to_num(fit.sigma_in_motion.value)),
        outlier_probability=float(min(p, 1.0)) if has_size else 0.0,
        outlier_probability_incomplete=float(min(p_i, 1.0)) if p_i is not None and has_size else None,
        outlier_distribution="exponential",
        outlier_scale=float(scale) if has_size else 0.0,
        outlier_sign="short" if tail == "negative" else "long",
        outlier_burst_length=burst,
        outlier_shape=float(shape) if has_size and np.isfinite(shape) and shape > 0 else 1.0,
        correlation_time=float(min(tau, MAX_CORRELATION_TIME)) if not np.isnan(tau) else 0.0,
    )


def motion_device(fit: MotionFit, device: DeviceModel, name: str, source: str = "") -> DeviceModel:
    """``device`` with the fitted motion terms, and the bias in motion folded into its offset.

    bias_offset ← bias_offset + μ (the residuals' core mean: how much longer, or shorter, than
    the static line the ranges read in motion); accuracy ← √3 × the spread of the anchors'
    core means (the per-pair accuracy term is one offset per anchor and run, uniform on ± A,
    standard deviation A/√3 — what the anchors' means scatter by in motion; kept when the
    fit has fewer than two anchors), with ``accuracy_distribution`` 'uniform'; σ per bin ←
    the independent scatter in motion of that bin (``MotionFit.independent_bins``, at least
    the static σ) and ``motion.sigma_in_motion`` ← 0, because the scatter in motion depends on
    distance (on the DW1000 runs 7.7 cm within 5 m of an anchor, 3.4–3.8 cm beyond 30 m) and
    MotionTerms has one value. The bias scale stays the static calibration's. The fit report
    goes into ``calibration.motion``, the static A and σ into ``static_accuracy`` and
    ``static_sigma`` there.
    """
    data = device.model_dump()
    calibration = dict(device.calibration or {})
    calibration["motion"] = fit.report()
    spread = fit.anchor_spread.value
    calibration["motion"]["static_accuracy"] = float(device.accuracy)
    calibration["motion"]["static_sigma"] = [float(v) for v in device.sigma]
    terms = motion_terms(fit).model_dump()
    sigma = device.sigma
    if fit.independent_bins:
        # The motion scatter depends on distance (larger near the anchors); MotionTerms has one
        # σ_m, so it goes into the device's σ per bin instead and sigma_in_motion is 0.
        sigma = tuple(max(float(v), float(s)) for (_, _, _, v), s in zip(fit.independent_bins, device.sigma))
        terms["sigma_in_motion"] = 0.0
    data.update(
        sigma=sigma,
        accuracy=float(np.sqrt(3.0) * spread) if np.isfinite(spread) else device.accuracy,
        accuracy_distribution="uniform",
        accuracy_samples=None,
        name=name,
        description=(f"{device.description} Motion terms fitted by `anchorplan calibrate --dynamic` to "
                     f"{fit.n_ranges} ranges in motion ({fit.duration:.0f} s).").strip(),
        bias_offset=float(device.bias_offset + fit.mean.value),
        motion=terms,
        source=source or device.source,
        calibration=calibration,
    )
    return DeviceModel.model_validate(data)
