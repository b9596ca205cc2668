"""One scaling rule from the paper's steering to a steering sized for a vehicle's steered axles.

The paper's rig steering (``presets/plant_paper.yaml``) carries one heavy road wheel; on a 37 t 8x8
it carries the aligning moment of four steered wheels and slews 4.7 deg/s. The rule keeps the
paper's motor, column, torsion bar, gearbox, linkage ratio and fluid, and sizes what carries the
load, from three figures of the vehicle (:func:`demand`):

- ``K_al``: the steered axles' aligning stiffness at the design speed (whole steering,
  :func:`steering.numerics.aligning_stiffness_of`) [N m/rad];
- ``n_wheels``: the steered wheels referred to the actuator's road wheel, ``sum(2 k_i^2)`` over the
  axles with steer ratio ``k_i`` (an Ackermann axle at 0.657 counts 0.86) [-];
- ``n_axles``: the steered axles (one linkage and one steering arm each) [-].

The rule (:data:`RULE`, :func:`sized_values`; ``r_p = l_p G N_M`` is the piston travel per road-wheel
radian, 0.123 m/rad with the paper's gear):

1. **S1 linkage stiffness**: the design aligning moment ``M_d`` (a 105 mm class broadside, the
   flagship's shot) deflects the wheel by at most ``delta_max`` statically, with the column held and
   no help from the loop: ``K_SL + K_al + K_fw = M_d / delta_max``, so ``K_SL = M_d / delta_max - K_al - K_fw``
   (never below ``min_stiffness_ratio`` K_al).
2. **S2 piston area**: the relief pressure times ``holding_pressure_share`` holds the aligning moment
   of ``hold_angle`` of road-wheel angle: ``A_p = K_al hold_angle / (eta r_p share p_relief)``.
3. **S3 pump flow**: the free piston speed ``Q_s / A_p`` is ``flow_margin`` times the design slew rate:
   ``Q_s = flow_margin A_p r_p slew``; the valve's metering and leakage areas and the relief
   conductance scale with ``Q_s`` (the neutral pressure drop and the relief characteristic stay the
   paper's), the dead volumes with ``A_p``.
4. **S4 valve**: the metering edges half close at ``valve_torque`` of torsion-bar torque
   (``theta_c = valve_torque / K_tr``), half the motor's stall torque at the column (the paper's
   assumed 70 N m is the stall torque itself), and no sharper than the loop's sub-step resolves.
5. **S5 wheel and linkage**: the wheel's inertia, damping, kingpin friction and self-centring
   stiffness scale with ``n_wheels``, the linkage mass with ``n_axles``.
6. **S6 piston flow** on (``piston_flow_in_chambers``): the pump-flow limit is part of the model.

Every sized value's source names its rule line and the figures it came from; ``tests`` hold the
bundled ``plant_<vehicle>.yaml`` presets equal to :func:`sized_values` of their vehicle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from steering.capability import piston_travel_per_wheel_rad
from steering.parameters import PRESET_DIR, SteeringParams, load_plant_preset


@dataclass(frozen=True)
class SizingRule:
    """The rule's constants (SI); reasons in :data:`RULE_REASONS`."""

    design_speed_m_s: float
    design_moment_nm: float
    deflection_limit_rad: float
    min_stiffness_ratio: float
    hold_angle_rad: float
    holding_pressure_share: float
    relief_pressure_pa: float
    slew_rate_rad_s: float
    flow_margin: float
    valve_torque_nm: float


RULE = SizingRule(
    design_speed_m_s=40.0 / 3.6,
    design_moment_nm=1430.0,
    deflection_limit_rad=math.radians(0.25),
    min_stiffness_ratio=3.0,
    hold_angle_rad=math.radians(10.0),
    holding_pressure_share=2.0 / 3.0,
    relief_pressure_pa=1.5e7,
    slew_rate_rad_s=math.radians(25.0),
    flow_margin=2.0,
    valve_torque_nm=35.0,
)

