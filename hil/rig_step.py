"""Compiled per-tick step of the emulated rig's ECU and plant; state in preallocated arrays.

The tick is the actuator tick of :mod:`steering.actuator` (as in
:func:`steering.simulate.run_tracking_loop`), with the rig's command conditioning and safety in
front of it. Tick k at t_k:

1. sample the encoders at t_k;
2. if de-energising (``energise`` false): applied voltage 0, delay line cleared, the
   cascade left to be reset; if energising after being off: the rate-limited reference
   starts at the measured wheel angle and the cascade is reset as at the start of a run;
3. rate limit, then clamp, the commanded angle -> reference r_k;
4. controller tick -> voltage; the voltage enters the dead-time delay line;
5. ``out`` row: the samples, the command and the plant state at t_k;
6. the plant over [t_k, t_k+1] with the delayed voltage and the load moment held.

De-energised, the drive short-circuits the armature (0 V), as in
:func:`steering.simulate.simulate_open_loop`. The contactor acts at once: the dead
time models the DAQ/PWM command path, not the safety cut-out.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from scenarios.core.jit import kernel
from steering import plant as P
from steering.actuator import (
    ActuatorState,
    SensorNumeric,
    clear_delay_line,
    controller_reset,
    controller_tick,
    new_actuator_state,
    plant_advance,
    sample_sensors,
)
from steering.control import CascadeNumeric
from steering.parameters import PlantNumeric
from steering.simulate import N_TRACE, write_trace_row

# rig state indices (array ``RigStepState.rig``)
RS_ENERGISED = 0
RS_REFERENCE = 1  # rate-limited, clamped wheel-angle reference [rad]
RS_LOAD_MOMENT = 2  # load simulator's moment on the road wheel [N m] (plant U_ALIGNING_MOMENT), held over a tick
N_RIG_STATES = 3

# ``out`` holds one trace row in the column order of steering.simulate.TRACE_COLUMNS, then the column reading
OUT_WHEEL_MEAS = 3
OUT_VOLTAGE = 6
OUT_CURRENT = 8
OUT_COLUMN_MEAS = N_TRACE
N_OUT = N_TRACE + 1


class RigLimits(NamedTuple):
    """The ECU's own limits on the commanded angle."""

    angle_rad: float
    step_rad: float  # rate limit times the tick [rad per tick]


class RigStepState(NamedTuple):
    """One emulated rig for :func:`rig_step`: its arrays (modified in place) and its settings."""

    actuator: ActuatorState
    rig: np.ndarray  # rig state (RS_*)
    out: np.ndarray  # the tick's trace row (N_OUT)
    limits: RigLimits
    plant: PlantNumeric
    cascade: CascadeNumeric
    sensors: SensorNumeric
    n_substeps: int


def new_rig_step_state(plant_numeric, cascade, sensors, angle_limit_rad, rate_limit_rad_per_s, n_substeps,
                       x0=None) -> RigStepState:
    """A rig at ``x0`` (default: the plant's neutral state), de-energised, no load moment."""
    start = P.neutral_state(plant_numeric) if x0 is None else np.asarray(x0, dtype=float)
    return RigStepState(
        actuator=new_actuator_state(start, sensors.dead_ticks),
        rig=np.zeros(N_RIG_STATES),
        out=np.zeros(N_OUT),
        limits=RigLimits(float(angle_limit_rad), rate_limit_rad_per_s * cascade.sample_time_s),
        plant=plant_numeric,
        cascade=cascade,
        sensors=sensors,
        n_substeps=int(n_substeps),
    )


@kernel
def rig_step(k, command_rad, energise, st):
    """Advance the rig ``st`` by tick ``k`` with the commanded angle [rad] (module docstring); writes ``st.out``."""
    act, rs, lim, c = st.actuator, st.rig, st.limits, st.cascade
    wheel_meas, column_meas = sample_sensors(act, st.sensors)
    column_ref = 0.0
    comp = 0.0
    reference = rs[RS_REFERENCE]
    if energise:
        if rs[RS_ENERGISED] < 0.5:
            reference = wheel_meas
        step = command_rad - reference
        step = max(-lim.step_rad, min(lim.step_rad, step))
        reference = max(-lim.angle_rad, min(lim.angle_rad, reference + step))
        if rs[RS_ENERGISED] < 0.5:
            controller_reset(act, reference, wheel_meas, column_meas, c)
            rs[RS_ENERGISED] = 1.0
        applied, column_ref, comp = controller_tick(act, reference, wheel_meas, column_meas, c)
    else:
        rs[RS_ENERGISED] = 0.0
        clear_delay_line(act)
        applied = 0.0
    rs[RS_REFERENCE] = reference
    write_trace_row(st.out, k * c.sample_time_s, reference, act, wheel_meas, column_ref, applied, comp, st.plant)
    st.out[OUT_COLUMN_MEAS] = column_meas
    plant_advance(act, st.plant, applied, rs[RS_LOAD_MOMENT], c.sample_time_s, st.n_substeps)
