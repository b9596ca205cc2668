"""The README's actuator-capability tables: ``foma actuator`` figures of the bundled scenarios and pairs.

Run ``python -m studies.actuator_table`` (a few seconds per row) to print two Markdown tables:

- one row per bundled scenario (vehicle and steering, aligning stiffness, loaded/unloaded slew, the
  pump-flow bound, 1 deg and 4 deg loaded steps, bandwidth, static compliance, shot deflection);
- one row per vehicle preset and steering (its sized steering with the ``sized`` cascade; the paper's
  with the ``sils`` cascade and the 800 N m s/rad damper of the paper-steering scenarios), each the
  flagship scenario (105 mm broadside at 40 km/h) with that vehicle and steering.
"""

from __future__ import annotations

import math

from scenarios.runtime.capability import scenario_capability
from scenarios.runtime.resolve import load_resolved, resolve
from scenarios.runtime.schema import LIBRARY_DIR, load_scenario
from steering.sizing import SIZED_VEHICLES

FLAGSHIP = "broadside_105mm_8x8"
#: the steering damper the paper-steering scenarios add against the paper wheel's shimmy
PAPER_DAMPER = {"wheel_damping_nm_s_per_rad": 800.0}

HEADER = ("| scenario | vehicle, speed | steering (plant / cascade) | K_al kN m/rad | slew deg/s loaded / unloaded "
          "(pump bound) | 1 deg step: rise / overshoot / rail | 4 deg step: rise / overshoot | -3 dB Hz "
          "(0.1 deg sine / linear) | compliance deg per kN m | shot: peak moment N m / deflection deg |")


def _ms(value: float | None) -> str:
    return "n/a" if value is None else f"{value * 1e3:.0f} ms"


def _hz(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f}"


def row(name: str) -> str:
    """One Markdown row for the bundled scenario ``name``."""
    return resolved_row(load_resolved(name))


def pair_row(vehicle: str, plant_preset: str, control_preset: str, plant_overrides: dict[str, float]) -> str:
    """One Markdown row: the flagship scenario with ``vehicle`` and the given steering."""
    sc, path = load_scenario(FLAGSHIP)
    actuator = sc.actuator.model_copy(update={"plant_preset": plant_preset, "control_preset": control_preset,
                                              "plant_overrides": plant_overrides})
    label = "sized" if plant_preset == vehicle else plant_preset
    sc = sc.model_copy(update={"name": f"{vehicle}, {label} steering", "actuator": actuator,
                               "vehicle": sc.vehicle.model_copy(update={"preset": vehicle})})
    return resolved_row(resolve(sc, path))


def resolved_row(res) -> str:
    """One Markdown row for a resolved scenario."""
    sc = res.scenario
    cap = scenario_capability(res)
    one = next(s for s in cap.steps if abs(math.degrees(s.step_rad) - 1.0) < 1e-9)
    four = next(s for s in cap.steps if abs(math.degrees(s.step_rad) - 4.0) < 1e-9)
    bound = f"{math.degrees(cap.pump_flow_slew_bound_rad_s):.1f}"
    if not cap.pump_flow_limit_modelled:
        bound += ", not modelled"
    shot = (f"{cap.shot_moment_peak_nm:.0f} / {math.degrees(cap.shot_deflection_rad):.2f}"
            if cap.shot_deflection_rad is not None else "n/a")
    return (f"| `{sc.name}` | {sc.vehicle.preset}, {sc.speed_km_h:g} km/h | {sc.actuator.plant_preset} / "
            f"{sc.actuator.control_preset} | {cap.aligning_stiffness_nm_per_rad / 1e3:.1f} | "
            f"{math.degrees(cap.slew_rate_loaded_rad_s):.1f} / {math.degrees(cap.slew_rate_unloaded_rad_s):.1f} "
            f"({bound}) | "
            f"{_ms(one.rise_time_10_90_s)} / {one.overshoot_pct:.1f} % / {100 * one.rail_share:.1f} % | "
            f"{_ms(four.rise_time_10_90_s)} / {four.overshoot_pct:.1f} % | "
            f"{_hz(cap.bandwidth_minus_3db_hz)} / {_hz(cap.bandwidth_minus_3db_linear_hz)} | "
            f"{math.degrees(cap.static_compliance_rad_per_nm) * 1e3:.3f} | {shot} |")


def main() -> None:
    print(HEADER)
    print("|" + "---|" * HEADER.count(" | ") + "---|")
    for path in sorted(LIBRARY_DIR.glob("*.yaml")):
        print(row(path.stem), flush=True)
    print()
    print(HEADER.replace("| scenario |", "| vehicle / steering (flagship shot) |", 1))
    print("|" + "---|" * HEADER.count(" | ") + "---|")
    for vehicle in SIZED_VEHICLES:
        print(pair_row(vehicle, vehicle, "sized", {}), flush=True)
        print(pair_row(vehicle, "paper", "sils", PAPER_DAMPER), flush=True)


if __name__ == "__main__":
    main()
