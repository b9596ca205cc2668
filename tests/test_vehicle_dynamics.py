"""Nonlinear vehicle model: momentum balance, roll closed form, relaxation, presets, validation, broadside."""

import math

import numpy as np
import pydantic
import pytest

import firing
import vehicle
from scenarios.core.parameters import FrozenParams, ParameterError, load_sourced_yaml
from studies.broadside_check import broadside
from vehicle import model
from vehicle.params import GRAVITY_M_S2, PRESET_DIR, VehicleParams, static_axle_loads

BOXER = "8x8_boxer_like"


def tyres_off(params):
    """Numeric parameters with zero tyre forces (linear tyre of zero stiffness)."""
    n = len(params.axles)
    return params.numeric()._replace(
        tyre_model=0.0, axle_cornering_stiffness_n_per_rad=np.zeros(n), axle_aligning_stiffness_nm_per_rad=np.zeros(n)
    )


def broadside_inputs(recoil, x_t=0.5, z_t=0.9):
    turret = firing.fixed_turret(
        firing.geometry(
            ring_centre_x_m=x_t, ring_centre_y_m=0.0, ring_centre_z_m=z_t, trunnion_forward_m=0.0, trunnion_height_m=0.0
        ),
        math.pi / 2,
        0.0,
    )

    def inputs(t, x):
        loads = firing.firing_loads(t, x[model.HEADING], recoil, turret)
        u = np.zeros(model.N_INPUTS)
        u[[model.DISTURBANCE_FX, model.DISTURBANCE_FY, model.DISTURBANCE_MX, model.DISTURBANCE_MZ]] = loads[
            [0, 1, 3, 5]
        ]
        return u

    return inputs


@pytest.mark.parametrize("roll", [False, True])
def test_impulse_momentum_with_tyre_forces_off(roll):
    # Body-frame lateral momentum: m (dv/dt + u r) - m_s h phi'' = F_y, so
    # m (dv + u dpsi) - m_s h dphi' = int F_y dt exactly; I_z dr = int M_z dt.
    # RK4 with inputs at the stage times integrates the piecewise-linear trapezoid pulse (kinks on
    # the 1 ms grid) exactly, so the residual is round-off; 0.1 % is the acceptance bound.
    params = vehicle.with_options(vehicle.load_preset(BOXER), **{"roll.enabled": roll})
    p = tyres_off(params)
    gun = firing.load_gun("105mm_class")
    recoil = firing.pulse_recoil(gun, shot_times_s=(0.01,))
    t, x, _ = model.simulate(p, model.initial_state(11.0), 0.06, 1e-3, broadside_inputs(recoil))
    impulse = gun.transmitted_impulse_ns
    fy_impulse, mz_impulse = -impulse, -0.5 * impulse  # gun left: F_y = -F_r, M_z = x_t F_y
    d = x[-1] - x[0]
    lhs = p.mass_kg * (d[model.LATERAL_VELOCITY] + 11.0 * d[model.HEADING])
    if roll:
        lhs -= p.sprung_mass_kg * p.sprung_cg_above_roll_axis_m * d[model.ROLL_RATE]
    assert lhs == pytest.approx(fy_impulse, rel=1e-3)
    assert p.yaw_inertia_kgm2 * d[model.YAW_RATE] == pytest.approx(mz_impulse, rel=1e-3)


def test_pure_side_force_changes_lateral_velocity_only():
    # With M_z = 0 (trunnion over the CG) the yaw rate stays 0 and m dv = int F_y (0.1 %).
    params = vehicle.with_options(vehicle.load_preset(BOXER), **{"roll.enabled": False})
    p = tyres_off(params)
    gun = firing.load_gun("105mm_class")
    recoil = firing.pulse_recoil(gun, shot_times_s=(0.01,), shape="half_sine", duration_s=0.04)
    t, x, _ = model.simulate(p, model.initial_state(11.0), 0.06, 1e-3, broadside_inputs(recoil, x_t=0.0))
    assert np.all(x[:, model.YAW_RATE] == 0.0)
    assert p.mass_kg * x[-1, model.LATERAL_VELOCITY] == pytest.approx(-gun.transmitted_impulse_ns, rel=1e-3)


