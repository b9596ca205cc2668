"""Compiled per-tick step of the emulated rig's ECU and plant; state in preallocated arrays.

The tick is the tick of :func:`steering.simulate.run_tracking_loop` (same functions, same
order), with the rig's command conditioning and safety in front of it. Tick k at t_k:

1. sample the encoders at t_k;
2. if de-energising (``energise`` false): applied voltage 0, delay line cleared, the
   cascade left to be reset; if energising after being off: the rate-limited reference
   starts at the measured wheel angle and ``cascade_reset`` runs as at the start of a run;
3. rate limit, then clamp, the commanded angle -> reference r_k;
4. ``cascade_step`` -> voltage; the voltage enters the dead-time delay line;
5. ``out`` row: the samples, the command and the plant state at t_k;
6. ``rk4_hold`` over [t_k, t_k+1] with the delayed voltage held.

De-energised, the drive short-circuits the armature (0 V), as in
:func:`steering.simulate.simulate_open_loop`. The contactor acts at once: the dead
time models the DAQ/PWM command path, not the safety cut-out.
"""

from __future__ import annotations

import numpy as np

from scenarios.core.jit import kernel
from steering import plant as P
from steering.control import N_CONTROLLER_STATES, cascade_reset, cascade_step
from steering.integrator import rk4_hold
from steering.simulate import N_TRACE, encoder

# rig state indices (array ``rs``)
RS_ENERGISED = 0
RS_REFERENCE = 1
N_RIG_STATES = 2

# limits array ``lim``
LIM_ANGLE = 0
LIM_STEP = 1  # rate limit times the tick [rad per tick]
N_LIMITS = 2

# ``out`` holds one trace row in the column order of steering.simulate.TRACE_COLUMNS
OUT_WHEEL_MEAS = 3
OUT_COLUMN_MEAS = 11
OUT_VOLTAGE = 6
OUT_CURRENT = 8
N_OUT = N_TRACE + 1


@kernel
def rig_step(k, command_rad, energise, x, u, work, s, delay, rs, lim, p, c, sensors, n_substeps, out):
    """Advance the rig by one tick (see the module docstring); writes ``out`` (N_OUT)."""
    dt = c.sample_time_s
    wheel_meas = encoder(x[P.X_ROAD_WHEEL_ANGLE], sensors.wheel_counts_per_rev)
    column_meas = encoder(x[P.X_COLUMN_ANGLE], sensors.column_counts_per_rev)
    voltage = 0.0
    column_ref = 0.0
    comp = 0.0
    reference = rs[RS_REFERENCE]
    if energise:
        if rs[RS_ENERGISED] < 0.5:
            reference = wheel_meas
        step = command_rad - reference
        step = max(-lim[LIM_STEP], min(lim[LIM_STEP], step))
        reference = max(-lim[LIM_ANGLE], min(lim[LIM_ANGLE], reference + step))
        if rs[RS_ENERGISED] < 0.5:
            cascade_reset(s, reference, wheel_meas, column_meas, c)
            rs[RS_ENERGISED] = 1.0
        voltage, column_ref, comp = cascade_step(reference, wheel_meas, column_meas, c, s)
        for j in range(sensors.dead_ticks):
            delay[j] = delay[j + 1]
        delay[sensors.dead_ticks] = voltage
        applied = delay[0]
    else:
        rs[RS_ENERGISED] = 0.0
        for j in range(sensors.dead_ticks + 1):
            delay[j] = 0.0
        applied = 0.0
    rs[RS_REFERENCE] = reference
    u[P.U_VOLTAGE] = applied
    out[0] = k * dt
    out[1] = reference
    out[2] = x[P.X_ROAD_WHEEL_ANGLE]
    out[3] = wheel_meas
    out[4] = x[P.X_COLUMN_ANGLE]
    out[5] = column_ref
    out[6] = applied
    out[7] = comp
    out[8] = x[P.X_CURRENT]
    out[9] = P.torsion_bar_torque(x, p)
    out[10] = P.assist_torque(x, p)
    out[11] = column_meas
    rk4_hold(x, u, p, dt, n_substeps, work)


class RigStepState:
    """The preallocated arrays of one emulated rig (plant, controller, delay line, limits)."""

    def __init__(self, plant_numeric, cascade, sensors, angle_limit_rad, rate_limit_rad_per_s, x0=None):
        self.p = plant_numeric
        self.c = cascade
        self.sensors = sensors
        self.x = P.neutral_state(plant_numeric) if x0 is None else np.array(x0, dtype=float)
        self.u = np.zeros(P.N_INPUTS)
        self.work = np.zeros((5, P.N_STATES))
        self.s = np.zeros(N_CONTROLLER_STATES)
        self.delay = np.zeros(sensors.dead_ticks + 1)
        self.rs = np.zeros(N_RIG_STATES)
        self.lim = np.array([angle_limit_rad, rate_limit_rad_per_s * cascade.sample_time_s])
        self.out = np.zeros(N_OUT)
