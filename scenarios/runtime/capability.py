"""A resolved scenario's SIL actuator capability (:mod:`steering.capability`) and its shot load.

The actuator is the scenario's plant (preset with overrides) and cascade, its sub-step
(``actuator.substeps`` per base step, times the base steps per cascade tick), loaded by the vehicle's
aligning stiffness at the scenario speed (:func:`scenarios.runtime.compose.aligning_stiffness`).
The shot's aligning moment is that of the linear vehicle (:func:`vehicle.linearize`, with the
vehicle's tyre relaxation and roll) under the scenario's recoil loads at the CG with the road wheel
held straight; the compliant wheel's own share (``-K_al * delta``) is the actuator's spring.
"""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np

import vehicle
from scenarios.runtime.compose import PATH_MARGIN_M, aligning_stiffness, recoil_inputs
from scenarios.runtime.manoeuvres import build_path
from scenarios.runtime.resolve import Resolved
from steering import capability as SC
from steering.numerics import aligning_output

#: the shot's moment is followed this long after the last round [s] (the vehicle's response to a
#: shot has settled by then, as the feedforward's horizon assumes)
SHOT_WINDOW_S = 3.0


def actuator_numerics(res: Resolved) -> tuple[Any, Any, float, int]:
    """(plant numeric, cascade numeric, aligning stiffness [N m/rad], RK4 sub-steps per cascade tick)."""
    plant = res.plant.numeric()
    substeps = res.scenario.actuator.substeps * res.cascade_ticks
    return plant, res.cascade.numeric(res.plant), aligning_stiffness(res), substeps


def relaxation_time(res: Resolved) -> float:
    """The tyres' relaxation time sigma / u [s] (0 without relaxation)."""
    tyre = res.vehicle.tyre
    return tyre.relaxation_length_m / res.speed_m_s if tyre.relaxation_enabled else 0.0


def shot_aligning_moment(res: Resolved) -> np.ndarray:
    """Aligning moment [N m] per cascade tick from the first shot to :data:`SHOT_WINDOW_S` after the last.

    The actuator's moment (``actuator.aligning_moment``: whole steering or per wheel), road wheel held
    straight, linear vehicle about straight running.
    """
    veh = res.vehicle
    lin = vehicle.linearize(veh, res.speed_m_s, tyre_relaxation=veh.tyre.relaxation_enabled, roll=veh.roll.enabled,
                            path=True)
    h = res.base_step_s
    t0 = float(res.shot_times_s[0])
    n = int(math.ceil((float(res.shot_times_s[-1]) - t0 + SHOT_WINDOW_S) / h)) + 1
    times = t0 + np.arange(n) * h
    path = build_path(res.scenario.manoeuvre, res.speed_m_s * res.duration_s + PATH_MARGIN_M)
    inputs = np.vstack([np.zeros(n), recoil_inputs(res, path, lin, times).T])
    resp = control.forced_response(lin, timepts=times - t0, inputs=inputs)
    name = aligning_output(res.scenario.actuator.aligning_moment)
    moment = np.asarray(resp.outputs)[list(lin.output_labels).index(name)]
    return np.ascontiguousarray(moment[:: res.cascade_ticks])


def scenario_capability(res: Resolved) -> SC.Capability:
    """Every figure of :func:`steering.capability.actuator_capability` for the scenario's SIL actuator."""
    plant, cascade, k_al, substeps = actuator_numerics(res)
    return SC.actuator_capability(plant, cascade, k_al, substeps, res.foma.limits.angle_rad, shot_aligning_moment(res),
                                  relaxation_time(res))


def capability_summary(res: Resolved) -> dict[str, float | None]:
    """The figures ``foma run`` prints (SI): loaded slew, 1 deg step, shot deflection, against the limits."""
    plant, cascade, k_al, substeps = actuator_numerics(res)
    lim = res.foma.limits
    big = max(SC.SLEW_STEP_RAD, lim.angle_rad)
    rate, reached = SC.slew(big, k_al, plant, cascade, substeps)
    step = SC.step_figures(math.radians(1.0), k_al, plant, cascade, substeps)
    moment = shot_aligning_moment(res)
    deflection, _ = SC.moment_deflection(moment, k_al, plant, cascade, substeps, relaxation_time(res))
    return {
        "slew_rate_loaded_rad_s": rate,
        "slew_step_rad": big,
        "slew_reached_loaded_rad": reached,
        "step_1deg_rise_time_10_90_s": step.rise_time_10_90_s,
        "step_1deg_time_to_63pct_s": step.time_to_63pct_s,
        "shot_moment_peak_nm": float(np.max(np.abs(moment))),
        "shot_deflection_rad": deflection,
        "rate_limit_rad_s": lim.rate_rad_s,
        "angle_limit_rad": lim.angle_rad,
    }


def capability_warnings(summary: dict[str, float | None]) -> list[str]:
    """One line per FOMA limit that asks more than the loaded actuator delivers (degrees: console text)."""
    out = []
    if summary["rate_limit_rad_s"] > summary["slew_rate_loaded_rad_s"]:
        out.append(f"controllers limits.rate_rad_s = {math.degrees(summary['rate_limit_rad_s']):.1f} deg/s exceeds the "
                   f"loaded actuator's slew rate {math.degrees(summary['slew_rate_loaded_rad_s']):.1f} deg/s")
    if summary["angle_limit_rad"] > summary["slew_reached_loaded_rad"]:
        out.append(f"controllers limits.angle_rad = {math.degrees(summary['angle_limit_rad']):.1f} deg exceeds the "
                   f"{math.degrees(summary['slew_reached_loaded_rad']):.1f} deg the loaded actuator reaches in "
                   f"{SC.SLEW_WINDOW_S:g} s")
    return out