def steady_turn(params, u, delta):
    """Equilibrium (v, r, phi, p) of the linear-tyre model with roll, by one affine solve."""
    p = params.numeric()
    free = [model.LATERAL_VELOCITY, model.YAW_RATE, model.ROLL_ANGLE, model.ROLL_RATE]
    x0 = model.initial_state(u)
    inp = np.zeros(model.N_INPUTS)
    inp[model.ROAD_WHEEL_ANGLE] = delta
    f0 = model.derivatives(0.0, x0, inp, p)[free]
    jac = np.empty((4, 4))
    for j, s in enumerate(free):
        x1 = x0.copy()
        x1[s] += 1.0
        jac[:, j] = model.derivatives(0.0, x1, inp, p)[free] - f0
    x = x0.copy()
    x[free] = np.linalg.solve(jac, -f0)
    return x, model.outputs(0.0, x, inp, p), p


@pytest.mark.parametrize("name", vehicle.list_presets())
def test_steady_roll_and_load_transfer_match_closed_form(name):
    params = vehicle.with_options(
        vehicle.load_preset(name), **{"tyre.model": "linear", "tyre.relaxation_enabled": False}
    )
    x, y, p = steady_turn(params, 12.0, 0.02)
    ay = y[model.OUT_LATERAL_ACCEL]
    assert ay == pytest.approx(12.0 * x[model.YAW_RATE], rel=1e-12)  # steady: dv/dt = 0
    roll = params.roll
    h = roll.sprung_cg_height_m - roll.roll_centre_height_m
    k_total = sum(a.roll_stiffness_nm_per_rad for a in params.axles)
    phi_closed = roll.sprung_mass_kg * h * ay / (k_total - roll.sprung_mass_kg * GRAVITY_M_S2 * h)
    # affine model, one linear solve: round-off only -> 1e-9
    assert x[model.ROLL_ANGLE] == pytest.approx(phi_closed, rel=1e-9)
    assert x[model.ROLL_ANGLE] > 0.0  # left turn: right side down (ISO)
    transfers = y[model.OUT_AXLE_TRANSFER_0 : model.OUT_AXLE_TRANSFER_0 + len(params.axles)]
    forces = y[model.OUT_AXLE_FORCE_0 : model.OUT_AXLE_FORCE_0 + len(params.axles)]
    for a, dfz, fy in zip(params.axles, transfers, forces, strict=True):
        expected = (a.roll_stiffness_nm_per_rad * phi_closed + roll.roll_centre_height_m * fy) / a.track_m
        assert dfz == pytest.approx(expected, rel=1e-9)
    # whole-vehicle overturning balance about the ground (independent of the per-axle split):
    # sum t_i dF_i = m_s a_y (h + h_rc) + (m - m_s) a_y h_rc + m_s g h phi
    overturning = (
        roll.sprung_mass_kg * ay * (h + roll.roll_centre_height_m)
        + (params.mass_kg - roll.sprung_mass_kg) * ay * roll.roll_centre_height_m
        + roll.sprung_mass_kg * GRAVITY_M_S2 * h * phi_closed
    )
    assert sum(a.track_m * d for a, d in zip(params.axles, transfers, strict=True)) == pytest.approx(
        overturning, rel=1e-9
    )


def test_magic_formula_steady_turn_with_load_transfer_is_consistent():
    # MF tyres, roll on: integrate to steady state; the lateral force balance m a_y = sum F_y and
    # the moment balance sum x_i F_yi = 0 must hold (to the settling residual, 1e-6 relative), and the
    # roll angle must equal the closed form in terms of the achieved a_y (same reason).
    params = vehicle.with_options(vehicle.load_preset(BOXER), **{"tyre.relaxation_enabled": False})
    p = params.numeric()
    inp = np.zeros(model.N_INPUTS)
    inp[model.ROAD_WHEEL_ANGLE] = 0.1
    _, xs, ys = model.simulate(p, model.initial_state(12.0), 12.0, 2e-3, lambda t, x: inp)
    y = ys[-1]
    n = len(params.axles)
    forces = y[model.OUT_AXLE_FORCE_0 : model.OUT_AXLE_FORCE_0 + n]
    ay = y[model.OUT_LATERAL_ACCEL]
    assert params.mass_kg * ay == pytest.approx(forces.sum(), rel=1e-6)
    assert abs(p.axle_x_m @ forces) < 1e-6 * abs(forces.sum()) * 2.5
    h, ms = p.sprung_cg_above_roll_axis_m, p.sprung_mass_kg
    phi = ms * h * ay / (p.axle_roll_stiffness_nm_per_rad.sum() - ms * GRAVITY_M_S2 * h)
    assert xs[-1, model.ROLL_ANGLE] == pytest.approx(phi, rel=1e-6)
    assert 1.0 < ay < 5.0  # moderate turn, far from the friction limit (about 6 m/s^2)


