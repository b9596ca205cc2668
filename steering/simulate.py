"""Closed-loop position-tracking runs: cascade + plant, on the model or on the emulated rig.

Step order of one tick k (t_k = k dt), the same for every run (the kernels of :mod:`steering.actuator`):

1. sample the sensors at t_k (encoder quantisation on the rig; exact on the model);
2. controller tick: wheel reference r_k and the samples -> voltage command;
3. the command enters the actuation delay line (``dead_ticks`` ticks; 0 on the model);
4. the plant is integrated over [t_k, t_k+1] with the delayed command held (RK4 sub-steps);
5. the trace row k holds the samples, the command and the plant state at t_k.
"""

from __future__ import annotations

import numpy as np

from scenarios.core.jit import kernel, njit
from steering import plant as P
from steering.actuator import (
    EXACT_SENSORS,
    SensorNumeric,
    controller_reset,
    controller_tick,
    new_actuator_state,
    plant_advance,
    sample_sensors,
)
from steering.integrator import DEFAULT_SUBSTEPS, WORK_ROWS, rk4_hold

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


@kernel
def write_trace_row(row, time_s, wheel_ref_rad, act, wheel_meas_rad, column_ref_rad, voltage_v, compensation_v, p):
    """Trace row (:data:`TRACE_COLUMNS`, the first :data:`N_TRACE` entries of ``row``) at ``time_s`` [s]."""
    x = act.x
    row[0] = time_s
    row[1] = wheel_ref_rad
    row[2] = x[P.X_ROAD_WHEEL_ANGLE]
    row[3] = wheel_meas_rad
    row[4] = x[P.X_COLUMN_ANGLE]
    row[5] = column_ref_rad
    row[6] = voltage_v
    row[7] = compensation_v
    row[8] = x[P.X_CURRENT]
    row[9] = P.torsion_bar_torque(x, p)
    row[10] = P.assist_torque(x, p)


@njit
def run_tracking_loop(wheel_ref, aligning_moment, x0, p, c, sensors, n_substeps):
    """Run the tracking loop over ``len(wheel_ref)`` ticks; returns (traces, final state)."""
    n = wheel_ref.shape[0]
    dt = c.sample_time_s
    act = new_actuator_state(x0, sensors.dead_ticks)
    traces = np.empty((n, N_TRACE))
    wheel_meas, column_meas = sample_sensors(act, sensors)
    controller_reset(act, wheel_ref[0], wheel_meas, column_meas, c)
    for k in range(n):
        wheel_meas, column_meas = sample_sensors(act, sensors)
        applied, column_ref, comp = controller_tick(act, wheel_ref[k], wheel_meas, column_meas, c)
        write_trace_row(traces[k], k * dt, wheel_ref[k], act, wheel_meas, column_ref, applied, comp, p)
        plant_advance(act, p, applied, aligning_moment[k], dt, n_substeps)
    return traces, act.x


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
    work = np.zeros((WORK_ROWS, P.N_STATES))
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
