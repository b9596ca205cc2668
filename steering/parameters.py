"""Parameters of the Pitman arm steering plant and of the emulated rig.

Values live in ``steering/presets/*.yaml`` with the source of every number
(paper Table 1 / section 2.2, DESIGN.md plausibility anchors, or "assumed: ...").
The pydantic models here only define names, SI units and admissible ranges; they
hold no defaults, so a preset that forgets a value fails loudly.

:meth:`SteeringParams.numeric` packs the validated values into
:class:`PlantNumeric`, a flat NamedTuple of floats that the compiled dynamics take.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

from pydantic import Field, model_validator

from scenarios.core.parameters import (
    FrozenParams,
    ParameterError,
    Range,
    check_ranges,
    load_sourced_yaml,
    validate_model,
)

PRESET_DIR = Path(__file__).with_name("presets")

Positive = Field(gt=0.0)
NonNegative = Field(ge=0.0)
Efficiency = Field(gt=0.0, le=1.0)


_PAPER = "paper Table 1 / DESIGN.md section 3"
_FRICTION = "a friction force or torque up to the paper's whole link friction scaled by 10^4"
_SMOOTHING = "a numerical smoothing width of the friction sign, far below the motion it smooths"

#: Plausibility ranges of a Pitman arm steering (a value outside is a unit or typing error); the source
#: is the paper's value (Table 1, section 2.2) or DESIGN.md section 3's anchors, with the spread of
#: steering hardware from cars to heavy trucks around it.
STEERING_RANGES: dict[str, Range] = {
    "armature_resistance_ohm": (0.005, 10.0, f"0.1 ohm in {_PAPER}; steering motors 0.02-2 ohm"),
    "armature_inductance_h": (1.0e-6, 0.1, f"0.1 mH in {_PAPER}"),
    "back_emf_constant_v_s_per_rad": (0.005, 1.0, "K_b = 0.0533 V s/rad (paper); published rigs 0.03-0.05"),
    "torque_constant_nm_per_a": (0.005, 1.0, "K_t = K_b = 0.0533 N m/A in SI; published rigs 0.03-0.05 N m/A "
                                 "(DESIGN.md section 3)"),
    "motor_gear_ratio": (1.0, 100.0, "16/3 (paper) and 49/3 on other rigs (DESIGN.md section 3)"),
    "motor_inertia_kgm2": (1.0e-6, 0.1, "4e-4 to 6e-3 kg m^2 on published rigs (DESIGN.md section 3)"),
    "motor_damping_nm_s_per_rad": (0.0, 10.0, "1e-4 N m s/rad assumed for the paper's motor"),
    "supply_voltage_v": (6.0, 1000.0, "12/24 V vehicle networks (the paper's 24 V) to hybrid 600-800 V buses"),
    "mesh_stiffness_nm_per_rad": (10.0, 1.0e8, "20 kN m/rad assumed for the paper's motor gear"),
    "mesh_damping_nm_s_per_rad": (0.0, 1.0e4, "2 N m s/rad assumed for the paper's motor gear"),
    "steering_wheel_inertia_kgm2": (1.0e-3, 1.0, f"0.035 kg m^2 in {_PAPER}"),
    "steering_wheel_damping_nm_s_per_rad": (0.0, 100.0, f"0.36 N m s/rad in {_PAPER}"),
    "column_stiffness_nm_per_rad": (10.0, 1.0e7, f"42 kN m/rad in {_PAPER}"),
    "column_inertia_kgm2": (1.0e-4, 1.0, f"0.055 kg m^2 in {_PAPER}"),
    "column_damping_nm_s_per_rad": (0.0, 100.0, f"0.26 N m s/rad in {_PAPER}"),
    "column_coulomb_friction_nm": (0.0, 1000.0, f"0.3 N m in {_PAPER}"),
    "column_friction_smoothing_rad_s": (1.0e-6, 10.0, _SMOOTHING),
    "torsion_bar_stiffness_nm_per_rad": (10.0, 1.0e7, f"35 kN m/rad in {_PAPER}"),
    "torsion_bar_damping_nm_s_per_rad": (0.0, 1.0e4, "1 N m s/rad assumed"),
    "worm_gear_ratio": (1.0, 100.0, f"7.3 in {_PAPER}"),
    "sector_gear_ratio": (0.05, 20.0, f"0.5 in {_PAPER}"),
    "pitman_arm_radius_m": (0.02, 0.5, "about 0.13 m on Chrono's HMMWV (DESIGN.md section 3)"),
    "linkage_mass_kg": (0.1, 500.0, "3.7-9.1 kg steering link on Chrono's HMMWV (DESIGN.md section 3); "
                        "multi-axle linkages weigh more"),
    "linkage_damping_n_s_per_m": (0.0, 1.0e6, "100 N s/m assumed for the paper's linkage"),
    "linkage_coulomb_friction_n": (0.0, 1.0e4, f"C_SL = 0.5 N in {_PAPER}"),
    "linkage_friction_smoothing_m_s": (1.0e-7, 1.0, _SMOOTHING),
    "linkage_ratio_m_per_rad": (0.005, 2.0, "0.2 m/rad assumed (an overall ratio of about 20:1, DESIGN.md "
                                "section 3)"),
    "linkage_stiffness_nm_per_rad": (100.0, 1.0e7, "K_SL = 15.5 kN m/rad (paper); sized per vehicle "
                                     "against 53 kN m/rad of aligning stiffness (DESIGN.md section 9)"),
    "wheel_inertia_kgm2": (0.01, 1000.0, "12 kg m^2 assumed for the road wheel about the steering axis"),
    "wheel_damping_nm_s_per_rad": (0.0, 1.0e6, "150 N m s/rad assumed, 800 with the bundled steering damper"),
    "wheel_coulomb_friction_nm": (0.0, 1.0e5, "8 N m assumed for the paper's road wheel"),
    "wheel_friction_smoothing_rad_s": (1.0e-6, 10.0, _SMOOTHING),
    "wheel_stiffness_nm_per_rad": (0.0, 1.0e7, "K_fw = 2 kN m/rad assumed"),
    "return_pressure_pa": (0.0, 5.0e6, "0 Pa gauge for the paper's tank"),
    "pump_flow_m3_s": (1.0e-6, 0.01, "2e-4 m^3/s (12 l/min, DESIGN.md section 3); steering pumps 5-100 l/min"),
    "piston_area_m2": (1.0e-5, 0.1, "0.005 m^2 (DESIGN.md section 3)"),
    "cylinder_length_m": (0.01, 2.0, "0.15 m (DESIGN.md section 3)"),
    "piston_lever_m_per_rad": (1.0e-5, 1.0, "5.5 mm/rad assumed"),
    "fluid_density_kg_m3": (500.0, 1500.0, "825 kg/m^3 (DESIGN.md section 3); hydraulic oils 820-900"),
    "fluid_volume_m3": (1.0e-7, 0.1, "8.2e-5 m^3 (paper Table 1)"),
    "bulk_modulus_pa": (1.0e7, 5.0e9, "7.5e8 Pa (paper Table 1); mineral oil 1-2 GPa, less with entrained air"),
    "orifice_area_max_m2": (1.0e-9, 1.0e-3, "2.5 mm^2 at full valve opening (DESIGN.md section 3)"),
    "orifice_area_leak_m2": (1.0e-12, 1.0e-4, "a tenth of the full opening assumed"),
    "valve_closing_twist_rad": (1.0e-5, 1.0, "2 mrad of torsion-bar twist assumed"),
    "orifice_transition_pressure_pa": (1.0, 1.0e7, "0.1 MPa assumed: laminar below, turbulent above"),
    "relief_pressure_pa": (1.0e5, 1.0e8, "12 MPa assumed; steering relief valves open at 8-15 MPa"),
    "relief_conductance_m3_s_per_pa": (1.0e-15, 1.0e-5, "2e-10 m^3/(s Pa) assumed"),
    "replenishing_conductance_m3_s_per_pa": (1.0e-15, 1.0e-5, "1e-9 m^3/(s Pa) assumed (6 L/min at 1 bar of "
                                             "suction)"),
    "link_static_friction_n": (0.0, 1.0e5, _FRICTION),
    "link_coulomb_friction_n": (0.0, 1.0e5, _FRICTION),
    "link_viscous_friction_n_s_per_m": (0.0, 1.0e6, "zero on the model, a rig's link up to 10^6 N s/m"),
    "link_stick_velocity_m_s": (1.0e-8, 1.0, _SMOOTHING),
}


class SteeringParams(FrozenParams):
    """Physical parameters of the plant (SI units in every name)."""

    # DC motor (paper section 2.2) and its gear onto the column
    armature_resistance_ohm: float = Positive
    armature_inductance_h: float = Positive
    back_emf_constant_v_s_per_rad: float = Positive
    torque_constant_nm_per_a: float = Positive
    motor_gear_ratio: float = Field(gt=0.0, le=100.0)
    motor_inertia_kgm2: float = Positive
    motor_damping_nm_s_per_rad: float = NonNegative
    supply_voltage_v: float = Field(gt=0.0, le=1000.0)
    mesh_stiffness_nm_per_rad: float = Positive
    mesh_damping_nm_s_per_rad: float = NonNegative
    backlash_rad: float = Field(ge=0.0, le=0.2)
    # steering wheel, column, universal joint, torsion bar (paper Table 1)
    steering_wheel_inertia_kgm2: float = Positive
    steering_wheel_damping_nm_s_per_rad: float = NonNegative
    column_stiffness_nm_per_rad: float = Positive
    column_inertia_kgm2: float = Positive
    column_damping_nm_s_per_rad: float = NonNegative
    column_coulomb_friction_nm: float = NonNegative
    column_friction_smoothing_rad_s: float = Positive
    universal_joint_angle_rad: float = Field(ge=0.0, lt=math.pi / 3)
    torsion_bar_stiffness_nm_per_rad: float = Positive
    torsion_bar_damping_nm_s_per_rad: float = NonNegative
    # worm and sector gear, Pitman arm (paper section 2.5)
    worm_gear_ratio: float = Positive
    sector_gear_ratio: float = Positive
    forward_efficiency: float = Efficiency
    backward_efficiency: float = Efficiency
    pitman_arm_radius_m: float = Positive
    # steering linkage (paper section 2.6)
    linkage_mass_kg: float = Positive
    linkage_damping_n_s_per_m: float = NonNegative
    linkage_coulomb_friction_n: float = NonNegative
    linkage_friction_smoothing_m_s: float = Positive
    linkage_ratio_m_per_rad: float = Positive
    linkage_stiffness_nm_per_rad: float = Positive
    # road wheel about the steering axis (paper section 2.7)
    wheel_inertia_kgm2: float = Positive
    wheel_damping_nm_s_per_rad: float = NonNegative
    wheel_coulomb_friction_nm: float = NonNegative
    wheel_friction_smoothing_rad_s: float = Positive
    wheel_stiffness_nm_per_rad: float = NonNegative
    # hydraulic assist: rotary spool valve, pump, cylinder (paper eq. 8 and Table 1)
    return_pressure_pa: float = NonNegative
    pump_flow_m3_s: float = Positive
    piston_area_m2: float = Positive
    cylinder_length_m: float = Positive
    piston_lever_m_per_rad: float = Positive
    orifice_discharge_coefficient: float = Field(gt=0.0, le=1.0)
    fluid_density_kg_m3: float = Positive
    fluid_volume_m3: float = Positive
    bulk_modulus_pa: float = Positive
    orifice_area_max_m2: float = Positive
    orifice_area_leak_m2: float = Positive
    valve_closing_twist_rad: float = Positive
    orifice_transition_pressure_pa: float = Positive
    relief_pressure_pa: float = Positive
    relief_conductance_m3_s_per_pa: float = Positive
    #: True: the piston's displacement flow enters the chamber continuity (pump-flow speed limit Q_s/A_p);
    #: False: paper eq. 8, pressures driven by the valve flows alone (MODEL_NOTES D7)
    piston_flow_in_chambers: bool
    replenishing_conductance_m3_s_per_pa: float = Positive
    # extra friction at the Pitman arm link (Karnopp, eqs. 17-19): zero on the model, non-zero on the rig
    link_static_friction_n: float = NonNegative
    link_coulomb_friction_n: float = NonNegative
    link_viscous_friction_n_s_per_m: float = NonNegative
    link_stick_velocity_m_s: float = Positive

    @model_validator(mode="after")
    def _check_consistency(self) -> SteeringParams:
        check_ranges(self, STEERING_RANGES)
        if self.orifice_area_leak_m2 >= self.orifice_area_max_m2:
            raise ValueError("orifice_area_leak_m2 must be smaller than orifice_area_max_m2")
        if self.relief_pressure_pa <= self.return_pressure_pa:
            raise ValueError("relief_pressure_pa must exceed return_pressure_pa")
        return self

    # derived quantities -------------------------------------------------
    @property
    def gearbox_ratio(self) -> float:
        """Worm shaft angle per Pitman arm angle (worm reduction over sector ratio) [-]."""
        return self.worm_gear_ratio / self.sector_gear_ratio

    @property
    def worm_rad_per_linkage_m(self) -> float:
        """Worm shaft rotation per metre of linkage travel, G [rad/m]."""
        return self.gearbox_ratio / self.pitman_arm_radius_m

    @property
    def overall_steering_ratio(self) -> float:
        """Static column angle per road-wheel angle (universal joint averaged to 1) [-]."""
        return self.worm_rad_per_linkage_m * self.linkage_ratio_m_per_rad

    def numeric(self) -> PlantNumeric:
        """Flat float tuple for the compiled dynamics (every field, plus the derived G)."""
        values = {name: float(value) for name, value in self.model_dump().items()}
        return PlantNumeric(**values, worm_rad_per_linkage_m=self.worm_rad_per_linkage_m)


PlantNumeric = NamedTuple(
    "PlantNumeric",
    [(name, float) for name in SteeringParams.model_fields] + [("worm_rad_per_linkage_m", float)],
)
PlantNumeric.__doc__ = "Numeric view of :class:`SteeringParams` for compiled code: same names, SI, plus G [rad/m]."


class RigImperfections(FrozenParams):
    """What the emulated rig adds around the plant: sensors and actuation (paper section 4.1)."""

    column_encoder_counts_per_rev: int = Field(ge=16, le=2**24)
    wheel_encoder_counts_per_rev: int = Field(ge=16, le=2**24)
    actuation_dead_time_s: float = Field(ge=0.0, le=0.5)


class RigPreset(FrozenParams):
    """An emulated rig: plant parameter overrides plus sensor/actuation imperfections."""

    plant_overrides: dict[str, float]
    imperfections: RigImperfections


def list_plant_presets() -> list[str]:
    """Names of the bundled plant presets (``steering/presets/plant_*.yaml``)."""
    return sorted(p.stem.removeprefix("plant_") for p in PRESET_DIR.glob("plant_*.yaml"))


def _preset_path(kind: str, name: str, available: list[str]) -> Path:
    """The bundled preset ``name``, or the file ``name`` when it ends in .yaml/.yml (one ``foma identify`` wrote)."""
    if name.endswith((".yaml", ".yml")):
        path = Path(name)
        if not path.is_file():
            raise ParameterError(f"{kind} preset file {name!r} not found")
        return path
    path = PRESET_DIR / f"{kind}_{name}.yaml"
    if not path.is_file():
        raise ParameterError(f"{kind} preset {name!r} not found (available: {', '.join(available)})")
    return path


def load_plant_preset(name: str = "paper") -> tuple[SteeringParams, dict[str, str]]:
    """Load and validate a plant preset; returns (parameters, sources per field)."""
    return load_sourced_yaml(_preset_path("plant", name, list_plant_presets()), SteeringParams)


def list_rig_presets() -> list[str]:
    """Names of the bundled emulated-rig presets (``steering/presets/rig_*.yaml``)."""
    return sorted(p.stem.removeprefix("rig_") for p in PRESET_DIR.glob("rig_*.yaml"))


def load_rig_preset(
    name: str = "paper_rig", plant: SteeringParams | None = None
) -> tuple[SteeringParams, RigImperfections, dict[str, str]]:
    """Load an emulated rig: the plant with the rig's overrides applied, and its imperfections."""
    rig, sources = load_sourced_yaml(_preset_path("rig", name, list_rig_presets()), RigPreset)
    base = plant if plant is not None else load_plant_preset()[0]
    unknown = sorted(set(rig.plant_overrides) - set(SteeringParams.model_fields))
    if unknown:
        raise ParameterError(f"{name}.plant_overrides.{unknown[0]}: not a plant parameter")
    merged = {**base.model_dump(), **rig.plant_overrides}
    return validate_model(SteeringParams, merged, f"{name}.plant_overrides"), rig.imperfections, sources
