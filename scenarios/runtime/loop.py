"""The co-simulation loop: one compiled, fixed-step, multi-rate loop for every scenario and variant.

Time is an integer tick ``k`` (``t_k = k h``, ``h`` = base step). Discrete blocks run when ``k`` is a
multiple of their period in ticks and hold their output in between (zero-order hold): the driver
(``div_driver``), the FOMA controller (``div_foma``) and the steering cascade (``div_act``).

Step order of tick ``k`` (the only place it is written down)::

    1. events: switch the road-friction segment whose start tick is k (the vehicle parameters);
    2. sensors: sample the vehicle state at t_k (plus the pre-drawn noise of tick k) and the
       actuator's road-wheel angle at t_k (rig: the latest measured angle of the rig's feedback);
    3. driver tick (k % div_driver == 0): new driver road-wheel angle from the sensors;
    4. FOMA tick (k % div_foma == 0): errors against the reference model's state at t_k, feedback
       + feedforward sample, rate and angle limits -> correction; command = driver + correction;
    5. actuator tick: SIL: cascade tick (k % div_act == 0) from the command and the plant's angles
       at t_k -> armature voltage; ideal: the road-wheel angle becomes the command at once;
       rig: the command is published for the host to send (the rig's ECU runs the cascade);
    6. vehicle evaluation at t_k with the road-wheel angle and the recoil loads at t_k (RK4 stage 1,
       and the outputs: lateral acceleration, sideslip, aligning moment);
    7. trace row k: the state at t_k and everything computed at t_k; after row n the loop ends;
    8. reference model advance over [t_k, t_k+1] with the driver angle held;
    9. steering plant over [t_k, t_k+1] (SIL): voltage held, aligning moment held at its value
       extrapolated to mid-step (M_k + (M_k - M_k-1)/2, second order), RK4 sub-steps in two halves
       so the road-wheel angle is known at t_k + h/2 and t_k+1 (rig: the measured angle held);
   10. vehicle RK4 over [t_k, t_k+1] with the road-wheel angle and the recoil loads (exact shot
       times, stabilised turret at the stage's heading) evaluated at the stage times; stages 2-4
       compute derivatives only (:func:`vehicle.model.derivatives_into`: no aligning moments).

Shots start on ticks (checked by :mod:`scenarios.runtime.resolve`), so no pulse edge falls inside a step.
Nothing is allocated inside the tick loop; all scratch arrays are created once per run
(:func:`loop_workspace`). :func:`run_loop` is :func:`loop_start` then one :func:`loop_tick` per
tick; the HIL host calls the same :func:`loop_tick` from its real-time loop (one model definition).
"""

from __future__ import annotations

import numpy as np

from firing.loadpath import FX, FY, MX, MZ, firing_loads_into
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
    reference_advance,
    reference_outputs,
    wrap,
)
from scenarios.core.jit import kernel, njit
from steering import plant as SP
from steering.control import N_CONTROLLER_STATES, cascade_reset, cascade_step
from steering.integrator import rk4_hold
from vehicle import model as VM

ACTUATOR_SIL = 0
ACTUATOR_IDEAL = 1
ACTUATOR_RIG = 2  # the HIL rig over CAN: the road-wheel angle is an input of the tick

#: columns of ``traces/<variant>.csv`` (SI, unit in the name)
TRACE_COLUMNS = (
    "time_s", "x_m", "y_m", "heading_rad", "lateral_velocity_m_s", "yaw_rate_rad_s", "yaw_rate_ref_rad_s",
    "sideslip_rad", "lateral_accel_m_s2", "driver_wheel_angle_rad", "foma_correction_rad",
    "wheel_angle_cmd_rad", "wheel_angle_rad", "column_angle_rad", "motor_voltage_v", "motor_current_a",
    "recoil_force_n", "dist_fx_n", "dist_fy_n", "dist_mz_nm",
)
#: further columns kept in memory for the metrics (not written to the CSV)
EXTRA_COLUMNS = (
    "heading_ref_rad", "heading_dev_rad", "lateral_dev_m", "x_ref_m", "y_ref_m", "lateral_velocity_ref_m_s",
    "aligning_moment_nm", "foma_correction_raw_rad",
)
ALL_COLUMNS = TRACE_COLUMNS + EXTRA_COLUMNS
COL = {name: i for i, name in enumerate(ALL_COLUMNS)}
N_COLUMNS = len(ALL_COLUMNS)