def test_relaxation_is_a_first_order_lag_with_length_sigma():
    # Huge mass and inertia freeze v and r: the transient slip then obeys
    # alpha' = -k delta (1 - exp(-u t / sigma)) exactly; RK4 at 1 ms on a 68 ms time constant: 1e-9.
    params = vehicle.with_options(vehicle.load_preset(BOXER), **{"tyre.model": "linear", "roll.enabled": False})
    p = params.numeric()._replace(mass_kg=1e15, yaw_inertia_kgm2=1e15)
    u, delta = 11.0, 0.01
    inp = np.zeros(model.N_INPUTS)
    inp[model.ROAD_WHEEL_ANGLE] = delta
    t, x, _ = model.simulate(p, model.initial_state(u), 0.2, 1e-3, lambda t, x: inp)
    sigma = params.tyre.relaxation_length_m
    for i, axle in enumerate(params.axles):
        expected = -axle.steer_ratio * delta * (1 - np.exp(-u * t / sigma))
        np.testing.assert_allclose(x[:, model.TRANSIENT_SLIP_0 + i], expected, rtol=0, atol=1e-9 * delta)


def test_speed_profile_and_longitudinal_force():
    times, speeds = np.array([0.0, 2.0, 4.0]), np.array([10.0, 14.0, 14.0])
    assert model.speed_profile(1.0, times, speeds) == (12.0, 2.0)
    assert model.speed_profile(5.0, times, speeds) == (14.0, 0.0)
    params = vehicle.load_preset(BOXER)
    p = params.numeric()

    def inputs(t, x):
        u = np.zeros(model.N_INPUTS)
        u[model.LONGITUDINAL_ACCEL] = model.speed_profile(t, times, speeds)[1]
        u[model.DISTURBANCE_FX] = -1000.0
        return u

    _, x, _ = model.simulate(p, model.initial_state(10.0), 1.5, 1e-3, inputs)
    # du/dt = a_x + F_x/m with inputs constant inside the first segment: RK4 is exact on linear
    # growth, round-off only (1e-12). (A step straddling a breakpoint would see the jump.)
    assert x[-1, model.FORWARD_SPEED] == pytest.approx(10.0 + 1.5 * (2.0 - 1000.0 / p.mass_kg), rel=1e-12)


def test_straight_running_is_an_equilibrium():
    for name in vehicle.list_presets():
        p = vehicle.load_preset(name).numeric()
        dx = model.derivatives(0.0, model.initial_state(10.0), np.zeros(model.N_INPUTS), p)
        assert np.all(dx[[model.LATERAL_VELOCITY, model.YAW_RATE, model.ROLL_RATE]] == 0.0)


# --- presets and parameters ----------------------------------------------------------------------


def test_presets_and_their_properties():
    assert vehicle.list_presets() == ["4x4_generic", "6x6_generic", "8x8_boxer_like", "8x8_generic_25t"]
    for name in vehicle.list_presets():
        params, sources = vehicle.load_preset_with_sources(name)
        assert params.name == name and 2 <= len(params.axles) <= 5
        assert all(isinstance(s, str) and s for s in sources.values())
        loads = static_axle_loads(params)
        assert loads.sum() == pytest.approx(params.mass_kg * GRAVITY_M_S2, rel=1e-12)
        assert abs(loads @ [a.x_m for a in params.axles]) < 1e-9 * loads.sum()
        k_deg_per_g = vehicle.steady_cornering(params, 10.0).understeer_gradient_deg_per_g
        assert 0.3 < k_deg_per_g < 1.5, name  # mildly understeering
        with pytest.raises(pydantic.ValidationError):
            params.mass_kg = 1.0  # frozen
    boxer = vehicle.load_preset(BOXER)
    assert [a.steer_ratio for a in boxer.axles][1] == pytest.approx(0.657, abs=1e-4)  # Chrono MROLE
    assert [a.steer_ratio for a in boxer.axles][2:] == [0.0, 0.0]
    coeffs = boxer.tyre.coefficients
    fz0 = coeffs.fnomin_n * boxer.tyre.nominal_load_scale
    per_tyre = static_axle_loads(boxer) / 2
    assert np.all(np.abs(per_tyre / fz0 - 1) < 0.41)  # inside the fit's dfz range after scaling


