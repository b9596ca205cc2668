"""Configuration of the position-tracking cascade: Table 3 gains, units, limits, compensation.

The paper gives the gains of Table 3 without units or PID form. This project reads
them (MODEL_NOTES C1-C3) as Simulink "ideal" PID blocks, u = P (e + I int(e) + D de/dt),
with every angle in radians, the derivative taken on the measurement, and the outer
loop's output a road-wheel-equivalent angle that the nominal steering ratio turns
into the column-angle reference of the inner loop.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field

from scenarios.core.parameters import FrozenParams, ParameterError, load_sourced_yaml
from steering.control import CascadeNumeric
from steering.parameters import PRESET_DIR, SteeringParams


class PidGains(FrozenParams):
    """Ideal-form PID gains: u = P (e + I int(e) dt + D de/dt)."""

    p: float = Field(ge=0.0)
    i_per_s: float = Field(ge=0.0)
    d_s: float = Field(ge=0.0)


class FrictionCompensation(FrozenParams):
    """Karnopp friction model at the column used for compensation (eqs. 17-19)."""

    static_nm: float = Field(ge=0.0)
    coulomb_nm: float = Field(ge=0.0)
    viscous_nm_s_per_rad: float = Field(ge=0.0)
    stick_rate_rad_s: float = Field(gt=0.0)
    voltage_limit_v: float = Field(gt=0.0)


class TrackingConfig(FrozenParams):
    """One cascade preset (``steering/presets/control_*.yaml``)."""

    sample_time_s: float = Field(gt=0.0, le=0.1)
    inner: PidGains
    outer: PidGains
    derivative_filter_s: float = Field(gt=0.0, le=1.0)
    derivative_on_measurement: bool
    column_reference_limit_rad: float = Field(gt=0.0)
    #: where the compensation enters (control.py): ``inside_clamp`` adds it to the PID output before the
    #: one clamp, which the inner anti-windup sees; ``after_pid_clamp`` adds it after the PID's clamp
    friction_compensation_entry: Literal["inside_clamp", "after_pid_clamp"]
    friction_compensation: FrictionCompensation | None = None

    def numeric(self, plant: SteeringParams, compensate: bool | None = None) -> CascadeNumeric:
        """Compiled settings for ``plant`` (its supply voltage, motor constants, steering ratio).

        ``compensate`` switches the Karnopp compensation on or off (default: on when the
        preset has a ``friction_compensation`` block).
        """
        use_fc = self.friction_compensation is not None if compensate is None else compensate
        if use_fc and self.friction_compensation is None:
            raise ParameterError("friction_compensation: required when compensation is switched on")
        fc = self.friction_compensation or FrictionCompensation(
            static_nm=0.0, coulomb_nm=0.0, viscous_nm_s_per_rad=0.0, stick_rate_rad_s=1.0, voltage_limit_v=1.0
        )
        dom = 1.0 if self.derivative_on_measurement else 0.0
        return CascadeNumeric(
            sample_time_s=self.sample_time_s,
            outer_error_unit_per_rad=1.0,
            outer_output_column_rad_per_unit=plant.overall_steering_ratio,
            inner_error_unit_per_rad=1.0,
            outer_kp=self.outer.p,
            outer_ki=self.outer.p * self.outer.i_per_s,
            outer_kd=self.outer.p * self.outer.d_s,
            inner_kp=self.inner.p,
            inner_ki=self.inner.p * self.inner.i_per_s,
            inner_kd=self.inner.p * self.inner.d_s,
            derivative_filter_s=self.derivative_filter_s,
            outer_derivative_on_measurement=dom,
            inner_derivative_on_measurement=dom,
            voltage_limit_v=plant.supply_voltage_v,
            column_reference_limit_rad=self.column_reference_limit_rad,
            compensation_enabled=1.0 if use_fc else 0.0,
            comp_static_nm=fc.static_nm,
            comp_coulomb_nm=fc.coulomb_nm,
            comp_viscous_nm_s_per_rad=fc.viscous_nm_s_per_rad,
            comp_stick_rate_rad_s=fc.stick_rate_rad_s,
            comp_voltage_limit_v=fc.voltage_limit_v,
            motor_volts_per_nm=plant.armature_resistance_ohm
            / (plant.torque_constant_nm_per_a * plant.motor_gear_ratio),
            motor_back_emf_v_s_per_rad=plant.back_emf_constant_v_s_per_rad * plant.motor_gear_ratio,
            compensation_inside_clamp=1.0 if self.friction_compensation_entry == "inside_clamp" else 0.0,
        )


def list_control_presets() -> list[str]:
    """Names of the bundled cascade presets (``control_*.yaml``)."""
    return sorted(p.stem.removeprefix("control_") for p in PRESET_DIR.glob("control_*.yaml"))


def load_control_preset(name: str) -> tuple[TrackingConfig, dict[str, str]]:
    """Load a cascade preset by name (``sils``, ``hils``, ``hils_table3``, ``sized``)."""
    path = Path(PRESET_DIR) / f"control_{name}.yaml"
    if not path.is_file():
        raise ParameterError(f"control preset {name!r} not found (available: {', '.join(list_control_presets())})")
    return load_sourced_yaml(path, TrackingConfig)
