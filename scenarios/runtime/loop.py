"""The co-simulation loop: one compiled, fixed-step, multi-rate loop for every scenario and variant.

Time is an integer tick ``k`` (``t_k = k h``, ``h`` = base step). Discrete blocks run when ``k`` is a
multiple of their period in ticks and hold their output in between (zero-order hold): the driver
(``driver_ticks``), the FOMA controller (``foma_ticks``) and the steering cascade (``actuator_ticks``).
The vehicle takes RK4 steps of ``loop.vehicle_steps[K]`` ticks from its step starts ``K`` (the
schedule of :mod:`scenarios.runtime.vehicle_steps`: the reference step, 5 ticks, outside recoil pulses
and friction changes, single ticks there; all single ticks with ``vehicle_integration: every_tick``
and on the HIL rig), or single ticks up to the next planned start where the SIL plant's aligning moment
is too curved to extrapolate over the planned step (:func:`aligning_curvature_nm` above
``loop.aligning_tolerance_nm``); the driver's, the FOMA's and the reference model's ticks are step
starts.

Step order of tick ``k`` in the vehicle step ``[t_K, t_K + H]``, ``H = m h`` (the only place it is
written down)::

    1. events: switch the road-friction segment whose start tick is k (the vehicle parameters; a
       segment starts on a step start);
    2. sensors: sample the vehicle state at t_K (exact at a step start k = K, where the driver and the
       FOMA read it; plus the pre-drawn noise of tick k) and the actuator's road-wheel angle at t_k
       (rig: the latest measured angle of the rig's feedback);
    3. driver tick (k % driver_ticks == 0): new driver road-wheel angle from the sensors;
    4. reference model at t_k (:func:`foma_control.runtime.reference_tick`: on a reference tick its
       vehicle, the current road segment's without loads at the vehicle's forward speed, takes one RK4
       step over the reference step (the driver's period) with the driver angle of tick k; in between,
       its cubic Hermite dense output);
       FOMA tick (k % foma_ticks == 0): errors against it, feedback + feedforward sample, rate and
       angle limits -> correction; command = driver + correction;
    5. actuator tick: SIL: cascade tick (k % actuator_ticks == 0, :func:`steering.actuator.controller_tick`)
       from the command and the plant's angles at t_k -> armature voltage; ideal: the road-wheel
       angle becomes the command at once; rig: the command is published for the host to send (the
       rig's ECU runs the cascade);
    6. at a step start (k = K): vehicle evaluation at t_k with the road-wheel angle and the recoil
       loads at t_k (RK4 stage 1, and the outputs: lateral acceleration, sideslip, aligning moment);
       the step's length m: the planned one, or 1 after the curvature check (SIL);
    7. trace row k: at a step start the vehicle's columns from the evaluation, and the rows inside the
       step that ended here, now that its end derivative is known (:func:`fill_step_rows`: cubic
       Hermite state, the derivative at the end with that step's own road-wheel angle); every tick the
       other columns at t_k; after row n the loop ends;
    8. steering plant over [t_k, t_k+1] (SIL): voltage held, aligning moment held at its value
       extrapolated to t_k + h/2 from the latest vehicle evaluations (a one-tick step: linear from the
       last two, M_K + (M_K - M_K-1)/2; a coarse step: quadratic through the last three), RK4 sub-steps
       (:func:`steering.actuator.plant_advance`), in two halves on the tick that holds the step's mid-point
       t_K + H/2 so the road-wheel angle is known there (the same sub-steps: halving is exact), else in one
       call (rig: the measured angle held; ideal: the command);
    9. at the step's last tick (k + 1 = K + m): vehicle RK4 over [t_K, t_K + H] with the road-wheel
       angle at t_K, t_K + H/2 and t_K + H and the recoil loads (exact shot times, stabilised turret at
       the stage's heading) evaluated at the stage times; stages 2-4 compute derivatives only
       (:func:`vehicle.model.derivatives_into`: no aligning moments).

With one step per tick (m = 1 everywhere) this is the single-rate scheme, operation for operation.
Shots start on ticks (checked by :mod:`scenarios.runtime.resolve`), so no pulse edge falls inside a step.
Nothing is allocated inside the tick loop; all scratch arrays are created once per run
(:func:`loop_workspace`, a :class:`LoopWorkspace`). :func:`run_loop` is :func:`loop_start` then one
:func:`loop_tick` per tick over a :class:`LoopArgs`; the HIL host calls the same :func:`loop_tick`
from its real-time loop (one model definition; one vehicle step per tick, so every row is complete
when its tick returns). The loads and the road-wheel angle enter the vehicle through
:func:`scenarios.runtime.coupling.vehicle_inputs_into`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from firing.loadpath import FX, FY, MZ, firing_loads_into
from foma_control.design import E_WHEEL, N_ERRORS
from foma_control.driver import N_DRIVER_STATES, driver_reset, driver_step
from foma_control.runtime import (
    N_REFERENCE_KINEMATICS,
    R_HEADING,
    R_X,
    R_Y,
    controller_step,
    fill_errors,
    lateral_error,
    reference_tick,
    reference_work,
    wrap,
)
from scenarios.core.dense_output import hermite, hermite_rate
from scenarios.core.jit import kernel, njit
from scenarios.runtime.columns import COL
from scenarios.runtime.coupling import vehicle_inputs_into
from steering import plant as SP
from steering.actuator import ActuatorState, controller_reset, controller_tick, new_actuator_state, plant_advance
from vehicle import model as VM

ACTUATOR_SIL = 0
ACTUATOR_IDEAL = 1
ACTUATOR_RIG = 2  # the HIL rig over CAN: the road-wheel angle is an input of the tick

#: column index of each trace column by name (compile-time constants of the loop)
C_TIME_S = COL["time_s"]
C_X_M = COL["x_m"]
C_Y_M = COL["y_m"]
C_HEADING_RAD = COL["heading_rad"]
C_LATERAL_VELOCITY_M_S = COL["lateral_velocity_m_s"]
C_YAW_RATE_RAD_S = COL["yaw_rate_rad_s"]
C_YAW_RATE_REF_RAD_S = COL["yaw_rate_ref_rad_s"]
C_SIDESLIP_RAD = COL["sideslip_rad"]
C_LATERAL_ACCEL_M_S2 = COL["lateral_accel_m_s2"]
C_DRIVER_WHEEL_ANGLE_RAD = COL["driver_wheel_angle_rad"]
C_FOMA_CORRECTION_RAD = COL["foma_correction_rad"]
C_WHEEL_ANGLE_CMD_RAD = COL["wheel_angle_cmd_rad"]
C_WHEEL_ANGLE_RAD = COL["wheel_angle_rad"]
C_COLUMN_ANGLE_RAD = COL["column_angle_rad"]
C_MOTOR_VOLTAGE_V = COL["motor_voltage_v"]
C_MOTOR_CURRENT_A = COL["motor_current_a"]
C_RECOIL_FORCE_N = COL["recoil_force_n"]
C_DIST_FX_N = COL["dist_fx_n"]
C_DIST_FY_N = COL["dist_fy_n"]
C_DIST_MZ_NM = COL["dist_mz_nm"]
C_HEADING_REF_RAD = COL["heading_ref_rad"]
C_HEADING_DEV_RAD = COL["heading_dev_rad"]
C_LATERAL_DEV_M = COL["lateral_dev_m"]
C_X_REF_M = COL["x_ref_m"]
C_Y_REF_M = COL["y_ref_m"]
C_LATERAL_VELOCITY_REF_M_S = COL["lateral_velocity_ref_m_s"]
C_ALIGNING_MOMENT_NM = COL["aligning_moment_nm"]
C_FOMA_CORRECTION_RAW_RAD = COL["foma_correction_raw_rad"]

# noise columns
NOISE_YAW_RATE = 0
NOISE_HEADING = 1
NOISE_LATERAL_VELOCITY = 2
NOISE_X = 3
NOISE_Y = 4
N_NOISE = 5


#: scalar state of the loop between ticks (array ``scalars`` of the workspace)
SV_SEGMENT = 0
SV_DRIVER_ANGLE = 1
SV_CORRECTION = 2
SV_RAW = 3
SV_VOLTAGE = 4
SV_HELD_WHEEL = 5
SV_ALIGNING = 6           # aligning moment of the latest vehicle evaluation (the current step's start) [N m]
SV_ALIGNING_PREV = 7      # aligning moment of the evaluation before it [N m]
SV_ALIGNING_PREV_TICK = 8  # tick of that evaluation (-1: none yet)
SV_STEP_START = 9         # tick of the current vehicle step's start
SV_STEP_TICKS = 10        # its length in ticks
SV_WHEEL_MID = 11         # road-wheel angle at its mid-point [rad]
SV_ALIGNING_PREV2 = 12    # aligning moment of the evaluation before SV_ALIGNING_PREV [N m]
SV_ALIGNING_PREV2_TICK = 13  # its tick (-1: none yet)
SV_WHEEL_END = 14         # road-wheel angle at the end of the last vehicle step, as its RK4 used it [rad]
SV_VEHICLE_STEPS = 15     # vehicle RK4 steps taken so far
N_SV = 16

#: the per-tick port of an external actuator (array ``io`` of the workspace): inputs set before the tick, outputs after
IO_WHEEL_IN = 0        # in (rig): measured road-wheel angle [rad], held over the tick
IO_CORRECTION_SCALE = 1  # in: factor on the FOMA correction (1; ramped to 0 in a safe state)
IO_COMMAND = 2         # out: road-wheel angle command of tick k [rad]
IO_ALIGNING = 3        # out: aligning moment at t_k [N m] (the plant's U_ALIGNING_MOMENT convention)
N_IO = 4


class LoopArgs(NamedTuple):
    """Everything one run of the loop reads (built by :func:`scenarios.runtime.compose.build_closed_loop`).

    Periods are whole numbers of base steps; ``vehicle_params`` holds one compiled vehicle parameter
    set per road-friction segment, the segment ``i`` starting at tick ``friction_ticks[i]``.
    """

    n_ticks: int                 # ticks of the run (the traces have n_ticks + 1 rows)
    step_s: float                # base step h [s]
    driver_ticks: int            # driver period in base steps
    foma_ticks: int              # FOMA controller period in base steps
    actuator_ticks: int          # steering cascade period in base steps
    substeps: int                # RK4 sub-steps of the steering plant per base step (even)
    vehicle_steps: np.ndarray    # ticks of the vehicle RK4 step planned from each tick (int64, n_ticks + 1;
    #                              0 inside a step; scenarios.runtime.vehicle_steps; all 1: single-rate)
    aligning_tolerance_nm: float  # SIL: a planned coarse step runs as single ticks above this indicator [N m]
    vehicle_params: tuple        # VehicleNumeric per road-friction segment
    friction_ticks: np.ndarray   # start tick of each segment (int64, first 0)
    vehicle_state0: np.ndarray   # vehicle state at t = 0
    actuator_kind: int           # ACTUATOR_SIL, ACTUATOR_IDEAL or ACTUATOR_RIG
    plant: tuple                 # steering.plant.PlantNumeric
    cascade: tuple               # steering.control.CascadeNumeric
    plant_state0: np.ndarray     # steering plant state at t = 0
    aligning_index: int          # vehicle output that loads the steering (whole steering or per wheel)
    recoil: tuple                # firing.RecoilNumeric
    turret: tuple                # firing.TurretNumeric
    driver: tuple                # foma_control.driver.DriverNumeric
    reference: tuple             # foma_control.runtime.ReferenceNumeric
    controller: tuple            # foma_control.runtime.ControllerNumeric
    noise: np.ndarray            # sensor noise, (n_ticks + 1, N_NOISE)


class LoopWorkspace(NamedTuple):
    """The arrays a run of the loop writes, allocated once by :func:`loop_workspace`."""

    vehicle_state: np.ndarray        # VM.N_STATES
    vehicle_input: np.ndarray        # VM.N_INPUTS
    vehicle_output: np.ndarray       # VM.N_OUTPUTS at t_k
    vehicle_output_scratch: np.ndarray  # VM.N_OUTPUTS of the RK4 stages 2-4
    k1: np.ndarray                   # RK4 stage derivatives of the vehicle
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    vehicle_stage: np.ndarray        # vehicle state at an RK4 stage
    step_state: np.ndarray           # vehicle state at the current step's start (dense output)
    step_rate: np.ndarray            # its derivative (the step's first stage)
    dense_kinematics: np.ndarray     # reference heading and position of a row filled by the dense output
    loads: np.ndarray                # firing loads at the CG (firing.loadpath layout)
    actuator: ActuatorState          # steering plant, cascade and delay line (SIL; exact sensors, no dead time)
    driver_state: np.ndarray
    driver_delay: np.ndarray         # driver reaction-delay line
    reference_state: np.ndarray      # reference model state (foma_control.runtime R_* layout)
    reference_scratch: tuple         # foma_control.runtime.ReferenceWork
    reference_kinematics: np.ndarray  # reference heading and position (R_* layout)
    controller_state: np.ndarray     # FOMA feedback controller state
    controller_scratch: np.ndarray
    errors: np.ndarray               # FOMA error vector (foma_control.design E_* layout)
    scalars: np.ndarray              # SV_* values held between ticks
    io: np.ndarray                   # IO_* port of an external actuator


@njit
def loop_workspace(loop):
    """Every array a run of ``loop`` (:class:`LoopArgs`) needs, allocated once."""
    n_ctrl = max(loop.controller.a.shape[0], loop.controller.preview.a.shape[0])
    return LoopWorkspace(
        loop.vehicle_state0.copy(), np.zeros(VM.N_INPUTS), np.zeros(VM.N_OUTPUTS), np.zeros(VM.N_OUTPUTS),
        np.zeros(VM.N_STATES), np.zeros(VM.N_STATES), np.zeros(VM.N_STATES), np.zeros(VM.N_STATES),
        np.zeros(VM.N_STATES), np.zeros(VM.N_STATES), np.zeros(VM.N_STATES), np.zeros(N_REFERENCE_KINEMATICS),
        np.zeros(6),
        new_actuator_state(loop.plant_state0, 0),
        np.zeros(N_DRIVER_STATES), np.zeros(max(loop.driver.delay_ticks, 1)),
        loop.reference.x0.copy(), reference_work(loop.reference.actuator_c.shape[0]), np.zeros(N_REFERENCE_KINEMATICS),
        np.zeros(n_ctrl), np.zeros(n_ctrl), np.zeros(N_ERRORS),
        np.zeros(N_SV), np.zeros(N_IO),
    )


@kernel
def loop_start(loop, ws):
    """State at time zero (before tick 0): driver and, for SIL, the cascade reset; io defaults."""
    xs = ws.actuator.x
    driver_reset(ws.driver_state, ws.driver_delay, 0.0)
    if loop.actuator_kind == ACTUATOR_SIL:
        controller_reset(ws.actuator, 0.0, xs[SP.X_ROAD_WHEEL_ANGLE], xs[SP.X_COLUMN_ANGLE], loop.cascade)
    ws.io[IO_WHEEL_IN] = xs[SP.X_ROAD_WHEEL_ANGLE]
    ws.io[IO_CORRECTION_SCALE] = 1.0
    ws.scalars[SV_ALIGNING_PREV_TICK] = -1.0
    ws.scalars[SV_ALIGNING_PREV2_TICK] = -1.0


@kernel
def loop_tick(k, loop, ws, traces):
    """Tick ``k`` (steps 1-9 of the module docstring); writes trace row k (its vehicle columns at the end
    of the vehicle step that contains it), advances to t_k+1 if k < n.

    ``ACTUATOR_RIG``: step 2 reads the road-wheel angle from ``io[IO_WHEEL_IN]`` (the rig's
    feedback), step 5 only publishes the command in ``io[IO_COMMAND]`` (and the aligning moment in
    ``io[IO_ALIGNING]``), step 8 holds the measured angle over the step (no plant on the host).
    """
    xv, uv, yv, k1, xs, loads, sv, io = (ws.vehicle_state, ws.vehicle_input, ws.vehicle_output, ws.k1,
                                         ws.actuator.x, ws.loads, ws.scalars, ws.io)
    kin = ws.reference_kinematics
    noise = loop.noise
    h = loop.step_s
    nan = np.nan
    sil = loop.actuator_kind == ACTUATOR_SIL
    rig = loop.actuator_kind == ACTUATOR_RIG
    t = k * h
    # 1. events
    seg = int(sv[SV_SEGMENT])
    n_seg = loop.friction_ticks.shape[0]
    while seg + 1 < n_seg and loop.friction_ticks[seg + 1] <= k:
        seg += 1
    sv[SV_SEGMENT] = seg
    p = loop.vehicle_params[seg]
    # 2. sensors
    speed = xv[VM.FORWARD_SPEED]
    r_m = xv[VM.YAW_RATE] + noise[k, NOISE_YAW_RATE]
    psi_m = xv[VM.HEADING] + noise[k, NOISE_HEADING]
    v_m = xv[VM.LATERAL_VELOCITY] + noise[k, NOISE_LATERAL_VELOCITY]
    x_m = xv[VM.WORLD_X] + noise[k, NOISE_X]
    y_m = xv[VM.WORLD_Y] + noise[k, NOISE_Y]
    if sil:
        wheel_m = xs[SP.X_ROAD_WHEEL_ANGLE]
    elif rig:
        wheel_m = io[IO_WHEEL_IN]
    else:
        wheel_m = sv[SV_HELD_WHEEL]
    # 3. driver
    if k % loop.driver_ticks == 0:
        sv[SV_DRIVER_ANGLE] = driver_step(t, x_m, y_m, psi_m, speed, loop.driver, ws.driver_state, ws.driver_delay)
    driver_angle = sv[SV_DRIVER_ANGLE]
    # 4. FOMA
    v_ref, r_ref, wheel_ref = reference_tick(k, ws.reference_state, kin, loop.reference, p, driver_angle, speed,
                                             ws.reference_scratch)
    if k % loop.foma_ticks == 0:
        e = ws.errors
        fill_errors(e, v_m, r_m, psi_m, x_m, y_m, wheel_m, v_ref, r_ref, wheel_ref, kin)
        if loop.controller.wheel_error_used == 0.0:
            e[E_WHEEL] = 0.0
        sv[SV_CORRECTION], sv[SV_RAW] = controller_step(ws.controller_state, e, k // loop.foma_ticks,
                                                        sv[SV_CORRECTION], loop.controller, ws.controller_scratch)
    correction = sv[SV_CORRECTION] * io[IO_CORRECTION_SCALE]
    raw = sv[SV_RAW]
    command = driver_angle + correction
    # 5. actuator
    if sil:
        if k % loop.actuator_ticks == 0:
            sv[SV_VOLTAGE], _, _ = controller_tick(ws.actuator, command, xs[SP.X_ROAD_WHEEL_ANGLE],
                                                   xs[SP.X_COLUMN_ANGLE], loop.cascade)
        delta0 = xs[SP.X_ROAD_WHEEL_ANGLE]
    elif rig:
        delta0 = wheel_m
    else:
        sv[SV_HELD_WHEEL] = command
        delta0 = command
    io[IO_COMMAND] = command
    voltage = sv[SV_VOLTAGE]
    # 6. vehicle evaluation at a step start
    step_start = k == 0 or k == int(sv[SV_STEP_START]) + int(sv[SV_STEP_TICKS])
    row = traces[k]
    if step_start:
        force = vehicle_inputs_into(t, xv[VM.HEADING], delta0, loop.recoil, loop.turret, loads, uv)
        VM.evaluate_into(t, xv, uv, p, k1, yv)
        aligning = yv[loop.aligning_index]
        io[IO_ALIGNING] = aligning
        # 7. trace row k (vehicle columns from the evaluation)
        write_vehicle_columns(row, xv[VM.WORLD_X], xv[VM.WORLD_Y], xv[VM.HEADING], xv[VM.LATERAL_VELOCITY],
                              xv[VM.YAW_RATE], yv[VM.OUT_SIDESLIP], yv[VM.OUT_LATERAL_ACCEL], aligning, force, loads,
                              kin)
        previous_start = int(sv[SV_STEP_START])
        if k > 0:
            sv[SV_ALIGNING_PREV2] = sv[SV_ALIGNING_PREV]
            sv[SV_ALIGNING_PREV2_TICK] = sv[SV_ALIGNING_PREV_TICK]
            sv[SV_ALIGNING_PREV] = sv[SV_ALIGNING]
            sv[SV_ALIGNING_PREV_TICK] = previous_start
        sv[SV_ALIGNING] = aligning
        if k - previous_start > 1:
            rate_end, aligning_end = k1, aligning
            if delta0 != sv[SV_WHEEL_END]:  # the angle jumped at t_k (ideal actuator): the step's own end data
                vehicle_inputs_into(t, xv[VM.HEADING], sv[SV_WHEEL_END], loop.recoil, loop.turret, loads, uv)
                VM.evaluate_into(t, xv, uv, p, ws.k2, ws.vehicle_output_scratch)
                rate_end, aligning_end = ws.k2, ws.vehicle_output_scratch[loop.aligning_index]
            fill_step_rows(traces, previous_start, k, rate_end, aligning_end, sil, loop, ws)
        for i in range(VM.N_STATES):
            ws.step_state[i] = xv[i]
            ws.step_rate[i] = k1[i]
        sv[SV_STEP_START] = k
        planned = loop.vehicle_steps[k]
        if planned > 1 and sil and aligning_curvature_nm(sv, k, planned) > loop.aligning_tolerance_nm:
            planned = 1  # the plant's moment too curved to extrapolate over the step: single ticks to the next
        sv[SV_STEP_TICKS] = max(planned, 1)
    # 7. trace row k (the rest; inside a vehicle step the vehicle columns follow at its end)
    row[C_TIME_S] = t
    row[C_YAW_RATE_REF_RAD_S] = r_ref
    row[C_DRIVER_WHEEL_ANGLE_RAD] = driver_angle
    row[C_FOMA_CORRECTION_RAD] = correction
    row[C_WHEEL_ANGLE_CMD_RAD] = command
    row[C_WHEEL_ANGLE_RAD] = delta0
    if sil:
        row[C_COLUMN_ANGLE_RAD] = xs[SP.X_COLUMN_ANGLE]
        row[C_MOTOR_VOLTAGE_V] = voltage
        row[C_MOTOR_CURRENT_A] = xs[SP.X_CURRENT]
    else:
        row[C_COLUMN_ANGLE_RAD] = nan
        row[C_MOTOR_VOLTAGE_V] = nan
        row[C_MOTOR_CURRENT_A] = nan
    row[C_HEADING_REF_RAD] = kin[R_HEADING]
    row[C_X_REF_M] = kin[R_X]
    row[C_Y_REF_M] = kin[R_Y]
    row[C_LATERAL_VELOCITY_REF_M_S] = v_ref
    row[C_FOMA_CORRECTION_RAW_RAD] = raw
    if k == loop.n_ticks:
        return
    # 8. steering plant
    start = int(sv[SV_STEP_START])
    m = int(sv[SV_STEP_TICKS])
    j = k - start
    if sil:
        half_sub = loop.substeps // 2
        prev_tick = sv[SV_ALIGNING_PREV_TICK]
        latest = sv[SV_ALIGNING]
        hold = latest
        if prev_tick >= 0.0:
            hold = latest + (latest - sv[SV_ALIGNING_PREV]) * ((j + 0.5) / (start - prev_tick))
            if m > 1:
                hold += aligning_quadratic_term_nm(sv, start, j + 0.5)
        if 2 * j + 1 == m:  # the step's mid-point inside this tick: two halves
            plant_advance(ws.actuator, loop.plant, voltage, hold, 0.5 * h, half_sub)
            sv[SV_WHEEL_MID] = xs[SP.X_ROAD_WHEEL_ANGLE]
            plant_advance(ws.actuator, loop.plant, voltage, hold, 0.5 * h, half_sub)
        else:  # the same sub-steps in one call
            plant_advance(ws.actuator, loop.plant, voltage, hold, h, loop.substeps)
        delta_end = xs[SP.X_ROAD_WHEEL_ANGLE]
    else:
        delta_end = delta0 if rig else command
        if 2 * j + 1 == m:
            sv[SV_WHEEL_MID] = delta_end
    if 2 * j + 2 == m:
        sv[SV_WHEEL_MID] = delta_end
    # 9. vehicle RK4 at the step's last tick
    if j + 1 == m:
        sv[SV_WHEEL_END] = delta_end
        sv[SV_VEHICLE_STEPS] += 1.0
        vehicle_rk4_rest(start * h, m * h, sv[SV_WHEEL_MID], delta_end, loop.recoil, loop.turret, p, ws)


@kernel
def aligning_quadratic_term_nm(sv, k, reach):
    """The aligning moment's quadratic through the last three evaluations (the latest at tick ``k``), its term
    beyond the linear ``reach`` ticks after ``k`` [N m]; 0 with fewer than three evaluations."""
    prev_tick = sv[SV_ALIGNING_PREV_TICK]
    prev2_tick = sv[SV_ALIGNING_PREV2_TICK]
    if prev2_tick < 0.0:
        return 0.0
    s1 = (sv[SV_ALIGNING] - sv[SV_ALIGNING_PREV]) / (k - prev_tick)
    s0 = (sv[SV_ALIGNING_PREV] - sv[SV_ALIGNING_PREV2]) / (prev_tick - prev2_tick)
    return (s1 - s0) / (k - prev2_tick) * reach * (k + reach - prev_tick)


@kernel
def aligning_curvature_nm(sv, k, m):
    """Error indicator [N m] of extrapolating the aligning moment over a step of ``m`` ticks from tick ``k``
    (the latest evaluation): the quadratic's term beyond the linear at the step's last plant mid-point
    (:func:`aligning_quadratic_term_nm`)."""
    return abs(aligning_quadratic_term_nm(sv, k, m - 0.5))


@kernel
def write_vehicle_columns(row, x_m, y_m, heading_rad, lateral_velocity_m_s, yaw_rate_rad_s, sideslip_rad,
                          lateral_accel_m_s2, aligning_nm, force_n, loads, kin):
    """The vehicle's columns of a trace row: state, outputs, firing loads and the deviations from ``kin``."""
    row[C_X_M] = x_m
    row[C_Y_M] = y_m
    row[C_HEADING_RAD] = heading_rad
    row[C_LATERAL_VELOCITY_M_S] = lateral_velocity_m_s
    row[C_YAW_RATE_RAD_S] = yaw_rate_rad_s
    row[C_SIDESLIP_RAD] = sideslip_rad
    row[C_LATERAL_ACCEL_M_S2] = lateral_accel_m_s2
    row[C_ALIGNING_MOMENT_NM] = aligning_nm
    row[C_RECOIL_FORCE_N] = force_n
    row[C_DIST_FX_N] = loads[FX]
    row[C_DIST_FY_N] = loads[FY]
    row[C_DIST_MZ_NM] = loads[MZ]
    row[C_HEADING_DEV_RAD] = wrap(heading_rad - kin[R_HEADING])
    row[C_LATERAL_DEV_M] = lateral_error(x_m, y_m, kin)


