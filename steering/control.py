"""Cascaded PID position-tracking loop (paper Figs. 11-12) and Karnopp friction compensation.

Outer loop: road-wheel-angle error -> steering-column angle reference.
Inner loop: column-angle error -> armature voltage, limited to the supply.
Both run at the sample rate of :attr:`CascadeNumeric.sample_time_s` (1 kHz in the paper).

PID form (per loop, positional, sampled every ``dt``)::

    e   = k_u (r - y)          # error in the gains' units (k_u: controller units per rad)
    D_k = (T_f D_{k-1} + K_d (e_k - e_{k-1})) / (T_f + dt)   # filtered derivative of the error
    v   = K_p e + I + D_k ;  u = clip(v, -u_max, u_max)
    I  += K_i e dt   unless u is saturated and e pushes further into the limit (clamping)

The derivative acts on the error, filtered with time constant T_f, as in Simulink's
"conventional" PID block that the paper used (its default filter coefficient N = 100,
T_f = 0.01 s).
Friction compensation (eqs. 17-19) adds the opposite of the Karnopp friction that the
model predicts for the measured column rate and the applied motor torque, converted
to volts through the motor's static gain R_a / (K_t N1). Where it enters is a setting
(``compensation_inside_clamp``): inside the loop, the PID output plus the compensation
is clamped once and the inner integrator's anti-windup sees the sum (it then acts in
both directions while the loop is off the rail); or after the PID's own clamp with the
sum clamped again (the Table 3 reading, MODEL_NOTES C6).
"""

from __future__ import annotations

from typing import NamedTuple

from scenarios.core.jit import kernel
from steering.plant import karnopp_friction

# controller state indices
S_OUTER_INT = 0
S_OUTER_D = 1
S_OUTER_PREV_ERROR = 2
S_INNER_INT = 3
S_INNER_D = 4
S_INNER_PREV_ERROR = 5
S_RATE_EST = 6
S_PREV_COLUMN = 7
N_CONTROLLER_STATES = 8


class CascadeNumeric(NamedTuple):
    """Numeric settings of the cascade (see :class:`steering.tracking_config.TrackingConfig`)."""

    sample_time_s: float
    outer_error_unit_per_rad: float
    outer_output_column_rad_per_unit: float
    inner_error_unit_per_rad: float
    outer_kp: float
    outer_ki: float
    outer_kd: float
    inner_kp: float
    inner_ki: float
    inner_kd: float
    derivative_filter_s: float
    outer_derivative_on_measurement: float
    inner_derivative_on_measurement: float
    voltage_limit_v: float
    column_reference_limit_rad: float
    compensation_enabled: float
    comp_static_nm: float
    comp_coulomb_nm: float
    comp_viscous_nm_s_per_rad: float
    comp_stick_rate_rad_s: float
    comp_voltage_limit_v: float
    motor_volts_per_nm: float
    motor_back_emf_v_s_per_rad: float
    compensation_inside_clamp: float


@kernel
def _clip(value, limit):
    return max(-limit, min(limit, value))


@kernel
def _pid_unclamped(e_units, d_signal, kp, kd, s, i_int, i_d, i_prev, dt, tf):
    """P + I + filtered D before the clamp (updates the derivative filter's state)."""
    d = (tf * s[i_d] + kd * (d_signal - s[i_prev])) / (tf + dt)
    s[i_d] = d
    s[i_prev] = d_signal
    return kp * e_units + s[i_int] + d


@kernel
def _clamp_and_integrate(e_units, raw, ki, limit, s, i_int, dt):
    """Clamp ``raw`` to the limit; integrate unless the clamp is active and ``e`` pushes further into it."""
    out = _clip(raw, limit)
    if out == raw or e_units * raw < 0.0:
        s[i_int] += ki * e_units * dt
    return out


@kernel
def _pid(e_units, d_signal, kp, ki, kd, limit, s, i_int, i_d, i_prev, dt, tf):
    raw = _pid_unclamped(e_units, d_signal, kp, kd, s, i_int, i_d, i_prev, dt, tf)
    return _clamp_and_integrate(e_units, raw, ki, limit, s, i_int, dt)