def test_unknown_preset_names_a_close_match():
    with pytest.raises(ParameterError, match="8x8_boxer_like"):
        vehicle.load_preset("8x8_boxerlike")


@pytest.mark.parametrize(
    "change,field",
    [
        ({"mass_kg": -1.0}, "mass_kg"),
        ({"tyre.road_friction_scale": 0.0}, "road_friction_scale"),
        ({"tyre.model": "brush"}, "model"),
        ({"roll.sprung_mass_kg": 1e6}, "sprung_mass_kg"),
        ({"nonexistent": 1.0}, "nonexistent"),
        ({"axles": []}, "axles"),
    ],
)
def test_bad_values_raise_parameter_error_naming_the_field(change, field):
    with pytest.raises(ParameterError, match=field):
        vehicle.with_options(vehicle.load_preset(BOXER), **change)


def test_inconsistent_cornering_stiffness_is_rejected():
    data = vehicle.load_preset(BOXER).model_dump()
    data["axles"][0]["cornering_stiffness_n_per_rad"] *= 1.05
    with pytest.raises(ValueError, match=r"axles\.0\.cornering_stiffness_n_per_rad"):
        VehicleParams.model_validate(data)


def test_preset_file_errors(tmp_path):
    text = (PRESET_DIR / "4x4_generic.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        text.replace('mass_kg: {value: 12000, source: "assumed: 12 t class 4x4"}', "mass_kg: {value: 12000}")
    )
    with pytest.raises(ParameterError, match="mass_kg: missing 'source'"):
        load_sourced_yaml(bad, VehicleParams)
    bad.write_text(text.replace("mass_kg:", "mas_kg:"))
    with pytest.raises(ParameterError, match="mass_kg: Field required|mas_kg"):
        load_sourced_yaml(bad, VehicleParams)
    bad.write_text(text.replace("steer_ratio: {value: 1.0", "ackermann: {value: true"))
    with pytest.raises(ParameterError, match="ackermann_turn_centre_x_m"):
        load_sourced_yaml(bad, VehicleParams)
    assert issubclass(VehicleParams, FrozenParams)


# --- broadside shot (DESIGN.md section 5) ------------------------------------------------------------


def test_broadside_105mm_on_boxer_like_order_of_magnitude():
    # DESIGN.md §5 rough figures: ~2.3 deg/s peak yaw rate, ~1 deg heading, ~1 m drift within 5 s.
    # Order-of-magnitude bounds (factor ~3 each way): the figures depend on estimated values.
    f = broadside(recoil_model="pulse")
    assert -7.0 < f.peak_yaw_rate_deg_s < -0.8  # gun left: recoil pushes right, yaws clockwise
    assert f.time_of_peak_after_shot_s < 0.1  # inside or right at the end of the 45 ms pulse
    assert -3.0 < f.heading_change_deg < -0.2
    assert -3.0 < f.lateral_drift_m < -0.2
    mirrored = broadside(recoil_model="pulse", azimuth_rad=-math.pi / 2)
    # mirror symmetry of the vehicle (symmetrised tyres, mirrored loads): figures change sign
    assert mirrored.peak_yaw_rate_deg_s == pytest.approx(-f.peak_yaw_rate_deg_s, rel=1e-9)
    assert mirrored.heading_change_deg == pytest.approx(-f.heading_change_deg, rel=1e-9)
    assert mirrored.lateral_drift_m == pytest.approx(-f.lateral_drift_m, rel=1e-9)


