"""Pitman arm steering plant: states, inputs, outputs and the pure dynamics ``derivatives(t, x, u, p)``.

The chain follows paper section 2 (Aparow et al. 2016) with the deviations listed in
``steering/MODEL_NOTES.md``:

    armature current ─► motor (through gear N1, mesh with optional backlash) ─► column
    ─► universal joint (eq. 9) ─► torsion bar ─► worm (massless, rigidly geared to the
    linkage) ◄─ hydraulic piston (rotary spool valve, orifice flow, bulk modulus)
    ─► sector gear ─► Pitman arm ─► linkage (eq. 12) ─► bushing K_SL ─► road wheel (eq. 13)
    ◄─ tyre aligning moment (input)

The steering wheel hangs on the column through ``column_stiffness`` (K_sc). It is
either a free body (the actuator drives the column; driver torque is an input) or
its angle is imposed by the input (open-loop validation runs of paper section 3).

Every function here is compiled with numba and is pure: no clock, no state outside
the arguments. ``p`` is a :class:`steering.parameters.PlantNumeric`.
"""

from __future__ import annotations

import math

import numpy as np

from scenarios.core.jit import kernel, njit
from scenarios.core.vecmath import exp4, log1p4, tanh4

# ---- state indices (SI) --------------------------------------------------
X_CURRENT = 0  # armature current [A]
X_MOTOR_ANGLE = 1  # motor angle referred to the column, theta_m / N1 [rad]
X_MOTOR_RATE = 2  # its rate [rad/s]
X_COLUMN_ANGLE = 3  # steering column angle theta_sc [rad]
X_COLUMN_RATE = 4  # [rad/s]
X_WHEEL_ANGLE_SW = 5  # steering-wheel angle theta_sw [rad]
X_WHEEL_RATE_SW = 6  # [rad/s]
X_LINKAGE_POS = 7  # steering linkage travel y_L [m]
X_LINKAGE_VEL = 8  # [m/s]
X_ROAD_WHEEL_ANGLE = 9  # road-wheel angle delta_f [rad]
X_ROAD_WHEEL_RATE = 10  # [rad/s]
X_SUPPLY_PRESSURE = 11  # pump line pressure [Pa]
X_LEFT_PRESSURE = 12  # cylinder chamber pressures [Pa]
X_RIGHT_PRESSURE = 13
N_STATES = 14

STATE_NAMES = (
    "armature_current_a",
    "motor_angle_at_column_rad",
    "motor_rate_at_column_rad_s",
    "column_angle_rad",
    "column_rate_rad_s",
    "steering_wheel_angle_rad",
    "steering_wheel_rate_rad_s",
    "linkage_position_m",
    "linkage_velocity_m_s",
    "road_wheel_angle_rad",
    "road_wheel_rate_rad_s",
    "supply_pressure_pa",
    "left_chamber_pressure_pa",
    "right_chamber_pressure_pa",
)

# ---- input indices -------------------------------------------------------
U_VOLTAGE = 0  # armature voltage [V] (already limited by the drive)
U_STEERING_WHEEL_ANGLE = 1  # imposed steering-wheel angle [rad] (used when U_IMPOSED > 0.5)
U_DRIVER_TORQUE = 2  # torque on a free steering wheel [N m]
U_ALIGNING_MOMENT = 3  # tyre aligning moment about the steering axis [N m], positive steers +
U_IMPOSED = 4  # 1.0: steering-wheel angle imposed by U_STEERING_WHEEL_ANGLE; 0.0: free wheel
N_INPUTS = 5

INPUT_NAMES = (
    "armature_voltage_v",
    "steering_wheel_angle_cmd_rad",
    "driver_torque_nm",
    "aligning_moment_nm",
    "steering_wheel_imposed",
)

# ---- output indices (written by derivatives_into) -------------------------
OUT_TORSION_BAR_TORQUE = 0  # torque through the torsion bar, stiffness and damping [N m]
OUT_ASSIST_TORQUE = 1  # hydraulic assist torque on the worm, l_p A_p (P_l - P_r) [N m]
N_OUTPUTS = 2

