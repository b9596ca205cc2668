"""Open-loop validation manoeuvres of paper section 3.3, compared with the paper's Table 2.

Each manoeuvre is a steering-wheel angle history imposed on the plant (motor at 0 V,
no aligning moment). The paper compares its model with its rig by two numbers (maximum
error in % of the rig's peak, difference of the RMS values in % of the rig's RMS) and
lists the RMS values of both in Table 2. Neither its steering-wheel histories nor its rig
data are published, so the model's RMS wheel angle is set beside Table 2's "actual" (rig)
and "sim" RMS values, with the difference in % of the rig's; Table 2 gives no unit (read
here as radians of road-wheel angle), and the manoeuvres are reconstructed from Figs. 7-10
(amplitude, frequency, timing), so the difference measures the reconstruction as much as
the model. The paper's own max-error and RMS-difference figures are reported beside them;
they compare its model with its rig and cannot be recomputed without the rig's data (a
user's rig log: ``foma validate --measured``, :mod:`steering.measured`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from steering.parameters import load_plant_preset
from steering.simulate import simulate_open_loop

DURATION_S = 10.0
DT_S = 1e-3

# paper section 3.3 and Table 2: (max error %, RMS actual, RMS sim, RMS difference %)
PAPER_TABLE2 = {
    "double_lane_change": (2.35, 0.331, 0.325, 1.69),
    "slalom": (1.81, 0.00253, 0.00257, 1.43),
    "step_steer_90": (3.23, 0.0715, 0.0719, 0.61),
    "step_steer_180": (3.07, 0.0772, 0.0778, 0.78),
}


@dataclass(frozen=True)
class Manoeuvre:
    """A steering-wheel angle history: ``kind`` in double_lane_change/slalom/step."""

    name: str
    kind: str
    amplitude_deg: float
    freq_hz: float = 0.5
    start_s: float = 1.0
    ramp_s: float = 0.2

    def steering_wheel_angle(self, time_s: np.ndarray) -> np.ndarray:
        """Steering-wheel angle [rad] at ``time_s``."""
        amp = math.radians(self.amplitude_deg)
        t = time_s - self.start_s
        period = 1.0 / self.freq_hz
        if self.kind == "step":
            return amp * np.clip(t / self.ramp_s, 0.0, 1.0)
        if self.kind == "slalom":
            return np.where((t >= 0.0) & (t <= 4.0 * period), amp * np.sin(2.0 * math.pi * self.freq_hz * t), 0.0)
        if self.kind == "double_lane_change":
            first = (t >= 0.0) & (t <= period)
            second_t = t - 2.0 * period
            second = (second_t >= 0.0) & (second_t <= period)
            wave = np.sin(2.0 * math.pi * self.freq_hz * t)
            return amp * (np.where(first, wave, 0.0) - np.where(second, wave, 0.0))
        raise ValueError(f"unknown manoeuvre kind {self.kind!r}")


MANOEUVRES = (
    Manoeuvre("double_lane_change", "double_lane_change", 90.0),
    Manoeuvre("slalom", "slalom", 90.0),
    Manoeuvre("step_steer_90", "step", 90.0),
    Manoeuvre("step_steer_180", "step", 180.0),
)


#: samples at the end of a step steer averaged for its steady wheel angle (the last 0.5 s; the wheel
#: mode has decayed 8 s after the step)
STEADY_SAMPLES = 500


def steering_ratio(steering_wheel_rad: np.ndarray, wheel_rad: np.ndarray, kind: str) -> float:
    """Steering-wheel angle per road-wheel angle [-] of an open-loop manoeuvre.

    A step: the held steering-wheel angle over the steady wheel angle (mean of the last
    :data:`STEADY_SAMPLES`), not over the overshoot peak. Other manoeuvres: the least-squares gain
    ``sum(sw^2) / sum(sw w)`` of the whole history.
    """
    if kind == "step":
        return float(steering_wheel_rad[-1] / np.mean(wheel_rad[-STEADY_SAMPLES:]))
    return float(np.dot(steering_wheel_rad, steering_wheel_rad) / np.dot(steering_wheel_rad, wheel_rad))


def table2_metrics(reference: np.ndarray, other: np.ndarray) -> dict[str, float]:
    """Paper Table 2 method: max |other - reference| and |RMS(other) - RMS(reference)|, in % of reference."""
    peak = float(np.max(np.abs(reference)))
    rms_ref = math.sqrt(float(np.mean(reference**2)))
    rms_other = math.sqrt(float(np.mean(other**2)))
    if peak <= 0.0 or rms_ref <= 0.0:
        raise ValueError("reference signal is identically zero")
    return {
        "max_error_pct": 100.0 * float(np.max(np.abs(other - reference))) / peak,
        "rms_reference": rms_ref,
        "rms_other": rms_other,
        "rms_difference_pct": 100.0 * abs(rms_other - rms_ref) / rms_ref,
    }


def run_open_loop_validation() -> tuple[list[dict], dict[str, dict[str, np.ndarray]]]:
    """Rows of ``validation.json`` ``open_loop`` and the model's traces."""
    model = load_plant_preset("paper")[0].numeric()
    time_s = np.arange(round(DURATION_S / DT_S)) * DT_S
    rows: list[dict] = []
    traces: dict[str, dict[str, np.ndarray]] = {}
    for m in MANOEUVRES:
        sw = m.steering_wheel_angle(time_s)
        model_run = simulate_open_loop(sw, model, DT_S)
        wheel = model_run["wheel_angle_rad"]
        paper = PAPER_TABLE2[m.name]
        rms = math.sqrt(float(np.mean(wheel**2)))
        peak_sw = float(np.max(np.abs(sw)))
        peak_wheel = float(np.max(np.abs(wheel)))
        ratio = steering_ratio(sw, wheel, m.kind)
        rows.append(
            {
                "maneuver": m.name,
                "peak_steering_wheel_deg": math.degrees(peak_sw),
                "peak_wheel_angle_deg": math.degrees(peak_wheel),
                "rms_wheel_angle_rad": rms,
                "steady_wheel_angle_deg": math.degrees(float(np.mean(wheel[-STEADY_SAMPLES:]))) if m.kind == "step"
                else None,
                "steering_ratio": ratio,
                "paper_rms_actual": paper[1],
                "paper_rms_sim": paper[2],
                "rms_difference_vs_paper_actual_pct": 100.0 * abs(rms - paper[1]) / paper[1],
                "paper_max_error_pct": paper[0],
                "paper_rms_difference_pct": paper[3],
            }
        )
        traces[m.name] = {
            "time_s": time_s,
            "steering_wheel_angle_rad": sw,
            "model": wheel,
            "paper": paper,
        }
    return rows, traces
