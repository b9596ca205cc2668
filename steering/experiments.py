"""The paper's tracking experiments (section 4.2) as data and one function that runs them.

Modes (paper section 4):

- ``sils``: the model plant with the SILS gains, exact sensors;
- ``hils_nofc``: the emulated rig (backlash, link friction, encoders, dead time) with the
  cascade designed for it (preset ``hils``, MODEL_NOTES C8) and no friction compensation;
- ``hils_fc``: the same with the Karnopp friction compensation;
- ``hils_table3_nofc``, ``hils_table3_fc``: the emulated rig with the literal reading of the
  paper's HILS gains (preset ``hils_table3``, MODEL_NOTES C1-C7), kept for reference.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numpy as np
from scipy import signal as sp_signal

from scenarios.core.parameters import ParameterError
from steering.actuator import EXACT_SENSORS, SensorNumeric
from steering.metrics import error_metrics, periodic_metrics, step_metrics
from steering.parameters import SteeringParams, load_plant_preset, load_rig_preset
from steering.simulate import simulate_tracking
from steering.tracking_config import TrackingConfig, load_control_preset

#: a context manager around each named step of a long computation (a progress bar's), or none
Step = Callable[[str], AbstractContextManager[None]]


def no_step(name: str) -> AbstractContextManager[None]:
    """The :data:`Step` that does nothing."""
    return nullcontext()

MODES = ("sils", "hils_nofc", "hils_fc", "hils_table3_nofc", "hils_table3_fc")
#: mode -> (cascade preset, friction compensation on) of the modes on the emulated rig
RIG_MODES = {
    "hils_nofc": ("hils", False),
    "hils_fc": ("hils", True),
    "hils_table3_nofc": ("hils_table3", False),
    "hils_table3_fc": ("hils_table3", True),
}
DURATION_S = 10.0
STEP_TIME_S = 3.0
PERIODIC_AMPLITUDE_DEG = 4.5


@dataclass(frozen=True)
class TrackingCase:
    """One reference signal: ``kind`` in sine/square/sawtooth/step."""

    kind: str
    amplitude_deg: float
    freq_hz: float | None = None

    def reference(self, time_s: np.ndarray) -> np.ndarray:
        """Road-wheel angle reference [rad] at ``time_s``."""
        amp = math.radians(self.amplitude_deg)
        if self.kind == "step":
            return np.where(time_s >= STEP_TIME_S, amp, 0.0)
        phase = 2.0 * math.pi * self.freq_hz * time_s
        if self.kind == "sine":
            return amp * np.sin(phase)
        if self.kind == "square":
            return amp * sp_signal.square(phase)
        if self.kind == "sawtooth":
            return amp * sp_signal.sawtooth(phase + math.pi)
        raise ValueError(f"unknown reference kind {self.kind!r}")


PAPER_CASES = tuple(
    [TrackingCase(kind, PERIODIC_AMPLITUDE_DEG, f) for kind in ("sine", "square", "sawtooth") for f in (0.5, 1.0)]
    + [TrackingCase("step", 4.5), TrackingCase("step", 9.0)]
)


@dataclass(frozen=True)
class ModeSetup:
    """Plant, cascade and sensors of one mode."""

    plant: SteeringParams
    control: TrackingConfig
    compensate: bool
    sensors: SensorNumeric


@cache
def mode_setup(mode: str) -> ModeSetup:
    """Build the bundled configuration of ``mode`` (one of :data:`MODES`)."""
    if mode == "sils":
        return preset_setup("paper").setup
    if mode in RIG_MODES:
        preset, compensate = RIG_MODES[mode]
        return preset_setup("paper", "paper_rig", preset, compensate).setup
    raise ValueError(f"unknown mode {mode!r} (expected one of {', '.join(MODES)})")


class PresetSetup(NamedTuple):
    """A model set-up built from presets, with what a preset writer needs: the plant before the rig's
    overrides and the sources of the plant's and the rig's fields (None without a rig)."""

    setup: ModeSetup
    plant: SteeringParams
    plant_sources: dict
    rig_sources: dict | None


def preset_setup(plant_preset: str, rig_preset: str | None = None, control_preset: str | None = None,
                 compensate: bool = False) -> PresetSetup:
    """The model of a rig log from presets (plant and rig: names or .yaml files; control: a name):
    ``plant_preset`` with ``rig_preset``'s overrides, encoders and dead time (exact sensors without a rig)
    and ``control_preset``'s cascade (default ``hils`` with a rig, else ``sils``). Raises
    :class:`ParameterError` naming the option."""
    plant, plant_sources = load_plant_preset(plant_preset)
    control, _ = load_control_preset(control_preset or ("hils" if rig_preset else "sils"))
    if compensate and control.friction_compensation is None:
        raise ParameterError("--compensate: the control preset has no friction_compensation block")
    if rig_preset is None:
        return PresetSetup(ModeSetup(plant, control, compensate, EXACT_SENSORS), plant, plant_sources, None)
    rig_plant, imp, rig_sources = load_rig_preset(rig_preset, plant=plant)
    sensors = SensorNumeric(float(imp.column_encoder_counts_per_rev), float(imp.wheel_encoder_counts_per_rev),
                            round(imp.actuation_dead_time_s / control.sample_time_s))
    return PresetSetup(ModeSetup(rig_plant, control, compensate, sensors), plant, plant_sources, rig_sources)


def perturbed_rig(setup: ModeSetup, friction_scale: float, backlash_scale: float, dead_time_scale: float) -> ModeSetup:
    """``setup`` on a rig whose link friction (Coulomb and break-away), backlash and actuation dead time
    are scaled; the cascade and its friction compensation keep their nominal (identified) values.

    The dead time is rounded to whole controller ticks (the delay line's resolution).
    """
    plant = setup.plant.model_copy(
        update={
            "link_static_friction_n": setup.plant.link_static_friction_n * friction_scale,
            "link_coulomb_friction_n": setup.plant.link_coulomb_friction_n * friction_scale,
            "backlash_rad": setup.plant.backlash_rad * backlash_scale,
        }
    )
    sensors = setup.sensors._replace(dead_ticks=int(round(setup.sensors.dead_ticks * dead_time_scale)))
    return ModeSetup(plant, setup.control, setup.compensate, sensors)


def rail_share(setup: ModeSetup, traces: dict[str, np.ndarray]) -> float:
    """Fraction of the ticks with the applied voltage at the supply (the drive clips to it exactly, so
    a relative slack of 1e-9 separates the rail from any voltage off it)."""
    limit = setup.plant.supply_voltage_v
    return float(np.mean(np.abs(traces["motor_voltage_v"]) >= (1.0 - 1e-9) * limit))


def run_case(setup: ModeSetup, case: TrackingCase, duration_s: float = DURATION_S) -> dict[str, np.ndarray]:
    """Simulate one case; returns the traces of :func:`steering.simulate.simulate_tracking`."""
    dt = setup.control.sample_time_s
    time_s = np.arange(round(duration_s / dt)) * dt
    cascade = setup.control.numeric(setup.plant, compensate=setup.compensate)
    return simulate_tracking(case.reference(time_s), setup.plant.numeric(), cascade, setup.sensors)


def case_metrics(case: TrackingCase, traces: dict[str, np.ndarray]) -> dict[str, float | bool | None]:
    """The row of ``validation.json`` for one simulated case (without mode/signal labels)."""
    time_s = traces["time_s"]
    target = traces["wheel_angle_ref_rad"]
    response = traces["wheel_angle_rad"]
    stable = bool(np.all(np.isfinite(response))) and float(np.max(np.abs(response))) < 10.0 * float(
        np.max(np.abs(target))
    )
    rms_pct, max_pct = error_metrics(target, response)
    row: dict[str, float | bool | None] = {
        "stable": stable,
        "rms_error_pct": rms_pct,
        "max_error_pct": max_pct,
        "amplitude_error_pct": None,
        "delay_s": None,
        "rise_time_10_90_s": None,
        "overshoot_pct": None,
        "dead_time_s": None,
    }
    if case.kind == "step":
        amp = math.radians(case.amplitude_deg)
        steps = step_metrics(time_s, response, STEP_TIME_S, 0.0, amp)
        row.update({k: steps[k] for k in ("rise_time_10_90_s", "overshoot_pct", "dead_time_s")})
        row["amplitude_error_pct"] = 100.0 * (float(np.mean(response[time_s >= DURATION_S - 1.0])) / amp - 1.0)
    else:
        amplitude_error, delay = periodic_metrics(time_s, target, response, case.freq_hz)
        row["amplitude_error_pct"] = amplitude_error
        row["delay_s"] = delay
    return row