OUTPUT_NAMES = ("torsion_bar_torque_nm", "assist_torque_nm")


#: |y| up to which :func:`atan_small` is the arctangent to round-off
ATAN_SERIES_MAX = 0.05


@kernel(inline="always")
def atan_small(y):
    """``atan(y)`` [rad] for ``|y| <= ATAN_SERIES_MAX``: the Taylor series to ``y^11``.

    The truncation is below ``|y|^13 / 13``, i.e. ``0.05^12 / 13 = 1.9e-17`` of the result, under half
    an ulp; Horner's rounding adds about one ulp. No call (a libm ``atan`` costs a call and the
    spilling of the caller's registers around it).
    """
    yy = y * y
    return y * (1.0 + yy * (-1.0 / 3.0 + yy * (1.0 / 5.0 + yy * (-1.0 / 7.0 + yy * (1.0 / 9.0 + yy * (-1.0 / 11.0))))))


@kernel
def universal_joint(theta_in, joint_angle):
    """Cardan joint (eq. 9): output angle and d(out)/d(in), continuous over many turns.

    tan(out) = tan(in) / cos(joint_angle); the difference out - in stays within the
    joint's +-fluctuation, so it is an arctangent added to ``theta_in``: ``atan(y)``,
    ``y = tan(in) (1 - c) / (c + tan(in)^2)`` (``c`` = cos(joint_angle); the denominator is positive, so no
    ``atan2``), and ``|y| <= (1 - c) / (2 sqrt(c))``, 0.031 at the paper's 20 deg: up to 25 deg it is
    within :data:`ATAN_SERIES_MAX` and :func:`atan_small` evaluates it.
    """
    c = math.cos(joint_angle)
    s_in = math.sin(theta_in)
    c_in = math.cos(theta_in)
    y = s_in * c_in * (1.0 - c) / (c * c_in * c_in + s_in * s_in)
    series = 1.0 - c <= 2.0 * ATAN_SERIES_MAX * math.sqrt(c)
    out = theta_in + (atan_small(y) if series else math.atan(y))
    ratio = c / (c * c * c_in * c_in + s_in * s_in)
    return out, ratio


@kernel
def orifice_flow(area, dp, p):
    """Regularised orifice law [m^3/s]: C_d A sqrt(2/rho) dp / (dp^2 + p_t^2)^(1/4).

    Equals the turbulent law C_d A sqrt(2|dp|/rho) sign(dp) for |dp| >> p_t and is
    linear with a finite conductance through dp = 0, which keeps the model smooth.
    The fourth root is two square roots (correctly rounded, about 7x faster than ``pow``).
    """
    pt = p.orifice_transition_pressure_pa
    return (
        p.orifice_discharge_coefficient
        * area
        * math.sqrt(2.0 / p.fluid_density_kg_m3)
        * dp
        / math.sqrt(math.sqrt(dp * dp + pt * pt))
    )


#: softplus tails: above it ``log(1 + e^z) == z`` and below minus it ``log1p(e^z) == e^z`` in double precision
SOFTPLUS_LINEAR_Z = 30.0
SOFTPLUS_EXP_Z = 37.0


@kernel(inline="always")
def _softplus_of(x, z, scale, exp_z, log1p_exp_z):
    """``scale * log(1 + exp(x / scale))`` from ``z = x / scale``, ``exp(z)`` and ``log1p(exp(z))``.

    In the far tails it equals ``x`` (z > 30) or ``scale * exp(z)`` (z < -37, where
    ``log1p(e) == e`` in double precision); ``exp`` may have overflowed there (z > 709).
    """
    if z > SOFTPLUS_LINEAR_Z:
        return x
    if z < -SOFTPLUS_EXP_Z:
        return scale * exp_z
    return scale * log1p_exp_z


