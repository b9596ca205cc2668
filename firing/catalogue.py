"""Gun catalogue: frozen, sourced gun and recoil-mechanism parameters (files in ``firing/guns``).

Values are estimates unless a source is named; every file entry says which. Directions: the
recoil force is positive rearward along the bore (it pushes the vehicle backwards along the bore).
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from scenarios.core.parameters import FrozenParams, ParameterError, Range, check_ranges, load_sourced_yaml

GUN_DIR = Path(__file__).resolve().parent / "guns"

#: Plausibility ranges of a vehicle-mounted gun (a value outside is a unit or typing error), with sources.
GUN_RANGES: dict[str, Range] = {
    "calibre_m": (0.005, 0.2, "small arms (5.56 mm) to the 155 mm howitzers mounted on wheeled vehicles"),
    "rate_of_fire_rounds_per_min": (1.0, 10_000.0, "hand-loaded 105 mm about 8 a minute, the Mk44 100-200 "
                                    "(DESIGN.md section 5), rotary cannons about 6 000"),
    "recoiling_mass_kg": (1.0, 5_000.0, "the M68's recoiling parts weigh 1 128 kg (DESIGN.md section 5)"),
    "recoil_stroke_m": (0.005, 1.5, "the M68's stroke is 305 mm (DESIGN.md section 5); howitzers about 1 m"),
    "projectile_mass_kg": (0.001, 60.0, "a 155 mm shell weighs about 45 kg"),
    "charge_mass_kg": (0.0005, 30.0, "a 155 mm top charge weighs about 15 kg"),
    "muzzle_velocity_m_s": (100.0, 2_000.0, "mortars from about 100 m/s to APFSDS at about 1 800 m/s"),
    "propellant_gas_velocity_m_s": (100.0, 3_000.0, "about 1.3 times the muzzle velocity (firing/guns)"),
    "pulse_duration_s": (1.0e-4, 0.5, "the 105 mm trunnion pull lasts about 40 ms (DESIGN.md section 5)"),
    "pulse_rise_time_s": (0.0, 0.25, "at most half the longest pulse"),
}


class RecoilMechanismParams(FrozenParams):
    """Hydraulic recoil brake, recuperator, counter-recoil buffer, stops and the gas-force shape.

    The brake's throttling is designed (as recoil brakes are) for the ideal motion of the nominal
    round: constant total resistance over ``brake_design_stroke_m`` from the free-recoil velocity,
    so the orifice coefficient follows from the other values (see :mod:`firing.recoil`).
    """

    in_bore_time_s: float = Field(gt=0, le=0.05)
    after_effect_time_constant_s: float = Field(gt=0, le=0.05)
    brake_design_stroke_m: float = Field(gt=0)
    brake_bleed_velocity_m_s: float = Field(gt=0)
    counter_recoil_brake_n_s2_per_m2: float = Field(gt=0)
    buffer_length_m: float = Field(gt=0)
    buffer_damping_n_s_per_m: float = Field(gt=0)
    recuperator_preload_n: float = Field(gt=0)
    recuperator_stiffness_n_per_m: float = Field(ge=0)
    stop_stiffness_n_per_m: float = Field(gt=0)
    stop_damping_n_s_per_m: float = Field(ge=0)


class GunParams(FrozenParams):
    """One gun: ballistics, recoiling parts, rate of fire and the transmitted-pulse estimate."""

    name: str
    calibre_m: float = Field(gt=0)
    automatic: bool
    rate_of_fire_rounds_per_min: float = Field(gt=0)
    recoiling_mass_kg: float = Field(gt=0)
    recoil_stroke_m: float = Field(gt=0)
    projectile_mass_kg: float = Field(gt=0)
    charge_mass_kg: float = Field(gt=0)
    muzzle_velocity_m_s: float = Field(gt=0)
    propellant_gas_velocity_m_s: float = Field(gt=0)
    muzzle_brake_impulse_fraction: float = Field(ge=0, lt=1)
    pulse_shape: Literal["half_sine", "trapezoid"]
    pulse_duration_s: float = Field(gt=0)
    pulse_rise_time_s: float = Field(ge=0)
    mechanism: RecoilMechanismParams

    @model_validator(mode="after")
    def _check(self) -> GunParams:
        check_ranges(self, GUN_RANGES)
        if self.pulse_shape == "trapezoid" and not 0.0 < self.pulse_rise_time_s <= 0.5 * self.pulse_duration_s:
            raise ValueError("pulse_rise_time_s: must be in (0, pulse_duration_s/2] for a trapezoid")
        if self.mechanism.brake_design_stroke_m > self.recoil_stroke_m:
            raise ValueError("mechanism.brake_design_stroke_m: must not exceed recoil_stroke_m")
        if self.mechanism.buffer_length_m >= self.recoil_stroke_m:
            raise ValueError("mechanism.buffer_length_m: must be shorter than recoil_stroke_m")
        resistance = (
            0.5 * self.recoiling_mass_kg * self.free_recoil_velocity_m_s**2 / self.mechanism.brake_design_stroke_m
        )
        spring_end = (
            self.mechanism.recuperator_preload_n
            + self.mechanism.recuperator_stiffness_n_per_m * self.mechanism.brake_design_stroke_m
        )
        if spring_end >= resistance:
            raise ValueError("mechanism: recuperator force exceeds the design recoil resistance (no brake force left)")
        return self

    @property
    def free_recoil_impulse_ns(self) -> float:
        """Free-recoil impulse ``m_p*v_0 + m_c*v_gas`` (N*s): projectile plus propellant-gas momentum."""
        return (
            self.projectile_mass_kg * self.muzzle_velocity_m_s + self.charge_mass_kg * self.propellant_gas_velocity_m_s
        )

    @property
    def in_bore_impulse_ns(self) -> float:
        """Impulse until shot exit, ``(m_p + m_c/2)*v_0`` (N*s; Lagrange: half the charge moves with the shot)."""
        return (self.projectile_mass_kg + 0.5 * self.charge_mass_kg) * self.muzzle_velocity_m_s

    @property
    def muzzle_brake_impulse_ns(self) -> float:
        """Impulse the muzzle brake takes from the after-effect (N*s)."""
        return self.muzzle_brake_impulse_fraction * self.free_recoil_impulse_ns

    @property
    def transmitted_impulse_ns(self) -> float:
        """Impulse the trunnion passes to the vehicle per round (N*s): free recoil minus brake share."""
        return self.free_recoil_impulse_ns - self.muzzle_brake_impulse_ns

    @property
    def free_recoil_velocity_m_s(self) -> float:
        """Velocity the recoiling parts would reach without a recoil mechanism (m/s)."""
        return self.transmitted_impulse_ns / self.recoiling_mass_kg

    @property
    def round_interval_s(self) -> float:
        """Time between rounds at the rate of fire (s)."""
        return 60.0 / self.rate_of_fire_rounds_per_min


def list_guns() -> list[str]:
    """Names of the guns in ``firing/guns``."""
    return sorted(p.stem for p in GUN_DIR.glob("*.yaml"))


def load_gun_with_sources(name: str) -> tuple[GunParams, dict[str, str]]:
    """Load gun ``name``: (frozen parameters, source of every value)."""
    known = list_guns()
    if name not in known:
        close = difflib.get_close_matches(name, known, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParameterError(f"gun {name!r}: unknown{hint}; available: {', '.join(known)}")
    return load_sourced_yaml(GUN_DIR / f"{name}.yaml", GunParams)


def load_gun(name: str) -> GunParams:
    """Load gun ``name`` as frozen :class:`GunParams`; errors are :class:`ParameterError`."""
    return load_gun_with_sources(name)[0]