RULE_REASONS = {
    "design_speed_m_s": "40 km/h, the speed of the bundled firing-on-the-move scenarios",
    "design_moment_nm": "peak aligning moment of the flagship's 105 mm class broadside on the 8x8 with the road "
    "wheel held (foma actuator broadside_105mm_8x8; a test holds the two within 1 %)",
    "deflection_limit_rad": "0.25 deg, a quarter of the heading error the FOMA is to remove from a 105 mm broadside",
    "min_stiffness_ratio": "the linkage at least 3x stiffer than the tyres' aligning stiffness (road-wheel mode)",
    "hold_angle_rad": "10 deg, the capability's slew step, 2.5x the FOMA's 4 deg authority",
    "holding_pressure_share": "2/3 of the relief pressure, leaving a third for friction and acceleration",
    "relief_pressure_pa": "150 bar, inside the 90-185 bar of commercial-vehicle steering pumps (Hella, brief "
    "product information 'hydraulic steering pump')",
    "slew_rate_rad_s": "25 deg/s at the road wheel, the loaded slew the FOMA's corrections need",
    "flow_margin": "2: the valve passes part of the pump flow to the return until it is fully closed; with the "
    "35 N m valve the motor closes it to about a fifth of its area, and the loaded slew of the 8x8 is 0.6 of "
    "the free piston speed (1.5 gave 22 deg/s)",
    "valve_torque_nm": "35 N m of torsion-bar torque half closes a metering edge (1 mrad of twist on the paper's "
    "K_tr), half the paper motor's 68 N m stall torque at the column. A sharper valve is not resolved by the "
    "loop's 0.25 ms RK4 sub-step: at 10 N m (0.29 mrad) the flagship's wheel angle differs by 2.7e-3 rad "
    "between 4 and 40 sub-steps, at 35 N m by 5e-11 rad",
}


@dataclass(frozen=True)
class Demand:
    """What a vehicle asks of its steering (see the module docstring)."""

    vehicle: str
    aligning_stiffness_nm_per_rad: float
    steered_wheels: float
    steered_axles: int


def demand(vehicle_name: str, rule: SizingRule = RULE) -> Demand:
    """The sizing figures of the bundled vehicle preset ``vehicle_name``."""
    import vehicle as V
    from steering.numerics import aligning_stiffness_of

    params = V.load_preset(vehicle_name)
    ratios = [a.steer_ratio for a in params.axles if a.steer_ratio != 0.0]
    return Demand(
        vehicle=vehicle_name,
        aligning_stiffness_nm_per_rad=aligning_stiffness_of(params, rule.design_speed_m_s, "whole_steering"),
        steered_wheels=float(sum(2.0 * k * k for k in ratios)),
        steered_axles=len(ratios),
    )