@kernel(inline="always")
def _softplus(x, scale):
    """``scale * log(1 + exp(x / scale))`` (see :func:`_softplus_of`), ``log1p`` only where it is used."""
    z = x / scale
    if z > SOFTPLUS_LINEAR_Z:
        return x
    e = math.exp(z)
    if z < -SOFTPLUS_EXP_Z:
        return scale * e
    return scale * math.log1p(e)


@kernel(inline="always")
def relief_flow(supply_pressure_pa, p):
    """Relief-valve flow [m^3/s], ``g_rel p_t log(1 + exp((P_s - P_relief) / p_t))``, zero more than
    :data:`SOFTPLUS_EXP_Z` (37) p_t below P_relief.

    There the softplus is ``p_t exp(z)`` < 8.5e-17 p_t: a flow below 1e-16 of the valve's own at P_relief + p_t
    (in every preset ``g_rel p_t`` is a tenth of the pump flow, so 1e-17 of it, under the round-off of the
    supply node's flow balance). The valve is shut in normal running; the cut saves its ``exp``.
    """
    pt = p.orifice_transition_pressure_pa
    excess = supply_pressure_pa - p.relief_pressure_pa
    if excess < -SOFTPLUS_EXP_Z * pt:
        return 0.0
    return p.relief_conductance_m3_s_per_pa * _softplus(excess, pt)


@kernel(inline="always")
def _edge_area(softplus_closing, p):
    """Metering-edge area [m^2] from the softplus of its closing twist (see :func:`metering_area`)."""
    s = softplus_closing * (1.0 / p.valve_closing_twist_rad)
    a_max = p.orifice_area_max_m2
    a_leak = p.orifice_area_leak_m2
    return a_leak + (a_max - a_leak) / (1.0 + s * s)


@kernel
def metering_area(closing_twist, p):
    """Area of a metering edge that closes for positive ``closing_twist`` [m^2].

    Fully open (orifice_area_max) at and beyond neutral in the opening direction,
    half closed at ``valve_closing_twist_rad``, tending to the leakage area.
    """
    return _edge_area(_softplus(closing_twist, 0.1 * p.valve_closing_twist_rad), p)


@kernel
def karnopp_friction(velocity, applied, breakaway, coulomb, viscous, stick_band):
    """Karnopp friction (paper eqs. 18-19, read as in Karnopp 1985) [N or N m].

    Inside the stick band the friction cancels the applied load up to the breakaway
    level; outside it is Coulomb plus viscous, opposing the motion.
    """
    if abs(velocity) < stick_band:
        return -max(-breakaway, min(breakaway, applied))
    return -math.copysign(coulomb, velocity) - viscous * velocity


@kernel
def mesh_torque(motor_angle, column_angle, motor_rate, column_rate, p):
    """Torque from the motor gear onto the column [N m]; zero inside the backlash gap."""
    z = motor_angle - column_angle
    b = p.backlash_rad
    if z > b:
        deflection = z - b
    elif z < -b:
        deflection = z + b
    else:
        return 0.0
    return p.mesh_stiffness_nm_per_rad * deflection + p.mesh_damping_nm_s_per_rad * (motor_rate - column_rate)


