"""Steering plant against closed forms: kinematics, statics, energy balance, hydraulics."""

import math
from decimal import Decimal, getcontext

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from steering import plant as P
from steering.integrator import new_work, rk4_hold
from steering.parameters import SteeringParams, load_plant_preset

BASE, _ = load_plant_preset("paper")


def variant(**changes) -> SteeringParams:
    return SteeringParams(**{**BASE.model_dump(), **changes})


def settle(p, u, seconds, x0=None, n_sub=10):
    x = P.neutral_state(p) if x0 is None else x0.copy()
    work = new_work()
    for _ in range(round(seconds / 1e-3)):
        rk4_hold(x, u, p, 1e-3, n_sub, work)
    return x


def _atan_exact(y: float) -> float:
    """arctan(y) for |y| <= 0.05 from its series in 40-digit decimal arithmetic, rounded once to double."""
    getcontext().prec = 40
    x = Decimal(y)
    term, total, k = x, x, 1
    while abs(term) > Decimal(10) ** -45:
        term *= -x * x
        total += term / (2 * k + 1)
        k += 1
    return float(total)


def test_atan_series_is_atan_to_round_off():
    """Against the exact arctangent (not a library's, whose rounding varies with the CPU's SIMD path): the
    series' truncation is below 0.14 ulp and its double-precision evaluation rounds at most by about one
    ulp more (measured 0.98 ulp on this grid); bound 1.5 ulp."""
    y = np.concatenate([np.linspace(-P.ATAN_SERIES_MAX, P.ATAN_SERIES_MAX, 4001), [0.0, 1e-300, -1e-9]])
    series = np.array([P.atan_small(v) for v in y])
    exact = np.array([_atan_exact(v) for v in y])
    assert np.all(np.abs(series - exact) <= 1.5 * np.spacing(np.abs(exact)))