# noise columns
NOISE_YAW_RATE = 0
NOISE_HEADING = 1
NOISE_LATERAL_VELOCITY = 2
NOISE_X = 3
NOISE_Y = 4
N_NOISE = 5


@kernel
def _apply_loads(t, heading, recoil, turret, loads, u):
    force = firing_loads_into(t, heading, recoil, turret, loads)
    u[VM.DISTURBANCE_FX] = loads[FX]
    u[VM.DISTURBANCE_FY] = loads[FY]
    u[VM.DISTURBANCE_MX] = loads[MX]
    u[VM.DISTURBANCE_MZ] = loads[MZ]
    return force


#: scalar state of the loop between ticks (array ``sv`` of the workspace)
SV_SEGMENT = 0
SV_DRIVER_ANGLE = 1
SV_CORRECTION = 2
SV_RAW = 3
SV_VOLTAGE = 4
SV_HELD_WHEEL = 5
SV_ALIGNING_PREV = 6
N_SV = 7

#: the per-tick port of an external actuator (array ``io``): inputs set before the tick, outputs after
IO_WHEEL_IN = 0        # in (rig): measured road-wheel angle [rad], held over the tick
IO_CORRECTION_SCALE = 1  # in: factor on the FOMA correction (1; ramped to 0 in a safe state)
IO_COMMAND = 2         # out: road-wheel angle command of tick k [rad]
IO_ALIGNING = 3        # out: aligning moment at t_k [N m] (the plant's U_ALIGNING_MOMENT convention)
N_IO = 4


@njit
def loop_workspace(xv0, xs0, dn, rn, cn):
    """Every array a run of the loop needs, allocated once (a tuple, passed to :func:`loop_tick`)."""
    return (
        xv0.copy(), np.zeros(VM.N_INPUTS), np.zeros(VM.N_OUTPUTS), np.zeros(VM.N_OUTPUTS),
        np.zeros(VM.N_STATES), np.zeros(VM.N_STATES), np.zeros(VM.N_STATES), np.zeros(VM.N_STATES),
        np.zeros(VM.N_STATES), np.zeros(6),
        xs0.copy(), np.zeros(SP.N_INPUTS), np.zeros((5, SP.N_STATES)), np.zeros(N_CONTROLLER_STATES),
        np.zeros(N_DRIVER_STATES), np.zeros(max(dn.delay_ticks, 1)),
        np.zeros(rn.a.shape[0]), np.zeros(rn.a.shape[0]), np.zeros(N_REFERENCE_KINEMATICS),
        np.zeros(cn.a.shape[0]), np.zeros(cn.a.shape[0]), np.zeros(N_ERRORS),
        np.zeros(N_SV), np.zeros(N_IO),
    )


@kernel
def loop_start(actuator_kind, sc, ws):
    """State at time zero (before tick 0): driver and, for SIL, the cascade reset; io defaults."""
    xs, cstate, dstate, dbuf, io = ws[10], ws[13], ws[14], ws[15], ws[23]
    driver_reset(dstate, dbuf, 0.0)
    if actuator_kind == ACTUATOR_SIL:
        cascade_reset(cstate, 0.0, xs[SP.X_ROAD_WHEEL_ANGLE], xs[SP.X_COLUMN_ANGLE], sc)
    io[IO_WHEEL_IN] = xs[SP.X_ROAD_WHEEL_ANGLE]
    io[IO_CORRECTION_SCALE] = 1.0