@kernel(inline="always")
def _chamber_rates_with_piston_flow(x, p, q_left, q_right, softplus_left, softplus_right, dx):
    """Chamber pressure rates [Pa/s] with the piston's displacement flow (MODEL_NOTES D7).

    ``q_left``/``q_right`` [m^3/s]: the valve's net flows into the chambers; ``softplus_left``/``_right``
    [Pa]: ``p_t log(1 + exp((P_o - P_chamber) / p_t))`` of each chamber (the caller evaluates them with
    its other elementary functions, four lanes per call). The piston travels
    ``x_p = l_p G y_L`` (positive: the left chamber grows) and displaces ``A_p dx_p/dt``; the chamber
    volumes are the dead volume plus the swept volume on each side of mid-stroke (each kept at least
    the dead volume, so a piston driven past the stroke cannot make a volume vanish). Each chamber has
    an anti-cavitation (replenishing) check valve from the return line, conductance ``g_r`` opening
    over the orifice transition pressure: a chamber that the pump cannot fill draws oil from the
    return instead of sinking far below it.
    """
    lever = p.piston_lever_m_per_rad * p.worm_rad_per_linkage_m
    x_p = lever * x[X_LINKAGE_POS]
    flow = p.piston_area_m2 * lever * x[X_LINKAGE_VEL]
    half = 0.5 * p.cylinder_length_m
    v0 = p.fluid_volume_m3
    v_left = v0 + p.piston_area_m2 * max(0.0, half + x_p)
    v_right = v0 + p.piston_area_m2 * max(0.0, half - x_p)
    g_r = p.replenishing_conductance_m3_s_per_pa
    fill_left = g_r * softplus_left
    fill_right = g_r * softplus_right
    beta = p.bulk_modulus_pa
    dx[X_LEFT_PRESSURE] = beta / v_left * (q_left - flow + fill_left)
    dx[X_RIGHT_PRESSURE] = beta / v_right * (q_right + flow + fill_right)