def sized_values(d: Demand, rule: SizingRule = RULE) -> dict[str, tuple[float | bool, str]]:
    """The sized plant fields for demand ``d``: name -> (value, source); every other field is the paper's."""
    paper, _ = load_plant_preset("paper")
    k_al = d.aligning_stiffness_nm_per_rad
    r_p = piston_travel_per_wheel_rad(paper)
    area = k_al * rule.hold_angle_rad / (paper.forward_efficiency * r_p * rule.holding_pressure_share
                                         * rule.relief_pressure_pa)
    flow = rule.flow_margin * area * r_p * rule.slew_rate_rad_s
    k_fw = paper.wheel_stiffness_nm_per_rad * d.steered_wheels
    linkage = max(rule.design_moment_nm / rule.deflection_limit_rad - k_al - k_fw, rule.min_stiffness_ratio * k_al)
    s_area = area / paper.piston_area_m2
    s_flow = flow / paper.pump_flow_m3_s
    fig = (f"{d.vehicle}: K_al = {k_al:.0f} N m/rad at {rule.design_speed_m_s * 3.6:.0f} km/h, "
           f"{d.steered_wheels:.3f} steered wheels, {d.steered_axles} steered axles")
    out: dict[str, tuple[float | bool, str]] = {
        "linkage_stiffness_nm_per_rad": (linkage, f"sizing S1: {rule.design_moment_nm:g} N m deflects the wheel "
                                                  f"{math.degrees(rule.deflection_limit_rad):g} deg against "
                                                  f"K_SL + K_al + K_fw ({fig})"),
        "piston_area_m2": (area, f"sizing S2: holds K_al x {math.degrees(rule.hold_angle_rad):g} deg at "
                                 f"{rule.holding_pressure_share:.3g} of the relief pressure, "
                                 f"r_p = {r_p:.4f} m/rad ({fig})"),
        "relief_pressure_pa": (rule.relief_pressure_pa, f"sizing: {RULE_REASONS['relief_pressure_pa']}"),
        "pump_flow_m3_s": (flow, f"sizing S3: Q_s/A_p = {rule.flow_margin:g} x {math.degrees(rule.slew_rate_rad_s):g} "
                                 f"deg/s at the road wheel ({fig})"),
        "valve_closing_twist_rad": (rule.valve_torque_nm / paper.torsion_bar_stiffness_nm_per_rad,
                                    f"sizing S4: {rule.valve_torque_nm:g} N m of torsion-bar torque on the paper's "
                                    f"K_tr half closes an edge"),
        "piston_flow_in_chambers": (True, "sizing S6: the piston's displacement flow is modelled (pump-flow limit)"),
    }
    for name in ("orifice_area_max_m2", "orifice_area_leak_m2", "relief_conductance_m3_s_per_pa",
                 "replenishing_conductance_m3_s_per_pa"):
        out[name] = (getattr(paper, name) * s_flow, f"sizing S3: paper value x Q_s ratio {s_flow:.4f}")
    out["fluid_volume_m3"] = (paper.fluid_volume_m3 * s_area, f"sizing S3: paper value x A_p ratio {s_area:.4f}")
    for name in ("wheel_inertia_kgm2", "wheel_damping_nm_s_per_rad", "wheel_coulomb_friction_nm",
                 "wheel_stiffness_nm_per_rad"):
        out[name] = (getattr(paper, name) * d.steered_wheels,
                     f"sizing S5: paper value (one wheel) x {d.steered_wheels:.3f} steered wheels")
    out["linkage_mass_kg"] = (paper.linkage_mass_kg * d.steered_axles,
                              f"sizing S5: paper value (one linkage) x {d.steered_axles} steered axles")
    return out


def sized_params(vehicle_name: str, rule: SizingRule = RULE) -> SteeringParams:
    """The paper's parameters with the sized values of ``vehicle_name`` (validated)."""
    paper, _ = load_plant_preset("paper")
    values = {k: v for k, (v, _) in sized_values(demand(vehicle_name, rule), rule).items()}
    return SteeringParams.model_validate({**paper.model_dump(), **values})


def preset_text(vehicle_name: str, rule: SizingRule = RULE) -> str:
    """The YAML text of ``plant_<vehicle_name>.yaml``: every field with its value and source."""
    import json

    paper, paper_sources = load_plant_preset("paper")
    sized = sized_values(demand(vehicle_name, rule), rule)
    lines = [
        "# Written by `python -m steering.sizing`: edit steering/sizing.py, not this file.",
        "description: >",
        f"  The paper's Pitman arm steering (plant_paper) sized for the steered axles of {vehicle_name} by the",
        "  scaling rule of steering/sizing.py (S1-S6); fields without 'sizing' in their source are the paper preset's.",
        "",
    ]
    for name in SteeringParams.model_fields:
        value, source = sized.get(name, (getattr(paper, name), paper_sources[name]))
        lines.append(f"{name}: {{value: {json.dumps(value)}, source: {json.dumps(source)}}}")
    return "\n".join(lines) + "\n"


def preset_path(vehicle_name: str) -> Path:
    """Where the sized preset of ``vehicle_name`` is bundled."""
    return PRESET_DIR / f"plant_{vehicle_name}.yaml"


#: vehicle presets that get a sized steering preset
SIZED_VEHICLES = ("4x4_generic", "6x6_generic", "8x8_boxer_like", "8x8_generic_25t")


def main() -> None:
    """Write ``plant_<vehicle>.yaml`` for every vehicle of :data:`SIZED_VEHICLES`."""
    for name in SIZED_VEHICLES:
        path = preset_path(name)
        path.write_text(preset_text(name))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