@kernel
def loop_tick(k, n_ticks, h, div_driver, div_foma, div_act, n_substeps,
              vehicle_params, friction_ticks, actuator_kind, sp, sc, aligning_index,
              recoil, turret, dn, rn, cn, noise, ws, traces):
    """Tick ``k`` (steps 1-10 of the module docstring); writes trace row k, advances to t_k+1 if k < n.

    ``ACTUATOR_RIG``: step 2 reads the road-wheel angle from ``io[IO_WHEEL_IN]`` (the rig's
    feedback), step 5 only publishes the command in ``io[IO_COMMAND]`` (and the aligning moment in
    ``io[IO_ALIGNING]``), step 9 holds the measured angle over the step (no plant on the host).
    """
    (xv, uv, yv, yscr, k1, k2, k3, k4, xt, loads, xs, us, swork, cstate, dstate, dbuf,
     xr, rscr, kin, xc, cscr, e, sv, io) = ws
    nan = np.nan
    sil = actuator_kind == ACTUATOR_SIL
    rig = actuator_kind == ACTUATOR_RIG
    half_sub = n_substeps // 2
    t = k * h
    # 1. events
    seg = int(sv[SV_SEGMENT])
    n_seg = friction_ticks.shape[0]
    while seg + 1 < n_seg and friction_ticks[seg + 1] <= k:
        seg += 1
    sv[SV_SEGMENT] = seg
    p = vehicle_params[seg]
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
    if k % div_driver == 0:
        sv[SV_DRIVER_ANGLE] = driver_step(t, x_m, y_m, psi_m, speed, dn, dstate, dbuf)
    driver_angle = sv[SV_DRIVER_ANGLE]
    # 4. FOMA
    v_ref, r_ref, psi_ref, wheel_ref = reference_outputs(xr, kin, rn, driver_angle)
    if k % div_foma == 0:
        fill_errors(e, v_m, r_m, psi_m, x_m, y_m, wheel_m, v_ref, r_ref, wheel_ref, kin)
        if cn.wheel_error_used == 0.0:
            e[E_WHEEL] = 0.0
        sv[SV_CORRECTION], sv[SV_RAW] = controller_step(xc, e, k // div_foma, sv[SV_CORRECTION], cn, cscr)
    correction = sv[SV_CORRECTION] * io[IO_CORRECTION_SCALE]
    raw = sv[SV_RAW]
    command = driver_angle + correction
    # 5. actuator
    if sil:
        if k % div_act == 0:
            sv[SV_VOLTAGE], _, _ = cascade_step(command, xs[SP.X_ROAD_WHEEL_ANGLE], xs[SP.X_COLUMN_ANGLE], sc, cstate)
        delta0 = xs[SP.X_ROAD_WHEEL_ANGLE]
    elif rig:
        delta0 = wheel_m
    else:
        sv[SV_HELD_WHEEL] = command
        delta0 = command
    io[IO_COMMAND] = command
    voltage = sv[SV_VOLTAGE]
    # 6. vehicle evaluation at t_k
    force = _apply_loads(t, xv[VM.HEADING], recoil, turret, loads, uv)
    uv[VM.ROAD_WHEEL_ANGLE] = delta0
    VM.evaluate_into(t, xv, uv, p, k1, yv)
    aligning = yv[aligning_index]
    io[IO_ALIGNING] = aligning
    # 7. trace row
    row = traces[k]
    row[0] = t
    row[1] = xv[VM.WORLD_X]
    row[2] = xv[VM.WORLD_Y]
    row[3] = xv[VM.HEADING]
    row[4] = xv[VM.LATERAL_VELOCITY]
    row[5] = xv[VM.YAW_RATE]
    row[6] = r_ref
    row[7] = yv[VM.OUT_SIDESLIP]
    row[8] = yv[VM.OUT_LATERAL_ACCEL]
    row[9] = driver_angle
    row[10] = correction
    row[11] = command
    row[12] = delta0
    if sil:
        row[13] = xs[SP.X_COLUMN_ANGLE]
        row[14] = voltage
        row[15] = xs[SP.X_CURRENT]
    else:
        row[13] = nan
        row[14] = nan
        row[15] = nan
    row[16] = force
    row[17] = loads[FX]
    row[18] = loads[FY]
    row[19] = loads[MZ]
    row[20] = kin[R_HEADING]
    row[21] = wrap(xv[VM.HEADING] - kin[R_HEADING])
    row[22] = lateral_error(xv[VM.WORLD_X], xv[VM.WORLD_Y], kin)
    row[23] = kin[R_X]
    row[24] = kin[R_Y]
    row[25] = v_ref
    row[26] = aligning
    row[27] = raw
    if k == n_ticks:
        return
    # 8. reference model
    reference_advance(xr, kin, rn, driver_angle, rscr)
    # 9. steering plant
    if sil:
        aligning_prev = sv[SV_ALIGNING_PREV]
        hold = aligning if k == 0 else aligning + 0.5 * (aligning - aligning_prev)
        us[SP.U_VOLTAGE] = voltage
        us[SP.U_ALIGNING_MOMENT] = hold
        rk4_hold(xs, us, sp, 0.5 * h, half_sub, swork)
        delta_mid = xs[SP.X_ROAD_WHEEL_ANGLE]
        rk4_hold(xs, us, sp, 0.5 * h, half_sub, swork)
        delta_end = xs[SP.X_ROAD_WHEEL_ANGLE]
    elif rig:
        delta_mid = delta0
        delta_end = delta0
    else:
        delta_mid = command
        delta_end = command
    sv[SV_ALIGNING_PREV] = aligning
    # 10. vehicle RK4
    n = VM.N_STATES
    for i in range(n):
        xt[i] = xv[i] + 0.5 * h * k1[i]
    _apply_loads(t + 0.5 * h, xt[VM.HEADING], recoil, turret, loads, uv)
    uv[VM.ROAD_WHEEL_ANGLE] = delta_mid
    VM.derivatives_into(t + 0.5 * h, xt, uv, p, k2, yscr)
    for i in range(n):
        xt[i] = xv[i] + 0.5 * h * k2[i]
    _apply_loads(t + 0.5 * h, xt[VM.HEADING], recoil, turret, loads, uv)
    VM.derivatives_into(t + 0.5 * h, xt, uv, p, k3, yscr)
    for i in range(n):
        xt[i] = xv[i] + h * k3[i]
    _apply_loads(t + h, xt[VM.HEADING], recoil, turret, loads, uv)
    uv[VM.ROAD_WHEEL_ANGLE] = delta_end
    VM.derivatives_into(t + h, xt, uv, p, k4, yscr)
    for i in range(n):
        xv[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit
def run_loop(n_ticks, h, div_driver, div_foma, div_act, n_substeps,
             vehicle_params, friction_ticks, xv0,
             actuator_kind, sp, sc, xs0, aligning_index,
             recoil, turret, dn, rn, cn, noise, traces):
    """Run ``n_ticks`` steps; fills ``traces`` (``n_ticks + 1`` rows, :data:`ALL_COLUMNS`).

    See the module docstring for the step order (one :func:`loop_tick` per tick). Returns the
    final vehicle state. ``ACTUATOR_RIG`` is not run here: its ticks are driven by the HIL host
    (:mod:`hil.hostloop`), one :func:`loop_tick` per link cycle.
    """
    ws = loop_workspace(xv0, xs0, dn, rn, cn)
    loop_start(actuator_kind, sc, ws)
    for k in range(n_ticks + 1):
        loop_tick(k, n_ticks, h, div_driver, div_foma, div_act, n_substeps, vehicle_params, friction_ticks,
                  actuator_kind, sp, sc, aligning_index, recoil, turret, dn, rn, cn, noise, ws, traces)
    return ws[0]