@kernel
def _compensation(voltage, c, s):
    """Karnopp compensation [V] for the column-rate estimate and the torque of ``voltage``."""
    rate = s[S_RATE_EST]
    applied_nm = (voltage - c.motor_back_emf_v_s_per_rad * rate) / c.motor_volts_per_nm
    friction = karnopp_friction(
        rate,
        applied_nm,
        c.comp_static_nm + c.comp_coulomb_nm,
        c.comp_coulomb_nm,
        c.comp_viscous_nm_s_per_rad,
        c.comp_stick_rate_rad_s,
    )
    return _clip(-friction * c.motor_volts_per_nm, c.comp_voltage_limit_v)


@kernel
def cascade_reset(s, wheel_ref_rad, wheel_meas_rad, column_meas_rad, c):
    """Initialise the controller at rest: integrators zero, previous errors from the first sample."""
    s[:] = 0.0
    outer_error = c.outer_error_unit_per_rad * (wheel_ref_rad - wheel_meas_rad)
    s[S_OUTER_PREV_ERROR] = outer_error - c.outer_derivative_on_measurement * c.outer_error_unit_per_rad * wheel_ref_rad
    column_ref = c.outer_output_column_rad_per_unit * c.outer_kp * outer_error
    inner_error = c.inner_error_unit_per_rad * (column_ref - column_meas_rad)
    s[S_INNER_PREV_ERROR] = inner_error - c.inner_derivative_on_measurement * c.inner_error_unit_per_rad * column_ref
    s[S_PREV_COLUMN] = column_meas_rad


@kernel
def cascade_step(wheel_ref_rad, wheel_meas_rad, column_meas_rad, c, s):
    """One controller tick. Returns (voltage_v, column_reference_rad, compensation_v)."""
    dt = c.sample_time_s
    tf = c.derivative_filter_s
    # outer: wheel angle -> column-angle reference
    limit_units = c.column_reference_limit_rad / c.outer_output_column_rad_per_unit
    outer_error = c.outer_error_unit_per_rad * (wheel_ref_rad - wheel_meas_rad)
    outer_units = _pid(
        outer_error,
        outer_error - c.outer_derivative_on_measurement * c.outer_error_unit_per_rad * wheel_ref_rad,
        c.outer_kp,
        c.outer_ki,
        c.outer_kd,
        limit_units,
        s,
        S_OUTER_INT,
        S_OUTER_D,
        S_OUTER_PREV_ERROR,
        dt,
        tf,
    )
    column_ref = c.outer_output_column_rad_per_unit * outer_units
    # column rate estimate (filtered difference), shared by the compensator
    raw_rate = (column_meas_rad - s[S_PREV_COLUMN]) / dt
    s[S_PREV_COLUMN] = column_meas_rad
    s[S_RATE_EST] = (tf * s[S_RATE_EST] + dt * raw_rate) / (tf + dt)
    # inner: column angle -> voltage
    inner_error = c.inner_error_unit_per_rad * (column_ref - column_meas_rad)
    inner_d_signal = inner_error - c.inner_derivative_on_measurement * c.inner_error_unit_per_rad * column_ref
    if c.compensation_enabled > 0.5 and c.compensation_inside_clamp > 0.5:
        # compensation inside the loop: one clamp on PID + compensation, the anti-windup sees the sum
        raw = _pid_unclamped(inner_error, inner_d_signal, c.inner_kp, c.inner_kd, s, S_INNER_INT, S_INNER_D,
                             S_INNER_PREV_ERROR, dt, tf)
        comp = _compensation(_clip(raw, c.voltage_limit_v), c, s)
        voltage = _clamp_and_integrate(inner_error, raw + comp, c.inner_ki, c.voltage_limit_v, s, S_INNER_INT, dt)
        return voltage, column_ref, comp
    voltage = _pid(
        inner_error,
        inner_d_signal,
        c.inner_kp,
        c.inner_ki,
        c.inner_kd,
        c.voltage_limit_v,
        s,
        S_INNER_INT,
        S_INNER_D,
        S_INNER_PREV_ERROR,
        dt,
        tf,
    )
    comp = 0.0
    if c.compensation_enabled > 0.5:
        # compensation after the PID's clamp, the sum clamped again (the Table 3 reading, MODEL_NOTES C6)
        comp = _compensation(voltage, c, s)
    return _clip(voltage + comp, c.voltage_limit_v), column_ref, comp