@kernel
def fill_step_rows(traces, start, end, rate_end, aligning_end, smooth_wheel, loop, ws):
    """The vehicle columns of rows ``start+1 .. end-1`` inside the vehicle step ``[t_start, t_end]``.

    State: cubic Hermite on the step's ends (:mod:`scenarios.core.dense_output`; ``ws.step_state``,
    ``ws.step_rate`` at the start, ``ws.vehicle_state`` and ``rate_end`` at the end: the derivative with
    the step's own road-wheel angle); lateral acceleration ``dv_y/dt + u r`` with the Hermite's rate,
    sideslip ``atan2(v_y, u)``; aligning moment linear between the step's two evaluations
    (``aligning_end`` [N m] at ``end``), with ``smooth_wheel`` (the plant's angle: the moment is smooth
    across step starts) the quadratic through them and the evaluation before
    (:func:`aligning_quadratic_term_nm` from ``end``); firing loads at the row's time and interpolated
    heading; deviations from the reference stored in the row.
    The scalars already hold ``end``'s evaluation as the latest, ``start``'s as the one before.
    """
    x0, f0, x1, f1, kin, sv = ws.step_state, ws.step_rate, ws.vehicle_state, rate_end, ws.dense_kinematics, ws.scalars
    m = end - start
    step = m * loop.step_s
    aligning_start = sv[SV_ALIGNING_PREV]
    slope = (aligning_end - aligning_start) / m
    for j in range(1, m):
        theta = j / m
        k = start + j
        row = traces[k]
        x_m = hermite(theta, step, x0[VM.WORLD_X], f0[VM.WORLD_X], x1[VM.WORLD_X], f1[VM.WORLD_X])
        y_m = hermite(theta, step, x0[VM.WORLD_Y], f0[VM.WORLD_Y], x1[VM.WORLD_Y], f1[VM.WORLD_Y])
        psi = hermite(theta, step, x0[VM.HEADING], f0[VM.HEADING], x1[VM.HEADING], f1[VM.HEADING])
        v = hermite(theta, step, x0[VM.LATERAL_VELOCITY], f0[VM.LATERAL_VELOCITY], x1[VM.LATERAL_VELOCITY],
                    f1[VM.LATERAL_VELOCITY])
        v_rate = hermite_rate(theta, step, x0[VM.LATERAL_VELOCITY], f0[VM.LATERAL_VELOCITY],
                              x1[VM.LATERAL_VELOCITY], f1[VM.LATERAL_VELOCITY])
        r = hermite(theta, step, x0[VM.YAW_RATE], f0[VM.YAW_RATE], x1[VM.YAW_RATE], f1[VM.YAW_RATE])
        u = hermite(theta, step, x0[VM.FORWARD_SPEED], f0[VM.FORWARD_SPEED], x1[VM.FORWARD_SPEED],
                    f1[VM.FORWARD_SPEED])
        force = firing_loads_into(k * loop.step_s, psi, loop.recoil, loop.turret, ws.loads)
        kin[R_X] = row[C_X_REF_M]
        kin[R_Y] = row[C_Y_REF_M]
        kin[R_HEADING] = row[C_HEADING_REF_RAD]
        aligning = aligning_start + j * slope
        if smooth_wheel:
            aligning += aligning_quadratic_term_nm(sv, end, j - m)
        write_vehicle_columns(row, x_m, y_m, psi, v, r, math.atan2(v, u), v_rate + u * r, aligning, force,
                              ws.loads, kin)


