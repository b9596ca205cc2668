"""Rig logs synthesised on the emulated rig (the ``foma validate --measured`` / ``foma identify`` format).

The rig runs the closed-loop tracking of a wheel-angle command (:func:`steering.simulate.simulate_tracking`
with the set-up's cascade, encoders and dead time); the log records what a rig's DAQ would: the
command, the encoder readings of the road wheel and the column (floor to whole counts, as the ECU sees
them), the motor current and the applied voltage, each with white Gaussian logging noise
(:class:`LogNoise`, seeded).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from steering.experiments import ModeSetup
from steering.simulate import simulate_tracking

LOG_COLUMNS = ("time_s", "wheel_angle_cmd_rad", "wheel_angle_rad", "column_angle_rad", "motor_current_a",
               "motor_voltage_v")


class LogNoise(NamedTuple):
    """Standard deviations of the logging noise per channel (SI)."""

    angle_rad: float = 2.0e-4
    current_a: float = 0.5
    voltage_v: float = 0.05


#: default noise: 0.2 mrad on an angle (a tenth of the 2000-count encoder's count), 0.5 A on the current
#: (0.2 % of a 250 A shunt channel's range), 50 mV on the voltage (0.2 % of the 24 V supply)
DEFAULT_NOISE = LogNoise()


def _encoder(angle_rad: np.ndarray, counts_per_rev: float) -> np.ndarray:
    if counts_per_rev <= 0.0:
        return angle_rad
    step = 2.0 * math.pi / counts_per_rev
    return np.floor(angle_rad / step) * step


def synthesise_log(setup: ModeSetup, command_rad: np.ndarray, seed: int, noise: LogNoise = DEFAULT_NOISE) -> dict:
    """The rig's log of tracking ``command_rad`` (one value per controller tick) as :func:`read_measured_csv`
    returns it (SI arrays, ``input_kind`` ``wheel_angle_cmd``)."""
    traces = simulate_tracking(command_rad, setup.plant.numeric(),
                               setup.control.numeric(setup.plant, compensate=setup.compensate), setup.sensors)
    rng = np.random.default_rng(seed)
    n = command_rad.shape[0]
    return {
        "time_s": traces["time_s"],
        "input_kind": "wheel_angle_cmd",
        "input_rad": np.asarray(command_rad, dtype=float),
        "wheel_angle_rad": traces["wheel_angle_meas_rad"] + rng.normal(0.0, noise.angle_rad, n),
        "column_angle_rad": _encoder(traces["column_angle_rad"], setup.sensors.column_counts_per_rev)
        + rng.normal(0.0, noise.angle_rad, n),
        "motor_current_a": traces["motor_current_a"] + rng.normal(0.0, noise.current_a, n),
        "motor_voltage_v": traces["motor_voltage_v"] + rng.normal(0.0, noise.voltage_v, n),
    }


def write_log_csv(path: Path, log: dict) -> None:
    """Write a log of :func:`synthesise_log` as CSV with the :data:`LOG_COLUMNS` header."""
    data = np.column_stack([log["time_s"], log["input_rad"]] + [log[c] for c in LOG_COLUMNS[2:]])
    with Path(path).open("w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(LOG_COLUMNS) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.9g")