@pytest.mark.parametrize("tyre", ["magic_formula", "linear"])
def test_derivatives_alone_equal_those_of_the_full_evaluation(tyre):
    """``derivatives_into`` skips the output-only work (aligning moments, outputs): same ``dx``, bit for bit."""
    params = vehicle.with_options(vehicle.load_preset("8x8_boxer_like"), **{"tyre.model": tyre})
    p = params.numeric()
    rng = np.random.default_rng(4)
    for _ in range(20):
        x = model.initial_state(12.0)
        x[[model.LATERAL_VELOCITY, model.YAW_RATE, model.HEADING, model.ROLL_ANGLE, model.ROLL_RATE]] = rng.normal(
            0.0, [0.5, 0.1, 1.0, 0.02, 0.05]
        )
        x[model.TRANSIENT_SLIP_0 :] = rng.normal(0.0, 0.03, model.N_STATES - model.TRANSIENT_SLIP_0)
        u = rng.normal(0.0, [0.05, 1e4, 2e4, 1e4, 3e4, 0.5])
        full, y = np.zeros(model.N_STATES), np.zeros(model.N_OUTPUTS)
        model.evaluate_into(0.0, x, u, p, full, y)
        alone, scratch = np.zeros(model.N_STATES), np.full(model.N_OUTPUTS, 7.0)
        model.derivatives_into(0.0, x, u, p, alone, scratch)
        np.testing.assert_array_equal(alone, full)
        # scratch is working storage: it holds the same per-axle slip, force and transfer as the outputs
        axles = [
            slot + i
            for slot in (model.OUT_AXLE_SLIP_0, model.OUT_AXLE_FORCE_0, model.OUT_AXLE_TRANSFER_0)
            for i in range(p.axle_x_m.shape[0])
        ]
        np.testing.assert_array_equal(scratch[axles], y[axles])
        assert y[model.OUT_ALIGNING_MOMENT] != 0.0  # the full evaluation did compute the moments


def test_load_transfer_is_the_fixed_point_at_0p4_g():
    # Boxer-like 8x8, MF tyres, roll on, at a quasi-steady 0.4 g left turn (yaw rate a_y/u, the static
    # roll angle of a_y, the steer that makes sum F_y = m a_y). Each axle's load transfer must solve
    # dF = dF_elastic + h_rc F_y(dF) / t; scipy's brentq solves it independently (xtol 1e-9 N). The
    # model's three evaluations (plain step, secant step) leave a residual of at most 5.4 N at 0.4 g
    # (studies.load_transfer_cost) and the map contracts by < 0.1, so its transfer is within 6 N of the
    # root: bound 12 N. Two plain passes would be 140-500 N off here.
    from scipy.optimize import brentq

    from vehicle.tyre import mf_force

    params = vehicle.with_options(vehicle.load_preset(BOXER), **{"tyre.relaxation_enabled": False})
    p = params.numeric()
    speed, ay = 12.0, 0.4 * GRAVITY_M_S2
    x = model.initial_state(speed)
    x[model.YAW_RATE] = ay / speed
    h, ms = p.sprung_cg_above_roll_axis_m, p.sprung_mass_kg
    x[model.ROLL_ANGLE] = ms * h * ay / (p.axle_roll_stiffness_nm_per_rad.sum() - ms * GRAVITY_M_S2 * h)
    inp = np.zeros(model.N_INPUTS)
    n = len(params.axles)

    def force_excess(delta):
        inp[model.ROAD_WHEEL_ANGLE] = delta
        y = model.outputs(0.0, x, inp, p)
        return y[model.OUT_AXLE_FORCE_0 : model.OUT_AXLE_FORCE_0 + n].sum() - p.mass_kg * ay

    inp[model.ROAD_WHEEL_ANGLE] = brentq(force_excess, 0.0, 0.3, xtol=1e-12)
    y = model.outputs(0.0, x, inp, p)
    c, mu = p.mf_coefficients, p.road_friction_scale
    for i, axle in enumerate(params.axles):
        alpha = y[model.OUT_AXLE_SLIP_0 + i]
        half = 0.5 * p.axle_static_load_n[i]
        elastic = axle.roll_stiffness_nm_per_rad * x[model.ROLL_ANGLE] / axle.track_m

        def residual(dfz, alpha=alpha, half=half, elastic=elastic, track=axle.track_m):
            fy = mf_force(alpha, half - dfz, c, mu) - mf_force(-alpha, half + dfz, c, mu)
            return dfz - elastic - p.roll_centre_height_m * fy / track

        root = brentq(residual, elastic - half, elastic + half, xtol=1e-9)
        assert y[model.OUT_AXLE_TRANSFER_0 + i] == pytest.approx(root, abs=12.0), i
        # the roll-centre term is a sizeable part of the transfer: the check is not vacuous
        assert abs(root - elastic) > 1000.0