@kernel(inline="always")
def derivatives_into(t, x, u, p, dx, y):
    """Write dx/dt of the plant into ``dx`` (N_STATES) and its outputs into ``y`` (at least N_OUTPUTS).

    The model-function signature of the project (:func:`vehicle.model.derivatives_into` and
    :func:`scenarios.runtime.coupling.coupled_derivatives_into` alike). Pure: depends on (x, u, p)
    only; ``t`` [s] is unused (time invariant).

    Inlined into its callers at numba's IR level: the integrator calls it 4 times per sub-step, and
    a call passes the 57 fields of ``p`` one by one (21 % of the tick's plant time, measured).
    """
    n1 = p.motor_gear_ratio
    g = p.worm_rad_per_linkage_m
    # --- kinematics
    theta_k, uj_ratio = universal_joint(x[X_COLUMN_ANGLE], p.universal_joint_angle_rad)
    twist = theta_k - g * x[X_LINKAGE_POS]
    twist_rate = uj_ratio * x[X_COLUMN_RATE] - g * x[X_LINKAGE_VEL]
    torsion_torque = p.torsion_bar_stiffness_nm_per_rad * twist + p.torsion_bar_damping_nm_s_per_rad * twist_rate
    theta_sw = u[U_STEERING_WHEEL_ANGLE] if u[U_IMPOSED] > 0.5 else x[X_WHEEL_ANGLE_SW]
    column_spring = p.column_stiffness_nm_per_rad * (theta_sw - x[X_COLUMN_ANGLE])
    # --- hydraulic assist (acts on the worm, downstream of the torsion bar; piston flow optional, D7)
    ps = x[X_SUPPLY_PRESSURE]
    pl = x[X_LEFT_PRESSURE]
    pr = x[X_RIGHT_PRESSURE]
    po = p.return_pressure_pa
    # the plant's exp, log1p and tanh of this state, four lanes per call (scenarios.core.vecmath): the two
    # metering edges and the two replenishing check valves (used with piston flow) share one exp and one
    # log1p call; the relief valve (shut in normal running) has its own scalar calls where it opens
    edge_scale = 0.1 * p.valve_closing_twist_rad
    pt = p.orifice_transition_pressure_pa
    fill_left_excess, fill_right_excess = po - pl, po - pr
    z_neg = twist / edge_scale
    z_pos = -z_neg
    z_fill_left, z_fill_right = fill_left_excess * (1.0 / pt), fill_right_excess * (1.0 / pt)
    e_pos, e_neg, e_fill_left, e_fill_right = exp4((z_pos, z_neg, z_fill_left, z_fill_right))
    l_pos, l_neg, l_fill_left, l_fill_right = log1p4((e_pos, e_neg, e_fill_left, e_fill_right))
    col_rate = x[X_COLUMN_RATE]
    v_l = x[X_LINKAGE_VEL]
    w = x[X_ROAD_WHEEL_RATE]
    tanh_col, tanh_link, tanh_wheel, _ = tanh4((
        col_rate * (1.0 / p.column_friction_smoothing_rad_s), v_l * (1.0 / p.linkage_friction_smoothing_m_s),
        w * (1.0 / p.wheel_friction_smoothing_rad_s), 0.0))
    a_pos = _edge_area(_softplus_of(-twist, z_pos, edge_scale, e_pos, l_pos), p)  # open for positive twist
    a_neg = _edge_area(_softplus_of(twist, z_neg, edge_scale, e_neg, l_neg), p)  # closes for positive twist
    q_sl = orifice_flow(a_pos, ps - pl, p)
    q_rr = orifice_flow(a_pos, pr - po, p)
    q_sr = orifice_flow(a_neg, ps - pr, p)
    q_lr = orifice_flow(a_neg, pl - po, p)
    q_relief = relief_flow(ps, p)
    v0 = p.fluid_volume_m3
    beta = p.bulk_modulus_pa
    dx[X_SUPPLY_PRESSURE] = beta / v0 * (p.pump_flow_m3_s - q_sl - q_sr - q_relief)
    if p.piston_flow_in_chambers > 0.5:
        _chamber_rates_with_piston_flow(
            x, p, q_sl - q_lr, q_sr - q_rr,
            _softplus_of(fill_left_excess, z_fill_left, pt, e_fill_left, l_fill_left),
            _softplus_of(fill_right_excess, z_fill_right, pt, e_fill_right, l_fill_right), dx)
    else:
        chamber_volume = v0 + 0.5 * p.cylinder_length_m * p.piston_area_m2
        dx[X_LEFT_PRESSURE] = beta / chamber_volume * (q_sl - q_lr)
        dx[X_RIGHT_PRESSURE] = beta / chamber_volume * (q_sr - q_rr)
    assist_torque = p.piston_lever_m_per_rad * p.piston_area_m2 * (pl - pr)
    y[OUT_TORSION_BAR_TORQUE] = torsion_torque
    y[OUT_ASSIST_TORQUE] = assist_torque
    # --- DC motor, electrical (eq. 3 without the N1 on the inductance: MODEL_NOTES D3)
    motor_rate = x[X_MOTOR_RATE]
    dx[X_CURRENT] = (
        u[U_VOLTAGE] - p.armature_resistance_ohm * x[X_CURRENT] - p.back_emf_constant_v_s_per_rad * n1 * motor_rate
    ) * (1.0 / p.armature_inductance_h)
    # --- motor rotor (referred to the column) and mesh
    t_mesh = mesh_torque(x[X_MOTOR_ANGLE], x[X_COLUMN_ANGLE], motor_rate, x[X_COLUMN_RATE], p)
    motor_inertia_col = n1 * n1 * p.motor_inertia_kgm2
    dx[X_MOTOR_ANGLE] = motor_rate
    dx[X_MOTOR_RATE] = (
        n1 * p.torque_constant_nm_per_a * x[X_CURRENT] - n1 * n1 * p.motor_damping_nm_s_per_rad * motor_rate - t_mesh
    ) * (1.0 / motor_inertia_col)
    # --- column (eq. 1)
    dx[X_COLUMN_ANGLE] = col_rate
    dx[X_COLUMN_RATE] = (
        t_mesh
        + column_spring
        - uj_ratio * torsion_torque
        - p.column_damping_nm_s_per_rad * col_rate
        - p.column_coulomb_friction_nm * tanh_col
    ) * (1.0 / p.column_inertia_kgm2)
    # --- steering wheel
    if u[U_IMPOSED] > 0.5:
        dx[X_WHEEL_ANGLE_SW] = 0.0
        dx[X_WHEEL_RATE_SW] = 0.0
    else:
        dx[X_WHEEL_ANGLE_SW] = x[X_WHEEL_RATE_SW]
        dx[X_WHEEL_RATE_SW] = (
            -column_spring - p.steering_wheel_damping_nm_s_per_rad * x[X_WHEEL_RATE_SW] + u[U_DRIVER_TORQUE]
        ) * (1.0 / p.steering_wheel_inertia_kgm2)
    # --- linkage (eq. 12, b_r term dropped: MODEL_NOTES D4)
    wheel_torque = p.linkage_stiffness_nm_per_rad * (
        x[X_LINKAGE_POS] * (1.0 / p.linkage_ratio_m_per_rad) - x[X_ROAD_WHEEL_ANGLE]
    )
    applied = (
        p.forward_efficiency * g * (torsion_torque + assist_torque)
        - p.backward_efficiency * wheel_torque * (1.0 / p.linkage_ratio_m_per_rad)
        - p.linkage_damping_n_s_per_m * v_l
        - p.linkage_coulomb_friction_n * tanh_link
    )
    link_friction = 0.0
    if p.link_static_friction_n > 0.0 or p.link_coulomb_friction_n > 0.0:
        link_friction = karnopp_friction(
            v_l,
            applied,
            p.link_static_friction_n + p.link_coulomb_friction_n,
            p.link_coulomb_friction_n,
            p.link_viscous_friction_n_s_per_m,
            p.link_stick_velocity_m_s,
        )
    dx[X_LINKAGE_POS] = v_l
    dx[X_LINKAGE_VEL] = (applied + link_friction) * (1.0 / p.linkage_mass_kg)
    # --- road wheel (eq. 13)
    dx[X_ROAD_WHEEL_ANGLE] = w
    dx[X_ROAD_WHEEL_RATE] = (
        wheel_torque
        + u[U_ALIGNING_MOMENT]
        - p.wheel_damping_nm_s_per_rad * w
        - p.wheel_coulomb_friction_nm * tanh_wheel
        - p.wheel_stiffness_nm_per_rad * x[X_ROAD_WHEEL_ANGLE]
    ) * (1.0 / p.wheel_inertia_kgm2)


