"""``foma actuator SCENARIO.yaml [--out DIR]``: the scenario's SIL actuator capability.

Prints a table (degrees at this edge), writes ``DIR/actuator.json`` (SI, :class:`steering.capability.Capability`)
and ``DIR/actuator.png`` into a folder written atomically. An existing DIR is replaced only when foma
wrote it (:func:`scenarios.outputs.files.check_output_location`) or it is empty.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from scenarios.apps.progress import Steps
from scenarios.outputs.files import _clean, atomic_output, check_output_location
from scenarios.runtime.capability import scenario_capability
from scenarios.runtime.resolve import load_resolved

MARKER = "foma actuator"
JSON_NAME = "actuator.json"
FIGURE_NAME = "actuator.png"


def _ms(value: float | None) -> str:
    return "n/a" if value is None else f"{value * 1e3:.0f}"


def _hz(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f} Hz"


def format_capability(cap: dict[str, Any]) -> str:
    """The console table of a capability dict (degrees and milliseconds)."""
    lines = [f"{'step deg':>9}{'rise ms':>9}{'overshoot %':>13}{'settle 2% ms':>14}{'63% ms':>8}{'rail %':>8}"
             f"{'unloaded 63% ms':>17}"]
    for s, u in zip(cap["steps"], cap["steps_unloaded"], strict=True):
        lines.append(f"{math.degrees(s['step_rad']):>9.1f}{_ms(s['rise_time_10_90_s']):>9}{s['overshoot_pct']:>13.1f}"
                     f"{_ms(s['settling_time_2pct_s']):>14}{_ms(s['time_to_63pct_s']):>8}{100 * s['rail_share']:>8.1f}"
                     f"{_ms(u['time_to_63pct_s']):>17}")
    bw, bw_lin = (_hz(cap[k]) for k in ("bandwidth_minus_3db_hz", "bandwidth_minus_3db_linear_hz"))
    lines += [
        f"slew ({math.degrees(cap['slew_step_rad']):g} deg step): loaded "
        f"{math.degrees(cap['slew_rate_loaded_rad_s']):.2f} deg/s, unloaded "
        f"{math.degrees(cap['slew_rate_unloaded_rad_s']):.2f} deg/s; loaded reaches "
        f"{math.degrees(cap['slew_reached_loaded_rad']):.2f} deg in {cap['slew_window_s']:g} s",
        f"pump-flow bound Q_s/(A_p r_p): {math.degrees(cap['pump_flow_slew_bound_rad_s']):.2f} deg/s"
        + ("" if cap["pump_flow_limit_modelled"] else " (not modelled: this plant has no piston flow, paper eq. 8)"),
        f"-3 dB bandwidth ({math.degrees(cap['sine_amplitude_rad']):g} deg sine): {bw} (linear closed loop {bw_lin})",
        "  " + ", ".join(f"{pt['frequency_hz']:g} Hz {pt['gain']:.3f}/{math.degrees(pt['phase_rad']):.0f} deg"
                         for pt in cap["frequency_response"]),
        f"static compliance (column held): {math.degrees(cap['static_compliance_rad_per_nm']) * 1e3:.3f} deg per kN m",
    ]
    if cap["shot_deflection_rad"] is not None:
        lines.append(f"shot: peak aligning moment {cap['shot_moment_peak_nm']:.0f} N m (wheel held), deflection "
                     f"{math.degrees(cap['shot_deflection_rad']):.2f} deg with zero command "
                     f"(compliance x peak: {math.degrees(cap['shot_deflection_static_rad']):.2f} deg)")
    return "\n".join(lines)


def _figure(cap: dict[str, Any], steps: dict[float, Any], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    dt = cap["sample_time_s"]
    for step_rad, wheel in steps.items():
        ax1.plot(np.arange(wheel.size) * dt, wheel / step_rad, label=f"{math.degrees(step_rad):g} deg")
    ax1.axhline(1.0, color="0.6", lw=0.8)
    ax1.set(xlabel="time after the step [s]", ylabel="road-wheel angle / step", title="loaded steps (normalised)")
    ax1.legend(fontsize=8)
    pts = cap["frequency_response"]
    f = [p["frequency_hz"] for p in pts]
    ax2.semilogx(f, [20 * math.log10(p["gain"]) for p in pts], "o", label="nonlinear sine")
    ax2.semilogx(f, [20 * math.log10(p["linear_gain"]) for p in pts], "x", label="linear closed loop")
    ax2.axhline(-3.0, color="0.6", lw=0.8)
    ax2.minorticks_off()
    ax2.set_xticks(f, [f"{x:g}" for x in f])
    ax2.set(xlabel="frequency [Hz]", ylabel="gain [dB]", title=f"{math.degrees(cap['sine_amplitude_rad']):g} deg sine")
    ax2.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def cmd_actuator(scenario: str, out: str | None) -> int:
    """``foma actuator``: compute, print, write ``actuator.json`` and ``actuator.png`` atomically."""
    res = load_resolved(scenario)
    target = (Path(out) if out else Path("out") / f"{res.scenario.name}_actuator").resolve()
    check_output_location(target)
    from scenarios.runtime.capability import actuator_numerics
    from steering.capability import step_response

    sc = res.scenario
    with Steps(3, f"foma actuator {sc.name}", unit="stage") as progress:
        with progress.step("capability (steps, slew, frequency response, compliance, shot)"):
            capability = scenario_capability(res)
        cap = _clean(capability.as_dict())
        plant, cascade, k_al, substeps = actuator_numerics(res)
        with progress.step("step responses for the figure"):
            steps = {s.step_rad: step_response(s.step_rad, k_al, plant, cascade, substeps)[0]
                     for s in capability.steps}
        data = {"written_by": MARKER, "scenario": sc.name, "source_file": str(res.source_path),
                "vehicle": sc.vehicle.preset, "speed_m_s": res.speed_m_s, "plant_preset": sc.actuator.plant_preset,
                "control_preset": sc.actuator.control_preset, "aligning_moment": sc.actuator.aligning_moment, **cap}
        with progress.step("actuator.json and figure"), \
                atomic_output(target, directory=True, written_by=MARKER) as tmp:
            with (tmp / JSON_NAME).open("w", encoding="utf-8") as fh:
                json.dump(data, fh, indent=2, allow_nan=False)
                fh.write("\n")
            _figure(cap, steps, tmp / FIGURE_NAME, f"{sc.name}: SIL actuator, loaded")
    print(f"{sc.name}: {sc.vehicle.preset} at {sc.speed_km_h:g} km/h, plant {sc.actuator.plant_preset}, cascade "
          f"{sc.actuator.control_preset}, aligning stiffness {capability.aligning_stiffness_nm_per_rad:.0f} N m/rad")
    print(format_capability(cap))
    print(f"wrote {target}/{JSON_NAME} and {target}/{FIGURE_NAME}")
    return 0
