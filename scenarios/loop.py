"""The co-simulation loop: one compiled, fixed-step, multi-rate loop for every scenario and variant.

Time is an integer tick ``k`` (``t_k = k h``, ``h`` = base step). Discrete blocks run when ``k`` is a
multiple of their period in ticks and hold their output in between (zero-order hold): the driver
(``div_driver``), the FOMA controller (``div_foma``) and the steering cascade (``div_act``).

Step order of tick ``k`` (the only place it is written down)::

    1. events: switch the road-friction segment whose start tick is k (the vehicle parameters);
    2. sensors: sample the vehicle state at t_k (plus the pre-drawn noise of tick k) and the
       actuator's road-wheel angle at t_k;
    3. driver tick (k % div_driver == 0): new driver road-wheel angle from the sensors;
    4. FOMA tick (k % div_foma == 0): errors against the reference model's state at t_k, feedback
       + feedforward sample, rate and angle limits -> correction; command = driver + correction;
    5. actuator tick: SIL: cascade tick (k % div_act == 0) from the command and the plant's angles
       at t_k -> armature voltage; ideal: the road-wheel angle becomes the command at once;
    6. vehicle evaluation at t_k with the road-wheel angle and the recoil loads at t_k (RK4 stage 1,
       and the outputs: lateral acceleration, sideslip, aligning moment);
    7. trace row k: the state at t_k and everything computed at t_k; after row n the loop ends;
    8. reference model advance over [t_k, t_k+1] with the driver angle held;
    9. steering plant over [t_k, t_k+1] (SIL): voltage held, aligning moment held at its value
       extrapolated to mid-step (M_k + (M_k - M_k-1)/2, second order), RK4 sub-steps in two halves
       so the road-wheel angle is known at t_k + h/2 and t_k+1;
   10. vehicle RK4 over [t_k, t_k+1] with the road-wheel angle and the recoil loads (exact shot
       times, stabilised turret at the stage's heading) evaluated at the stage times.

Shots start on ticks (checked by :mod:`scenarios.resolve`), so no pulse edge falls inside a step.
Nothing is allocated inside the tick loop; all scratch arrays are created once per run.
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
from scenarios.jit import njit
from steering import plant as SP
from steering.control import N_CONTROLLER_STATES, cascade_reset, cascade_step
from steering.integrator import rk4_hold
from vehicle import model as VM

ACTUATOR_SIL = 0
ACTUATOR_IDEAL = 1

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


@njit
def _apply_loads(t, heading, recoil, turret, loads, u):
    force = firing_loads_into(t, heading, recoil, turret, loads)
    u[VM.DISTURBANCE_FX] = loads[FX]
    u[VM.DISTURBANCE_FY] = loads[FY]
    u[VM.DISTURBANCE_MX] = loads[MX]
    u[VM.DISTURBANCE_MZ] = loads[MZ]
    return force


@njit
def run_loop(n_ticks, h, div_driver, div_foma, div_act, n_substeps,
             vehicle_params, friction_ticks, xv0,
             actuator_kind, sp, sc, xs0, aligning_index,
             recoil, turret, dn, rn, cn, noise, traces):
    """Run ``n_ticks`` steps; fills ``traces`` (``n_ticks + 1`` rows, :data:`ALL_COLUMNS`).

    See the module docstring for the step order. Returns the final vehicle state.
    """
    nan = np.nan
    sil = actuator_kind == ACTUATOR_SIL
    # vehicle
    xv = xv0.copy()
    uv = np.zeros(VM.N_INPUTS)
    yv = np.zeros(VM.N_OUTPUTS)
    yscr = np.zeros(VM.N_OUTPUTS)
    k1 = np.zeros(VM.N_STATES)
    k2 = np.zeros(VM.N_STATES)
    k3 = np.zeros(VM.N_STATES)
    k4 = np.zeros(VM.N_STATES)
    xt = np.zeros(VM.N_STATES)
    loads = np.zeros(6)
    # steering
    xs = xs0.copy()
    us = np.zeros(SP.N_INPUTS)
    swork = np.zeros((5, SP.N_STATES))
    cstate = np.zeros(N_CONTROLLER_STATES)
    # driver, reference, controller
    dstate = np.zeros(N_DRIVER_STATES)
    dbuf = np.zeros(max(dn.delay_ticks, 1))
    xr = np.zeros(rn.a.shape[0])
    rscr = np.zeros(rn.a.shape[0])
    kin = np.zeros(N_REFERENCE_KINEMATICS)
    xc = np.zeros(cn.a.shape[0])
    cscr = np.zeros(cn.a.shape[0])
    e = np.zeros(N_ERRORS)

    seg = 0
    n_seg = friction_ticks.shape[0]
    driver_angle = 0.0
    correction = 0.0
    raw = 0.0
    voltage = 0.0
    held_wheel = 0.0
    aligning_prev = 0.0
    driver_reset(dstate, dbuf, 0.0)
    if sil:
        cascade_reset(cstate, 0.0, xs[SP.X_ROAD_WHEEL_ANGLE], xs[SP.X_COLUMN_ANGLE], sc)
    half_sub = n_substeps // 2
    for k in range(n_ticks + 1):
        t = k * h
        # 1. events
        while seg + 1 < n_seg and friction_ticks[seg + 1] <= k:
            seg += 1
        p = vehicle_params[seg]
        # 2. sensors
        speed = xv[VM.FORWARD_SPEED]
        r_m = xv[VM.YAW_RATE] + noise[k, NOISE_YAW_RATE]
        psi_m = xv[VM.HEADING] + noise[k, NOISE_HEADING]
        v_m = xv[VM.LATERAL_VELOCITY] + noise[k, NOISE_LATERAL_VELOCITY]
        x_m = xv[VM.WORLD_X] + noise[k, NOISE_X]
        y_m = xv[VM.WORLD_Y] + noise[k, NOISE_Y]
        wheel_m = xs[SP.X_ROAD_WHEEL_ANGLE] if sil else held_wheel
        # 3. driver
        if k % div_driver == 0:
            driver_angle = driver_step(t, x_m, y_m, psi_m, speed, dn, dstate, dbuf)
        # 4. FOMA
        v_ref, r_ref, psi_ref, wheel_ref = reference_outputs(xr, kin, rn, driver_angle)
        if k % div_foma == 0:
            fill_errors(e, v_m, r_m, psi_m, x_m, y_m, wheel_m, v_ref, r_ref, wheel_ref, kin)
            if cn.wheel_error_used == 0.0:
                e[E_WHEEL] = 0.0
            correction, raw = controller_step(xc, e, k // div_foma, correction, cn, cscr)
        command = driver_angle + correction
        # 5. actuator
        if sil:
            if k % div_act == 0:
                voltage, _, _ = cascade_step(command, xs[SP.X_ROAD_WHEEL_ANGLE], xs[SP.X_COLUMN_ANGLE], sc, cstate)
            delta0 = xs[SP.X_ROAD_WHEEL_ANGLE]
        else:
            held_wheel = command
            delta0 = command
        # 6. vehicle evaluation at t_k
        force = _apply_loads(t, xv[VM.HEADING], recoil, turret, loads, uv)
        uv[VM.ROAD_WHEEL_ANGLE] = delta0
        VM.evaluate_into(t, xv, uv, p, k1, yv)
        aligning = yv[aligning_index]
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
            break
        # 8. reference model
        reference_advance(xr, kin, rn, driver_angle, rscr)
        # 9. steering plant
        if sil:
            hold = aligning if k == 0 else aligning + 0.5 * (aligning - aligning_prev)
            us[SP.U_VOLTAGE] = voltage
            us[SP.U_ALIGNING_MOMENT] = hold
            rk4_hold(xs, us, sp, 0.5 * h, half_sub, swork)
            delta_mid = xs[SP.X_ROAD_WHEEL_ANGLE]
            rk4_hold(xs, us, sp, 0.5 * h, half_sub, swork)
            delta_end = xs[SP.X_ROAD_WHEEL_ANGLE]
        else:
            delta_mid = command
            delta_end = command
        aligning_prev = aligning
        # 10. vehicle RK4
        n = VM.N_STATES
        for i in range(n):
            xt[i] = xv[i] + 0.5 * h * k1[i]
        _apply_loads(t + 0.5 * h, xt[VM.HEADING], recoil, turret, loads, uv)
        uv[VM.ROAD_WHEEL_ANGLE] = delta_mid
        VM.evaluate_into(t + 0.5 * h, xt, uv, p, k2, yscr)
        for i in range(n):
            xt[i] = xv[i] + 0.5 * h * k2[i]
        _apply_loads(t + 0.5 * h, xt[VM.HEADING], recoil, turret, loads, uv)
        VM.evaluate_into(t + 0.5 * h, xt, uv, p, k3, yscr)
        for i in range(n):
            xt[i] = xv[i] + h * k3[i]
        _apply_loads(t + h, xt[VM.HEADING], recoil, turret, loads, uv)
        uv[VM.ROAD_WHEEL_ANGLE] = delta_end
        VM.evaluate_into(t + h, xt, uv, p, k4, yscr)
        for i in range(n):
            xv[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    return xv
