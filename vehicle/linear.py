"""Linear single-track model: python-control state space and closed-form steady-state cornering.

The linearisation point is straight running at constant speed (``v_y = r = phi = 0``, zero
steer, no disturbance), with the linear tyre of each axle (``F_yi = -C_i*alpha_i``,
``C_i = axles[i].cornering_stiffness_n_per_rad``; for Magic Formula presets this equals the
tyre's slope at the static load to 1 %, see :data:`vehicle.params.STIFFNESS_CONSISTENCY_RTOL`).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from vehicle.params import GRAVITY_M_S2, VehicleParams, to_numeric


def _check_speed(speed_mps: float) -> float:
    speed = float(speed_mps)
    if not speed > 0.0 or not np.isfinite(speed):
        raise ValueError(f"speed_mps: must be a finite number > 0, got {speed_mps!r}")
    return speed


def linearize(
    params: VehicleParams,
    speed_mps: float,
    tyre_relaxation: bool = False,
    *,
    roll: bool = False,
    path: bool = False,
) -> control.StateSpace:
    """Linear model about straight running at ``speed_mps`` as a named python-control ``StateSpace``.

    States: ``lateral_velocity_m_s``, ``yaw_rate_rad_s``; with ``roll``: ``roll_angle_rad``,
    ``roll_rate_rad_s``; with ``tyre_relaxation``: ``axle<i>_transient_slip_rad`` (i = 1..n);
    with ``path``: ``heading_rad`` and ``lateral_offset_m`` (small-heading offset from the initial
    straight line, ``d/dt = v_y + u*psi``).
    Inputs: ``road_wheel_angle_rad``, ``disturbance_fy_n``, ``disturbance_mz_nm`` (and
    ``disturbance_mx_nm`` with ``roll``), body axes at the CG.
    Outputs: ``yaw_rate_rad_s``, ``lateral_accel_m_s2``, ``lateral_velocity_m_s``,
    ``sideslip_rad``, ``aligning_moment_nm``, ``aligning_moment_per_wheel_nm`` (as in
    :func:`vehicle.model.evaluate`), plus ``roll_angle_rad`` with ``roll`` and ``heading_rad``,
    ``lateral_offset_m`` with ``path``.
    """
    u = _check_speed(speed_mps)
    p = to_numeric(params)
    n = p.axle_x_m.size
    xs, ks, cs = p.axle_x_m, p.axle_steer_ratio, p.axle_cornering_stiffness_n_per_rad
    cm = p.axle_aligning_stiffness_nm_per_rad
    names = ["lateral_velocity_m_s", "yaw_rate_rad_s"]
    if roll:
        names += ["roll_angle_rad", "roll_rate_rad_s"]
    if tyre_relaxation:
        names += [f"axle{i + 1}_transient_slip_rad" for i in range(n)]
    if path:
        names += ["heading_rad", "lateral_offset_m"]
    inputs = ["road_wheel_angle_rad", "disturbance_fy_n", "disturbance_mz_nm"]
    if roll:
        inputs.append("disturbance_mx_nm")
    ix = {name: i for i, name in enumerate(names)}
    nx, nu = len(names), len(inputs)
    iv, ir = ix["lateral_velocity_m_s"], ix["yaw_rate_rad_s"]

    # slip angle actually felt by each tyre: alpha = S_x x + S_u u
    geo_x = np.zeros((n, nx))
    geo_x[:, iv] = 1.0 / u
    geo_x[:, ir] = xs / u
    geo_u = np.zeros((n, nu))
    geo_u[:, 0] = -ks
    if tyre_relaxation:
        s_x = np.zeros((n, nx))
        for i in range(n):
            s_x[i, ix[f"axle{i + 1}_transient_slip_rad"]] = 1.0
        s_u = np.zeros((n, nu))
    else:
        s_x, s_u = geo_x, geo_u
    force_x, force_u = -cs[:, None] * s_x, -cs[:, None] * s_u  # axle forces

    e = np.eye(nx)
    a0 = np.zeros((nx, nx))
    b0 = np.zeros((nx, nu))
    m = p.mass_kg
    a0[iv] = force_x.sum(axis=0)
    a0[iv, ir] -= m * u
    b0[iv] = force_u.sum(axis=0)
    b0[iv, 1] += 1.0
    e[iv, iv] = m
    a0[ir] = xs @ force_x
    b0[ir] = xs @ force_u
    b0[ir, 2] += 1.0
    e[ir, ir] = p.yaw_inertia_kgm2
    if roll:
        iphi, ip = ix["roll_angle_rad"], ix["roll_rate_rad_s"]
        ms, h = p.sprung_mass_kg, p.sprung_cg_above_roll_axis_m
        e[iv, ip] = -ms * h
        a0[iphi, ip] = 1.0
        e[ip, ip] = p.roll_inertia_about_axis_kgm2
        e[ip, iv] = -ms * h
        a0[ip, ir] = ms * h * u
        a0[ip, iphi] = ms * GRAVITY_M_S2 * h - p.axle_roll_stiffness_nm_per_rad.sum()
        a0[ip, ip] = -p.axle_roll_damping_nms_per_rad.sum()
        b0[ip, 3] = 1.0
        b0[ip, 1] = -(p.cg_height_m - p.roll_centre_height_m)
    if tyre_relaxation:
        rate = u / p.relaxation_length_m
        for i in range(n):
            j = ix[f"axle{i + 1}_transient_slip_rad"]
            a0[j] = rate * (geo_x[i] - s_x[i])
            b0[j] = rate * geo_u[i]
    if path:
        a0[ix["heading_rad"], ir] = 1.0
        a0[ix["lateral_offset_m"], iv] = 1.0
        a0[ix["lateral_offset_m"], ix["heading_rad"]] = u
    a = np.linalg.solve(e, a0)
    b = np.linalg.solve(e, b0)

    out_names = ["yaw_rate_rad_s", "lateral_accel_m_s2", "lateral_velocity_m_s", "sideslip_rad",
                 "aligning_moment_nm", "aligning_moment_per_wheel_nm"]
    rows_c, rows_d = [], []
    unit = np.eye(nx)
    rows_c.append(unit[ir])
    rows_d.append(np.zeros(nu))
    rows_c.append(a[iv] + u * unit[ir])
    rows_d.append(b[iv])
    rows_c.append(unit[iv])
    rows_d.append(np.zeros(nu))
    rows_c.append(unit[iv] / u)
    rows_d.append(np.zeros(nu))
    align_c = (ks * cm) @ s_x
    align_d = (ks * cm) @ s_u
    rows_c += [align_c, align_c / p.wheels_on_actuated_axle]
    rows_d += [align_d, align_d / p.wheels_on_actuated_axle]
    if roll:
        out_names.append("roll_angle_rad")
        rows_c.append(unit[ix["roll_angle_rad"]])
        rows_d.append(np.zeros(nu))
    if path:
        for name in ("heading_rad", "lateral_offset_m"):
            out_names.append(name)
            rows_c.append(unit[ix[name]])
            rows_d.append(np.zeros(nu))
    return control.ss(a, b, np.array(rows_c), np.array(rows_d), states=names, inputs=inputs,
                      outputs=out_names, name=f"{params.name}_linear")


@dataclass(frozen=True)
class SteadyCornering:
    """Closed-form steady cornering of the linear n-axle model (per rad of actuator road-wheel angle).

    ``delta = effective_wheelbase_m * r/u + understeer_gradient_rad_per_m_s2 * a_y``.
    """

    yaw_rate_gain_per_s: float
    lateral_accel_gain_m_s2: float
    sideslip_gain: float
    understeer_gradient_rad_per_m_s2: float
    effective_wheelbase_m: float

    @property
    def understeer_gradient_deg_per_g(self) -> float:
        """Understeer gradient in deg/g (human units, for reports)."""
        return float(np.degrees(self.understeer_gradient_rad_per_m_s2) * GRAVITY_M_S2)


def steady_cornering(params: VehicleParams, speed_mps: float) -> SteadyCornering:
    """Steady-state gains from the n-axle understeer-gradient form.

    With ``C = sum C_i``, ``Cx = sum C_i x_i``, ``Cxx = sum C_i x_i^2``, ``Ck = sum C_i k_i``,
    ``Ckx = sum C_i k_i x_i`` and ``D = C*Ckx - Cx*Ck``:
    ``L_eff = (C*Cxx - Cx^2)/D``, ``K = -m*Cx/D``, ``r/delta = u/(L_eff + K*u^2)``; for two axles
    these reduce to ``L = a + b`` and ``K = (m/L)*(b/C_f - a/C_r)``.
    """
    u = _check_speed(speed_mps)
    x = np.array([a.x_m for a in params.axles])
    k = np.array([a.steer_ratio for a in params.axles])
    c = np.array([a.cornering_stiffness_n_per_rad for a in params.axles])
    cs, cx, cxx, ck, ckx = c.sum(), c @ x, c @ (x * x), c @ k, c @ (k * x)
    d = cs * ckx - cx * ck
    l_eff = (cs * cxx - cx * cx) / d
    k_us = -params.mass_kg * cx / d
    r_gain = u / (l_eff + k_us * u * u)
    # lateral-velocity gain from the moment balance: Cx*v + Cxx*r = u*Ckx*delta
    v_gain = (u * ckx - cxx * r_gain) / cx if cx != 0.0 else (u * ck - (cx + params.mass_kg * u * u) * r_gain) / cs
    return SteadyCornering(
        yaw_rate_gain_per_s=float(r_gain),
        lateral_accel_gain_m_s2=float(u * r_gain),
        sideslip_gain=float(v_gain / u),
        understeer_gradient_rad_per_m_s2=float(k_us),
        effective_wheelbase_m=float(l_eff),
    )