@pytest.mark.parametrize("n_substeps", [4, 10])
def test_one_call_over_a_tick_is_its_two_halves_bit_for_bit(n_substeps):
    """The loop advances the plant in one call per tick and in two halves only where the vehicle needs the
    mid-tick wheel angle; the two must agree exactly: the sub-step ``(h/2)/(n/2)`` is ``h/n`` in binary and
    each sub-step starts from t = 0 with the input held, so the operations are the same."""
    u = np.zeros(P.N_INPUTS)
    u[P.U_VOLTAGE] = 3.0
    u[P.U_ALIGNING_MOMENT] = 400.0
    p = BASE.numeric()
    x0 = settle(p, u, 0.05)
    one, halves = x0.copy(), x0.copy()
    work = new_work()
    u[P.U_VOLTAGE] = 5.0
    u[P.U_ALIGNING_MOMENT] = -800.0
    rk4_hold(one, u, p, 1e-3, n_substeps, work)
    for _ in range(2):
        rk4_hold(halves, u, p, 0.5e-3, n_substeps // 2, work)
    assert np.array_equal(one, halves)


@pytest.mark.parametrize("gamma_deg", [20.0, 25.0, 40.0, 59.0])
def test_universal_joint_matches_cardan_formula_and_its_derivative(gamma_deg):
    # 20 and 25 deg take the series arctangent (|y| <= 0.05), 40 and 59 deg libm's
    gamma = math.radians(gamma_deg)
    theta = np.linspace(-1.4, 1.4, 57)
    out = np.array([P.universal_joint(t, gamma)[0] for t in theta])
    # eq. 9 on the principal branch; agreement to round-off (1e-12)
    np.testing.assert_allclose(out, np.arctan(np.tan(theta) / math.cos(gamma)), atol=1e-12)
    # the ratio is d(out)/d(in): central difference, error O(h^2) = 1e-10
    h = 1e-5
    for t in (-2.5, -0.3, 0.0, 0.7, 4.0):
        numeric = (P.universal_joint(t + h, gamma)[0] - P.universal_joint(t - h, gamma)[0]) / (2 * h)
        assert P.universal_joint(t, gamma)[1] == pytest.approx(numeric, rel=1e-8)
    # extremes of the Cardan velocity ratio: 1/cos(gamma) at 0, cos(gamma) at pi/2
    assert P.universal_joint(0.0, gamma)[1] == pytest.approx(1.0 / math.cos(gamma), rel=1e-14)
    assert P.universal_joint(math.pi / 2, gamma)[1] == pytest.approx(math.cos(gamma), rel=1e-12)
    # continuous over turns: one output turn per input turn
    for t in (0.3, 2.0):
        assert P.universal_joint(t + 2 * math.pi, gamma)[0] == pytest.approx(
            P.universal_joint(t, gamma)[0] + 2 * math.pi, abs=1e-12
        )


def test_static_ratio_of_the_unloaded_chain_is_the_gear_train():
    # no road-wheel spring, no aligning moment: at rest the torsion bar carries no torque,
    # so delta = theta_k / (G N_M) exactly, and the column sits on the steering wheel
    params = variant(
        wheel_stiffness_nm_per_rad=0.0,
        wheel_coulomb_friction_nm=0.0,
        column_coulomb_friction_nm=0.0,
        linkage_coulomb_friction_n=0.0,
    )
    p = params.numeric()
    u = np.zeros(P.N_INPUTS)
    u[P.U_IMPOSED] = 1.0
    u[P.U_STEERING_WHEEL_ANGLE] = 1.0
    x = settle(p, u, 4.0)
    theta_k, _ = P.universal_joint(x[P.X_COLUMN_ANGLE], p.universal_joint_angle_rad)
    assert x[P.X_COLUMN_ANGLE] == pytest.approx(1.0, abs=1e-9)
    assert x[P.X_ROAD_WHEEL_ANGLE] * params.overall_steering_ratio == pytest.approx(theta_k, rel=1e-7)
    assert params.overall_steering_ratio == pytest.approx(
        params.worm_gear_ratio / params.sector_gear_ratio * params.linkage_ratio_m_per_rad / params.pitman_arm_radius_m,
        rel=1e-15,
    )


def test_motor_steady_state_and_static_torque_balance_with_efficiencies():
    # constant voltage, no Coulomb friction: the rest position satisfies, in closed form,
    # i = V/R (no back-EMF at rest), T_tb * d(theta_k)/d(theta) = N1 K_t i (column statics), and
    # K_fw delta = (eta_f / eta_B) G N_M (T_tb + T_HP) (linkage and wheel statics)
    params = variant(
        column_coulomb_friction_nm=0.0,
        linkage_coulomb_friction_n=0.0,
        wheel_coulomb_friction_nm=0.0,
        forward_efficiency=0.9,
        backward_efficiency=0.8,
    )
    p = params.numeric()
    u = np.zeros(P.N_INPUTS)
    u[P.U_VOLTAGE] = 0.4
    x = settle(p, u, 12.0)  # slowest mode about 0.5 s: 12 s settles to 1e-10
    assert np.max(np.abs(P.derivatives(0.0, x, u, p)[[P.X_COLUMN_ANGLE, P.X_ROAD_WHEEL_ANGLE]])) < 1e-9
    current = 0.4 / params.armature_resistance_ohm
    assert x[P.X_CURRENT] == pytest.approx(current, rel=1e-7)
    _, uj_ratio = P.universal_joint(x[P.X_COLUMN_ANGLE], p.universal_joint_angle_rad)
    t_tb = P.torsion_bar_torque(x, p)
    assert t_tb * uj_ratio == pytest.approx(
        params.motor_gear_ratio * params.torque_constant_nm_per_a * current, rel=1e-6
    )
    lhs = params.wheel_stiffness_nm_per_rad * x[P.X_ROAD_WHEEL_ANGLE]
    rhs = 0.9 / 0.8 * params.worm_rad_per_linkage_m * params.linkage_ratio_m_per_rad * (t_tb + P.assist_torque(x, p))
    assert lhs == pytest.approx(rhs, rel=1e-6)


def stored_energy(x, params: SteeringParams) -> float:
    """Kinetic, spring and inductor energy, written out independently of the model code."""
    n1 = params.motor_gear_ratio
    g = params.worm_rad_per_linkage_m
    theta_k = math.atan2(math.sin(x[3]), math.cos(x[3]) * math.cos(params.universal_joint_angle_rad))
    theta_k += 2 * math.pi * round((x[3] - theta_k) / (2 * math.pi))
    return 0.5 * (
        params.armature_inductance_h * x[0] ** 2
        + n1**2 * params.motor_inertia_kgm2 * x[2] ** 2
        + params.column_inertia_kgm2 * x[4] ** 2
        + params.steering_wheel_inertia_kgm2 * x[6] ** 2
        + params.linkage_mass_kg * x[8] ** 2
        + params.wheel_inertia_kgm2 * x[10] ** 2
        + params.mesh_stiffness_nm_per_rad * (x[1] - x[3]) ** 2
        + params.column_stiffness_nm_per_rad * (x[3] - x[5]) ** 2
        + params.torsion_bar_stiffness_nm_per_rad * (theta_k - g * x[7]) ** 2
        + params.linkage_stiffness_nm_per_rad * (x[7] / params.linkage_ratio_m_per_rad - x[9]) ** 2
        + params.wheel_stiffness_nm_per_rad * x[9] ** 2
    )


def test_energy_balance_without_dissipation_except_the_armature_resistance():
    # every damper and friction off, efficiencies 1, hydraulic piston negligible: the only
    # loss is R i^2, so E(t) + int R i^2 dt = E(0). Radau at rtol 1e-11 makes the balance
    # good to ~1e-9 of E(0); 1e-7 leaves room for the finite-difference free derivatives.
    # A 1e-15 m^2 piston is outside the plausibility range (steering.parameters.STEERING_RANGES): this
    # mathematical plant is built without validation.
    params = SteeringParams.model_construct(**{**BASE.model_dump(), **dict(
        motor_damping_nm_s_per_rad=0.0,
        mesh_damping_nm_s_per_rad=0.0,
        steering_wheel_damping_nm_s_per_rad=0.0,
        column_damping_nm_s_per_rad=0.0,
        column_coulomb_friction_nm=0.0,
        torsion_bar_damping_nm_s_per_rad=0.0,
        linkage_damping_n_s_per_m=0.0,
        linkage_coulomb_friction_n=0.0,
        wheel_damping_nm_s_per_rad=0.0,
        wheel_coulomb_friction_nm=0.0,
        forward_efficiency=1.0,
        backward_efficiency=1.0,
        piston_area_m2=1e-15,
    )})
    p = params.numeric()
    u = np.zeros(P.N_INPUTS)
    x0 = P.neutral_state(p)
    x0[P.X_ROAD_WHEEL_ANGLE] = 0.02
    x0[P.X_COLUMN_RATE] = 0.5
    e0 = stored_energy(x0, params)

    def rhs(t, y):
        dx = P.derivatives(t, y[:-1], u, p)
        return np.append(dx, params.armature_resistance_ohm * y[P.X_CURRENT] ** 2)

    sol = solve_ivp(rhs, (0.0, 0.05), np.append(x0, 0.0), method="Radau", rtol=1e-11, atol=1e-13, dense_output=False)
    assert sol.success
    balance = [stored_energy(y[:-1], params) + y[-1] for y in sol.y.T]
    assert sol.y[-1, -1] > 1e-3 * e0  # the resistor did dissipate something
    np.testing.assert_allclose(balance, e0, rtol=1e-7)


def test_hydraulic_neutral_equilibrium_and_assist_direction():
    p = BASE.numeric()
    x = P.neutral_state(p)
    u = np.zeros(P.N_INPUTS)
    dx = P.derivatives(0.0, x, u, p)
    # pressures at equilibrium to round-off of the 1e6 Pa states (rate below 1e-6 Pa/s)
    assert np.max(np.abs(dx[[P.X_SUPPLY_PRESSURE, P.X_LEFT_PRESSURE, P.X_RIGHT_PRESSURE]])) < 1e-6
    # turbulent closed form of the neutral bridge: two equal orifices in series per path,
    # each carrying Q/2: P_s = 2 * rho/2 * (Q / (2 C_d A))^2, inside 1 % (regularisation at 1 bar)
    area = P.metering_area(0.0, p)
    expected = 2 * 0.5 * p.fluid_density_kg_m3 * (p.pump_flow_m3_s / 2 / (p.orifice_discharge_coefficient * area)) ** 2
    assert x[P.X_SUPPLY_PRESSURE] == pytest.approx(expected, rel=1e-2)
    # twisting the torsion bar positively builds a positive assist torque
    x[P.X_COLUMN_ANGLE] = 1e-3
    d = P.derivatives(0.0, x, u, p)
    assert d[P.X_LEFT_PRESSURE] > 0.0 > d[P.X_RIGHT_PRESSURE]


def test_orifice_law_limits():
    p = BASE.numeric()
    a = 1e-6
    dp = 5e6
    turbulent = p.orifice_discharge_coefficient * a * math.sqrt(2 * dp / p.fluid_density_kg_m3)
    # for dp = 50 p_t the regularised law is within (1 + 1/2500)^(-1/4) - 1 = 1e-4 of the turbulent one
    assert P.orifice_flow(a, dp, p) == pytest.approx(turbulent, rel=2e-4)
    assert P.orifice_flow(a, -dp, p) == pytest.approx(-turbulent, rel=2e-4)
    assert P.orifice_flow(a, 0.0, p) == 0.0


def test_karnopp_friction_law():
    # stick: cancels the applied load up to break-away; slip: Coulomb plus viscous, opposing motion
    assert P.karnopp_friction(0.0, 3.0, 5.0, 4.0, 0.1, 1e-3) == -3.0
    assert P.karnopp_friction(0.0, -30.0, 5.0, 4.0, 0.1, 1e-3) == 5.0
    assert P.karnopp_friction(2.0, 30.0, 5.0, 4.0, 0.1, 1e-3) == pytest.approx(-4.2)
    assert P.karnopp_friction(-2.0, 30.0, 5.0, 4.0, 0.1, 1e-3) == pytest.approx(4.2)


def test_backlash_dead_band_transmits_nothing_inside_the_gap():
    p = variant(backlash_rad=0.01).numeric()
    assert P.mesh_torque(0.005, 0.0, 1.0, 0.0, p) == 0.0
    k = p.mesh_stiffness_nm_per_rad
    assert P.mesh_torque(0.015, 0.0, 0.0, 0.0, p) == pytest.approx(k * 0.005)
    assert P.mesh_torque(-0.015, 0.0, 0.0, 0.0, p) == pytest.approx(-k * 0.005)