@kernel
def vehicle_rk4_rest(t, h, delta_mid, delta_end, recoil, turret, p, ws):
    """Stages 2-4 of the vehicle's RK4 step over [t, t + h] after stage 1 (``ws.k1``), then the update.

    The road-wheel angle is ``delta_mid`` at the mid-step stages and ``delta_end`` at the last; the
    recoil loads are evaluated at each stage's time and heading.
    """
    xv, uv, xt, loads, yscr = ws.vehicle_state, ws.vehicle_input, ws.vehicle_stage, ws.loads, ws.vehicle_output_scratch
    k1, k2, k3, k4 = ws.k1, ws.k2, ws.k3, ws.k4
    n = VM.N_STATES
    for i in range(n):
        xt[i] = xv[i] + 0.5 * h * k1[i]
    vehicle_inputs_into(t + 0.5 * h, xt[VM.HEADING], delta_mid, recoil, turret, loads, uv)
    VM.derivatives_into(t + 0.5 * h, xt, uv, p, k2, yscr)
    for i in range(n):
        xt[i] = xv[i] + 0.5 * h * k2[i]
    vehicle_inputs_into(t + 0.5 * h, xt[VM.HEADING], delta_mid, recoil, turret, loads, uv)
    VM.derivatives_into(t + 0.5 * h, xt, uv, p, k3, yscr)
    for i in range(n):
        xt[i] = xv[i] + h * k3[i]
    vehicle_inputs_into(t + h, xt[VM.HEADING], delta_end, recoil, turret, loads, uv)
    VM.derivatives_into(t + h, xt, uv, p, k4, yscr)
    for i in range(n):
        xv[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def run_loop(loop, traces):
    """Run ``loop`` (:class:`LoopArgs`); fills ``traces`` (``n_ticks + 1`` rows, ``ALL_COLUMNS`` of
    :mod:`scenarios.runtime.columns`).

    See the module docstring for the step order (one :func:`loop_tick` per tick). Returns the
    final vehicle state. ``ACTUATOR_RIG`` is not run here: its ticks are driven by the HIL host
    (:mod:`hil.hostloop`), one :func:`loop_tick` per link cycle.
    """
    ws = loop_workspace(loop)
    loop_start(loop, ws)
    for k in range(loop.n_ticks + 1):
        loop_tick(k, loop, ws, traces)
    return ws.vehicle_state