@njit
def derivatives(t, x, u, p):
    """dx/dt of the plant as a new array (``t`` unused: the plant is time invariant)."""
    dx = np.empty(N_STATES)
    derivatives_into(t, x, u, p, dx, np.empty(N_OUTPUTS))
    return dx


@kernel
def assist_torque(x, p):
    """Hydraulic assist torque on the worm shaft, l_p A_p (P_l - P_r) (eq. 8) [N m]."""
    return p.piston_lever_m_per_rad * p.piston_area_m2 * (x[X_LEFT_PRESSURE] - x[X_RIGHT_PRESSURE])


@kernel
def torsion_bar_torque(x, p):
    """Torque in the torsion bar, K_tr (theta_k - theta_wg) [N m]."""
    theta_k, _ = universal_joint(x[X_COLUMN_ANGLE], p.universal_joint_angle_rad)
    return p.torsion_bar_stiffness_nm_per_rad * (theta_k - p.worm_rad_per_linkage_m * x[X_LINKAGE_POS])


def neutral_state(p) -> np.ndarray:
    """The plant at rest, centred, with the hydraulics at their neutral equilibrium."""
    from scipy.optimize import brentq

    x = np.zeros(N_STATES)
    # neutral: both paths carry half the pump flow through two equal, fully open edges
    area = float(metering_area(0.0, p))

    def path_flow_error(p_supply: float) -> float:
        p_mid = 0.5 * (p_supply + p.return_pressure_pa)
        return 2.0 * orifice_flow(area, p_supply - p_mid, p) - p.pump_flow_m3_s

    p_supply = brentq(path_flow_error, p.return_pressure_pa + 1.0, 10.0 * p.relief_pressure_pa)
    x[X_SUPPLY_PRESSURE] = p_supply
    x[X_LEFT_PRESSURE] = x[X_RIGHT_PRESSURE] = 0.5 * (p_supply + p.return_pressure_pa)
    return x
