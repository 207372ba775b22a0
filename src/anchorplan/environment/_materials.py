"""Materials a straight anchor–tag path may cross, and the documented default table.

A crossing adds to the range ``bias + bias_per_metre · L`` [m] and to its repeatability σ in
quadrature, and attenuates the direct path by ``attenuation + attenuation_per_metre · L`` [dB],
``L`` [m] being the length of the path inside the material.

Dielectric walls (ITU-R P.2040-3, Sec. 2.1.4, Table 3): the relative permittivity is
``ε_r = a · f^b`` and the conductivity ``σ_c = c · f^d`` [S/m] at ``f`` [GHz]. A pulse through
a slab of ε_r travels ``√ε_r`` times slower, so the range grows by ``(√ε_r − 1) · L``; the
field decays by ``A = 1636 · σ_c / √ε_r`` [dB/m] (P.2040 eq. 27, low-loss approximation).
Obstacles the direct path cannot pass (metal) and furniture are given by what a ranging device
measured behind them: the UTIL dataset (utiasDSL/util-uwb-dataset, DWM1000 modules, static
obstacle tests) reports a mean range error of ≈ +19 cm with σ ≈ 14 cm behind a wooden shelf and
≈ +38 cm with σ ≈ 35 cm behind a metal plate.
"""

from __future__ import annotations

import math
from types import MappingProxyType

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator

from anchorplan.models._device import DeviceModel
from anchorplan.models._types import Name, NonNegative, Real

#: Centre frequency of the defaults [GHz]: DW1000 / DWM1000 channel 5 (6489.6 MHz).
UWB_FREQUENCY_GHZ = 6.4896
#: P.2040 eq. 27: attenuation rate [dB/m] = ATTENUATION_CONSTANT · σ_c [S/m] / √ε_r.
ATTENUATION_CONSTANT = 1636.0


class Material(BaseModel):
    """What one crossing of a material does to a range.

    A path crossing the material with length ``L`` [m] inside it gains a range bias
    ``bias + bias_per_metre · L`` [m], an extra repeatability ``sigma`` [m] (added in
    quadrature) and an attenuation ``attenuation + attenuation_per_metre · L`` [dB].
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    name: Name = Field(description="Material name used by walls and obstacles (≤ 64 characters).")
    bias: Real = Field(default=0.0, description="Range bias added per crossing [m].")
    sigma: NonNegative = Field(default=0.0, description="Repeatability σ added per crossing, in quadrature [m].")
    attenuation: NonNegative = Field(default=0.0, description="Attenuation per crossing [dB].")
    bias_per_metre: Real = Field(
        default=0.0, description="Range bias per metre of material on the path [m/m]; √ε_r − 1 for a dielectric."
    )
    attenuation_per_metre: NonNegative = Field(default=0.0, description="Attenuation per metre of material on the path [dB/m].")
    device: DeviceModel | None = Field(
        default=None,
        description="A calibrated NLOS condition standing in ({file: device.yaml, condition: nlos}, a preset "
        "name, or inline): pairs crossing this material draw their ranges from it instead of the "
        "scenario's device.",
    )
    source: str = Field(default="", description="Where the numbers come from (citation, measurement).")

    @field_validator("device", mode="before")
    @classmethod
    def _resolve_device(cls, device: object, info: ValidationInfo) -> object:
        from anchorplan._errors import InputError, UnknownNameError
        from anchorplan.models._device import resolve_device

        if device is None:
            return None
        try:
            return resolve_device(device, (info.context or {}).get("base_dir", "."))
        except InputError as exc:
            # pydantic puts the field path (site.materials.<name>.device) in front
            raise ValueError(exc.reason if isinstance(exc, UnknownNameError) else exc.message) from None


def dielectric(name: str, a: float, c: float, d: float, b: float = 0.0, frequency: float = UWB_FREQUENCY_GHZ,
               source: str = "") -> Material:
    """A dielectric wall material from its ITU-R P.2040 Table 3 coefficients.

    Parameters
    ----------
    a, b : float
        ``ε_r = a · f^b`` [-].
    c, d : float
        ``σ_c = c · f^d`` [S/m].
    frequency : float
        Carrier frequency ``f`` [GHz].

    Returns
    -------
    Material
        ``bias_per_metre = √ε_r − 1`` [m/m], ``attenuation_per_metre = 1636 · σ_c / √ε_r`` [dB/m].
    """
    permittivity = a * frequency**b
    conductivity = c * frequency**d
    return Material(
        name=name,
        bias_per_metre=math.sqrt(permittivity) - 1.0,
        attenuation_per_metre=ATTENUATION_CONSTANT * conductivity / math.sqrt(permittivity),
        source=source or f"ITU-R P.2040-3 Table 3 (a={a}, b={b}, c={c}, d={d}) at {frequency} GHz",
    )


def _partition() -> Material:
    # A stud partition is two 12.5 mm plasterboard sheets on an air cavity: the material is only
    # 25 mm of the wall's thickness, so its effect is a per-crossing one.
    board = dielectric("plasterboard", a=2.73, c=0.0085, d=0.9395)
    skin = 2 * 0.0125
    return Material(
        name="partition",
        bias=board.bias_per_metre * skin,
        attenuation=board.attenuation_per_metre * skin,
        source="two 12.5 mm sheets of ITU-R P.2040-3 plasterboard on an air cavity, whatever the wall's thickness",
    )


def _defaults() -> dict[str, Material]:
    table = [
        dielectric("concrete", a=5.24, c=0.0462, d=0.7822),
        dielectric("brick", a=3.91, c=0.0238, d=0.16),
        dielectric("plasterboard", a=2.73, c=0.0085, d=0.9395),
        dielectric("wood", a=1.99, c=0.0047, d=1.0718),
        dielectric("glass", a=6.31, c=0.0036, d=1.3394),
        _partition(),
        Material(
            name="wooden-shelf", bias=0.19, sigma=0.14,
            source="UTIL dataset (utiasDSL/util-uwb-dataset), DWM1000, static test behind a wooden shelf",
        ),
        Material(
            name="metal", bias=0.38, sigma=0.35,
            source="UTIL dataset (utiasDSL/util-uwb-dataset), DWM1000, static test behind a metal plate; "
            "the ranges were still measured there, so no attenuation is assumed",
        ),
    ]
    return {material.name: material for material in table}


#: The default materials by name; a site's ``materials:`` adds to them or replaces them by name.
DEFAULT_MATERIALS: MappingProxyType[str, Material] = MappingProxyType(_defaults())
