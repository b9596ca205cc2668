"""Closed-loop position-tracking runs: cascade + plant, on the model or on the emulated rig.

Step order of one tick k (t_k = k dt), the same for every run:

1. sample the sensors at t_k (encoder quantisation on the rig; exact on the model);
2. controller tick: wheel reference r_k and the samples -> voltage command;
3. the command enters the actuation delay line (``dead_ticks`` ticks; 0 on the model);
4. the plant is integrated over [t_k, t_k+1] with the delayed command held (RK4 sub-steps);
5. the trace row k holds the samples, the command and the plant state at t_k.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from scenarios.core.jit import kernel, njit
from steering import plant as P
from steering.control import N_CONTROLLER_STATES, cascade_reset, cascade_step
from steering.integrator import DEFAULT_SUBSTEPS, rk4_hold

TRACE_COLUMNS = (
    "time_s",
    "wheel_angle_ref_rad",
    "wheel_angle_rad",
    "wheel_angle_meas_rad",
    "column_angle_rad",
    "column_angle_ref_rad",
    "motor_voltage_v",
    "compensation_voltage_v",
    "motor_current_a",
    "torsion_bar_torque_nm",
    "assist_torque_nm",
)
N_TRACE = len(TRACE_COLUMNS)


class SensorNumeric(NamedTuple):
    """Sensor and actuation imperfections in compiled form (0 counts: exact sensor)."""

    column_counts_per_rev: float
    wheel_counts_per_rev: float
    dead_ticks: int


EXACT_SENSORS = SensorNumeric(0.0, 0.0, 0)


@kernel
def encoder(angle, counts_per_rev):
    """Incremental-encoder reading of ``angle`` [rad] (floor to whole counts; 0: exact)."""
    if counts_per_rev <= 0.0:
        return angle
    step = 2.0 * math.pi / counts_per_rev
    return math.floor(angle / step) * step


@njit
def run_tracking_loop(wheel_ref, aligning_moment, x0, p, c, sensors, n_substeps):
    """Run the tracking loop over ``len(wheel_ref)`` ticks; returns (traces, final state)."""
    n = wheel_ref.shape[0]
    dt = c.sample_time_s
    x = x0.copy()
    u = np.zeros(P.N_INPUTS)
    work = np.zeros((5, P.N_STATES))
    s = np.zeros(N_CONTROLLER_STATES)
    traces = np.empty((n, N_TRACE))
    delay = np.zeros(sensors.dead_ticks + 1)
    cascade_reset(
        s,
        wheel_ref[0],
        encoder(x[P.X_ROAD_WHEEL_ANGLE], sensors.wheel_counts_per_rev),
        encoder(x[P.X_COLUMN_ANGLE], sensors.column_counts_per_rev),
        c,
    )
    for k in range(n):
        wheel_meas = encoder(x[P.X_ROAD_WHEEL_ANGLE], sensors.wheel_counts_per_rev)
        column_meas = encoder(x[P.X_COLUMN_ANGLE], sensors.column_counts_per_rev)
        voltage, column_ref, comp = cascade_step(wheel_ref[k], wheel_meas, column_meas, c, s)
        for j in range(sensors.dead_ticks):
            delay[j] = delay[j + 1]
        delay[sensors.dead_ticks] = voltage
        applied = delay[0]
        u[P.U_VOLTAGE] = applied
        u[P.U_ALIGNING_MOMENT] = aligning_moment[k]
        traces[k, 0] = k * dt
        traces[k, 1] = wheel_ref[k]
        traces[k, 2] = x[P.X_ROAD_WHEEL_ANGLE]
        traces[k, 3] = wheel_meas
        traces[k, 4] = x[P.X_COLUMN_ANGLE]
        traces[k, 5] = column_ref
        traces[k, 6] = applied
        traces[k, 7] = comp
        traces[k, 8] = x[P.X_CURRENT]
        traces[k, 9] = P.torsion_bar_torque(x, p)
        traces[k, 10] = P.assist_torque(x, p)
        rk4_hold(x, u, p, dt, n_substeps, work)
    return traces, x


def simulate_tracking(
    wheel_ref_rad: np.ndarray,
    plant,
    cascade,
    sensors: SensorNumeric = EXACT_SENSORS,
    aligning_moment_nm: np.ndarray | None = None,
    n_substeps: int = DEFAULT_SUBSTEPS,
    x0: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """Closed-loop tracking of ``wheel_ref_rad`` (one value per controller tick).

    ``plant`` is a PlantNumeric, ``cascade`` a CascadeNumeric. Returns the traces as a
    mapping of :data:`TRACE_COLUMNS` to arrays, plus ``final_state``.
    """
    ref = np.ascontiguousarray(wheel_ref_rad, dtype=float)
    moment = np.zeros_like(ref) if aligning_moment_nm is None else np.ascontiguousarray(aligning_moment_nm, float)
    start = P.neutral_state(plant) if x0 is None else np.asarray(x0, dtype=float)
    traces, final = run_tracking_loop(ref, moment, start, plant, cascade, sensors, int(n_substeps))
    out = {name: traces[:, i] for i, name in enumerate(TRACE_COLUMNS)}
    out["final_state"] = final
    return out


@njit
def run_open_loop(steering_wheel_angle, voltage, aligning_moment, imposed, x0, p, dt, n_substeps):
    """Inputs held per tick, no controller: road-wheel and column angle at every tick.

    ``imposed`` = 1.0 imposes ``steering_wheel_angle`` (paper section 3); 0.0 leaves the
    steering wheel free and ``steering_wheel_angle`` unused.
    """
    n = steering_wheel_angle.shape[0]
    x = x0.copy()
    u = np.zeros(P.N_INPUTS)
    u[P.U_IMPOSED] = imposed
    work = np.zeros((5, P.N_STATES))
    out = np.empty((n, 2))
    for k in range(n):
        out[k, 0] = x[P.X_ROAD_WHEEL_ANGLE]
        out[k, 1] = x[P.X_COLUMN_ANGLE]
        u[P.U_STEERING_WHEEL_ANGLE] = steering_wheel_angle[k]
        u[P.U_VOLTAGE] = voltage[k]
        u[P.U_ALIGNING_MOMENT] = aligning_moment[k]
        rk4_hold(x, u, p, dt, n_substeps, work)
    return out


def simulate_open_loop(
    steering_wheel_angle_rad: np.ndarray, plant, dt: float = 1e-3, n_substeps: int = DEFAULT_SUBSTEPS
) -> dict[str, np.ndarray]:
    """Road-wheel and column angle for an imposed steering-wheel angle history.

    The motor drive holds 0 V (armature short-circuited through the H-bridge), the tyre
    aligning moment is zero (wheel off the ground as on the paper's rig), one sample per
    ``dt``; the plant starts centred at rest.
    """
    sw = np.ascontiguousarray(steering_wheel_angle_rad, dtype=float)
    zeros = np.zeros_like(sw)
    out = run_open_loop(sw, zeros, zeros, 1.0, P.neutral_state(plant), plant, float(dt), int(n_substeps))
    return {
        "time_s": np.arange(sw.shape[0]) * dt,
        "steering_wheel_angle_rad": sw,
        "wheel_angle_rad": out[:, 0],
        "column_angle_rad": out[:, 1],
    }
