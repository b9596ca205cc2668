"""One tick of the steering actuator (cascade, dead-time delay line, plant), compiled once for every run.

The tracking runs (:func:`steering.simulate.run_tracking_loop`), the emulated rig's ECU
(:func:`hil.rig_step.rig_step`), the loaded step response that identifies the design model
(:func:`foma_control.actuator_model.loaded_step_response`) and the co-simulation loop
(:mod:`scenarios.runtime.loop`) step the actuator with these kernels over one
:class:`ActuatorState` (preallocated by :func:`new_actuator_state`). Tick k at t_k:

1. :func:`sample_sensors`: encoder readings of the road-wheel and column angles at t_k;
2. :func:`controller_tick`: ``cascade_step`` on the samples, the voltage through the delay line;
   returns (applied voltage [V], column reference [rad], compensation voltage [V]);
3. :func:`plant_advance`: the plant over [t_k, t_k + dt] with the applied voltage and an aligning
   moment held (RK4 sub-steps, :func:`steering.integrator.rk4_hold`).

:func:`controller_reset` starts the cascade at rest on the first samples. With exact sensors
(0 counts: the encoder returns the angle itself) and ``dead_ticks`` = 0 (a delay line of length 1
is the identity) the tick is the bare cascade and plant.

The co-simulation loop (step 5 and 9 of :mod:`scenarios.runtime.loop`) uses them as: exact sensors
and no dead time (``new_actuator_state(plant_state0, 0)``); the controller tick only on ticks
``k % actuator_ticks == 0``, its applied voltage held in between; the plant advanced every base
tick ``h`` by ``plant_advance(..., h, substeps)``, or, on the tick that holds a vehicle step's
mid-point, in two halves, ``plant_advance(..., 0.5 * h, substeps // 2)`` twice, so that the
road-wheel angle is known at t_k + h/2 for the vehicle's RK4. ``substeps`` is even (the scenario
schema checks it), so the sub-step ``(0.5 h) / (substeps / 2)`` equals ``h / substeps`` exactly in
floating point (halving is exact and both quotients are the correctly rounded h/n): the halves
integrate as one call over ``h`` does, bit for bit (``tests/test_steering_plant.py``; the cost of each
in ``scenarios/NOTES.md``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from scenarios.core.jit import kernel, njit
from steering import plant as P
from steering.control import N_CONTROLLER_STATES, cascade_reset, cascade_step
from steering.integrator import WORK_ROWS, rk4_hold


class SensorNumeric(NamedTuple):
    """Sensor and actuation imperfections in compiled form (0 counts: exact sensor)."""

    column_counts_per_rev: float
    wheel_counts_per_rev: float
    dead_ticks: int


EXACT_SENSORS = SensorNumeric(0.0, 0.0, 0)


class ActuatorState(NamedTuple):
    """The preallocated arrays of one steering actuator (modified in place by the kernels)."""

    x: np.ndarray  # plant state (steering.plant X_*)
    u: np.ndarray  # plant input (steering.plant U_*)
    work: np.ndarray  # (WORK_ROWS, N_STATES) scratch of rk4_hold
    s: np.ndarray  # cascade state (steering.control S_*)
    delay: np.ndarray  # dead-time delay line [V], dead_ticks + 1 entries, delay[0] is applied


@njit
def new_actuator_state(x0, dead_ticks):
    """A fresh :class:`ActuatorState` at plant state ``x0`` (copied), inputs zero, delay line of ``dead_ticks``."""
    return ActuatorState(x0.copy(), np.zeros(P.N_INPUTS), np.zeros((WORK_ROWS, P.N_STATES)),
                         np.zeros(N_CONTROLLER_STATES), np.zeros(dead_ticks + 1))


@kernel
def encoder(angle, counts_per_rev):
    """Incremental-encoder reading of ``angle`` [rad] (floor to whole counts; 0: exact)."""
    if counts_per_rev <= 0.0:
        return angle
    step = 2.0 * math.pi / counts_per_rev
    return math.floor(angle / step) * step


@kernel
def sample_sensors(act, sensors):
    """Readings (road-wheel angle [rad], column angle [rad]) of the plant state now."""
    return (encoder(act.x[P.X_ROAD_WHEEL_ANGLE], sensors.wheel_counts_per_rev),
            encoder(act.x[P.X_COLUMN_ANGLE], sensors.column_counts_per_rev))


@kernel
def controller_reset(act, wheel_ref_rad, wheel_meas_rad, column_meas_rad, c):
    """Cascade at rest on the first samples (:func:`steering.control.cascade_reset`)."""
    cascade_reset(act.s, wheel_ref_rad, wheel_meas_rad, column_meas_rad, c)


@kernel
def controller_tick(act, wheel_ref_rad, wheel_meas_rad, column_meas_rad, c):
    """Cascade tick on the samples, its voltage into the delay line.

    Returns (applied voltage [V], column reference [rad], compensation voltage [V]).
    """
    voltage, column_ref, comp = cascade_step(wheel_ref_rad, wheel_meas_rad, column_meas_rad, c, act.s)
    delay = act.delay
    dead_ticks = delay.shape[0] - 1
    for j in range(dead_ticks):
        delay[j] = delay[j + 1]
    delay[dead_ticks] = voltage
    return delay[0], column_ref, comp


@kernel
def clear_delay_line(act):
    """Drop the commands in flight (the drive de-energised)."""
    act.delay[:] = 0.0


@kernel
def plant_advance(act, p, voltage_v, aligning_moment_nm, dt_s, n_substeps):
    """Advance the plant over ``dt_s`` with the voltage and the aligning moment held, in ``n_substeps`` RK4 steps."""
    act.u[P.U_VOLTAGE] = voltage_v
    act.u[P.U_ALIGNING_MOMENT] = aligning_moment_nm
    rk4_hold(act.x, act.u, p, dt_s, n_substeps, act.work)
