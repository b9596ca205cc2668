"""Linear n-axle model: closed-form steady cornering, classic bicycle, independent python-control assembly."""

import control
import numpy as np
import pytest

import vehicle
from vehicle import model
from vehicle.params import GRAVITY_M_S2, VehicleParams, load_tyre_coefficients

SPEEDS = (5.0, 11.1, 25.0)


def synthetic(n_axles, steer_ratios, roll=False):
    """A linear-tyre vehicle with unequal axle stiffnesses (general case, not a preset)."""
    xs = np.linspace(2.4, -2.2, n_axles) + 0.03 * np.arange(n_axles) ** 2
    axles = [dict(x_m=float(x), cornering_stiffness_n_per_rad=3.0e5 + 4.0e4 * i, steer_ratio=k, track_m=2.3,
                  roll_stiffness_nm_per_rad=8e5, roll_damping_nms_per_rad=7e4)
             for i, (x, k) in enumerate(zip(xs, steer_ratios, strict=True))]
    return VehicleParams.model_validate(dict(
        name=f"synthetic_{n_axles}", mass_kg=2.0e4, yaw_inertia_kgm2=9.0e4, cg_height_m=1.3, axles=axles,
        tyre=dict(model="linear", coefficient_set="goodyear_335_65r22_5_g275",
                  coefficients=load_tyre_coefficients("goodyear_335_65r22_5_g275")[0], nominal_load_scale=1.5,
                  road_friction_scale=1.0, relaxation_length_m=0.7, relaxation_enabled=False),
        roll=dict(enabled=roll, sprung_mass_kg=1.7e4, sprung_roll_inertia_kgm2=1.5e4, sprung_cg_height_m=1.45,
                  roll_centre_height_m=0.5)))


CASES = [
    synthetic(2, (1.0, 0.0)),
    synthetic(3, (1.0, 0.4, 0.0)),
    synthetic(4, (1.0, 0.6, 0.0, -0.2)),
    synthetic(5, (1.0, 0.7, 0.3, 0.0, 0.0)),
] + [vehicle.load_preset(name) for name in vehicle.list_presets()]


def closed_form(p, u):
    """n-axle steady state in understeer-gradient form, written out from the force/moment balance."""
    x = np.array([a.x_m for a in p.axles])
    k = np.array([a.steer_ratio for a in p.axles])
    c = np.array([a.cornering_stiffness_n_per_rad for a in p.axles])
    d = c.sum() * (c * k * x).sum() - (c * x).sum() * (c * k).sum()
    wheelbase = (c.sum() * (c * x * x).sum() - (c * x).sum() ** 2) / d
    gradient = -p.mass_kg * (c * x).sum() / d
    r_gain = u / (wheelbase + gradient * u * u)
    return r_gain, u * r_gain, gradient, wheelbase


@pytest.mark.parametrize("params", CASES, ids=lambda p: p.name)
@pytest.mark.parametrize("u", SPEEDS)
def test_steady_state_gains_match_closed_form(params, u):
    # Exact linear algebra on both sides: only round-off (condition ~1e3 x eps) separates them,
    # so 1e-9 relative is the acceptance bound with margin.
    r_gain, ay_gain, _, _ = closed_form(params, u)
    dc = vehicle.linearize(params, u).dcgain()
    out = vehicle.linearize(params, u).output_labels
    assert dc[out.index("yaw_rate_rad_s"), 0] == pytest.approx(r_gain, rel=1e-9)
    assert dc[out.index("lateral_accel_m_s2"), 0] == pytest.approx(ay_gain, rel=1e-9)
    sc = vehicle.steady_cornering(params, u)
    assert sc.yaw_rate_gain_per_s == pytest.approx(r_gain, rel=1e-9)
    assert sc.lateral_accel_gain_m_s2 == pytest.approx(ay_gain, rel=1e-9)
    assert sc.sideslip_gain == pytest.approx(dc[out.index("sideslip_rad"), 0], rel=1e-9, abs=1e-12)


def affine_equilibrium(p_num, u, delta, free):
    """Equilibrium of the (affine, linear-tyre) nonlinear model in the states ``free`` at steer ``delta``.

    The derivative rows of ``free`` are affine in those states, so columns built with unit steps
    are exact up to round-off and one linear solve gives the equilibrium.
    """
    x0 = model.initial_state(u)
    inp = np.zeros(model.N_INPUTS)
    inp[model.ROAD_WHEEL_ANGLE] = delta
    f0 = model.derivatives(0.0, x0, inp, p_num)[free]
    jac = np.empty((len(free), len(free)))
    for j, s in enumerate(free):
        x1 = x0.copy()
        x1[s] += 1.0
        jac[:, j] = model.derivatives(0.0, x1, inp, p_num)[free] - f0
    x = x0.copy()
    x[free] = np.linalg.solve(jac, -f0)
    return x, inp


@pytest.mark.parametrize("params", CASES[:4], ids=lambda p: p.name)
@pytest.mark.parametrize("relax,roll", [(False, False), (True, True)])
def test_nonlinear_model_equilibrium_matches_closed_form(params, relax, roll):
    u, delta = 11.1, 0.01
    params = vehicle.with_options(params, **{"tyre.relaxation_enabled": relax, "roll.enabled": roll})
    n = len(params.axles)
    free = [model.LATERAL_VELOCITY, model.YAW_RATE]
    free += [model.ROLL_ANGLE, model.ROLL_RATE] if roll else []
    free += list(range(model.TRANSIENT_SLIP_0, model.TRANSIENT_SLIP_0 + n)) if relax else []
    x, inp = affine_equilibrium(params.numeric(), u, delta, free)
    r_gain, ay_gain, _, _ = closed_form(params, u)
    y = model.outputs(0.0, x, inp, params.numeric())
    assert x[model.YAW_RATE] == pytest.approx(r_gain * delta, rel=1e-9)  # same reasoning as above
    assert y[model.OUT_LATERAL_ACCEL] == pytest.approx(ay_gain * delta, rel=1e-9)


def test_two_axle_equals_classic_bicycle():
    p = vehicle.load_preset("4x4_generic")
    a, b = p.axles[0].x_m, -p.axles[1].x_m
    cf, cr = p.axles[0].cornering_stiffness_n_per_rad, p.axles[1].cornering_stiffness_n_per_rad
    m, iz, length = p.mass_kg, p.yaw_inertia_kgm2, a + b
    for u in SPEEDS:
        a_ref = np.array([[-(cf + cr) / (m * u), -u - (a * cf - b * cr) / (m * u)],
                          [-(a * cf - b * cr) / (iz * u), -(a * a * cf + b * b * cr) / (iz * u)]])
        b_ref = np.array([cf / m, a * cf / iz])
        sys = vehicle.linearize(p, u)
        # entries are the same sums in another order: 1e-12 relative (round-off)
        np.testing.assert_allclose(sys.A, a_ref, rtol=1e-12)
        np.testing.assert_allclose(sys.B[:, 0], b_ref, rtol=1e-12)
        k_classic = m / length * (b / cf - a / cr)  # Gillespie / Wong form
        sc = vehicle.steady_cornering(p, u)
        assert sc.understeer_gradient_rad_per_m_s2 == pytest.approx(k_classic, rel=1e-12)
        assert sc.effective_wheelbase_m == pytest.approx(length, rel=1e-12)
        assert sc.yaw_rate_gain_per_s == pytest.approx(u / (length + k_classic * u * u), rel=1e-12)
        beta_classic = (b - m * a * u * u / (length * cr)) / (length + k_classic * u * u)
        assert sc.sideslip_gain == pytest.approx(beta_classic, rel=1e-9)


def assemble_with_control(p, u, relax, roll):
    """The same model built from python-control blocks: one block per axle tyre, a rigid body."""
    n = len(p.axles)
    num = p.numeric()
    blocks = []
    for i, axle in enumerate(p.axles):
        row = np.array([[1.0 / u, axle.x_m / u, -axle.steer_ratio]])  # geometric slip from (v, r, delta)
        if relax:
            rate = u / p.tyre.relaxation_length_m
            tyre = control.ss([[-rate]], rate * row, [[-axle.cornering_stiffness_n_per_rad]], np.zeros((1, 3)),
                              inputs=["v", "r", "delta"], outputs=[f"F{i}"], name=f"tyre{i}")
        else:
            tyre = control.ss([], [], [], -axle.cornering_stiffness_n_per_rad * row,
                              inputs=["v", "r", "delta"], outputs=[f"F{i}"], name=f"tyre{i}")
        blocks.append(tyre)
    xs = [a.x_m for a in p.axles]
    sum_f = control.ss([], [], [], np.array([[1.0] * n + [1.0, 0.0], xs + [0.0, 1.0]]),
                       inputs=[f"F{i}" for i in range(n)] + ["fy", "mz"], outputs=["Fsum", "Msum"], name="sums")
    m, iz = p.mass_kg, p.yaw_inertia_kgm2
    if roll:
        ms, h, iphi = num.sprung_mass_kg, num.sprung_cg_above_roll_axis_m, num.roll_inertia_about_axis_kgm2
        ksum, csum = num.axle_roll_stiffness_nm_per_rad.sum(), num.axle_roll_damping_nms_per_rad.sum()
        # coordinates q = (v, r, phi), velocities (v, r, p); M q'' form of the Lagrange equations
        mass = np.array([[m, 0, -ms * h], [0, iz, 0], [-ms * h, 0, iphi]])
        damp = np.array([[0, m * u, 0], [0, 0, 0], [0, -ms * h * u, csum]])
        stiff_phi = np.array([0, 0, ksum - ms * GRAVITY_M_S2 * h])
        minv = np.linalg.inv(mass)
        a_body = np.zeros((4, 4))
        a_body[:3, :3] = -minv @ damp
        a_body[:3, 3] = -minv @ stiff_phi
        a_body[3, 2] = 1.0  # phi' = p
        b_body = np.zeros((4, 2))
        b_body[:3] = minv[:, :2]
        body = control.ss(a_body, b_body, np.eye(4)[:2], np.zeros((2, 2)),
                          inputs=["Fsum", "Msum"], outputs=["v", "r"], name="body")
    else:
        body = control.ss([[0, -u], [0, 0]], [[1 / m, 0], [0, 1 / iz]], np.eye(2), np.zeros((2, 2)),
                          inputs=["Fsum", "Msum"], outputs=["v", "r"], name="body")
    return control.interconnect(blocks + [sum_f, body], inplist=["delta", "fy", "mz"], outlist=["v", "r"])


@pytest.mark.parametrize("params", CASES, ids=lambda p: p.name)
@pytest.mark.parametrize("relax,roll", [(False, False), (True, False), (False, True), (True, True)])
def test_eigenvalues_match_independent_assembly(params, relax, roll):
    u = 13.0
    mine = np.linalg.eigvals(vehicle.linearize(params, u, tyre_relaxation=relax, roll=roll).A)
    ref = np.linalg.eigvals(assemble_with_control(params, u, relax, roll).A)
    key = lambda z: (round(z.real, 6), round(z.imag, 6))  # noqa: E731
    mine, ref = sorted(mine, key=key), sorted(ref, key=key)
    # eigenvalues of matrices equal up to round-off: 1e-9 relative to the spectral radius
    np.testing.assert_allclose(mine, ref, rtol=0, atol=1e-9 * max(abs(np.array(ref))))


@pytest.mark.parametrize("name", vehicle.list_presets())
def test_linearize_equals_jacobian_of_nonlinear_model(name):
    params = vehicle.load_preset(name)
    u = 12.0
    sys = vehicle.linearize(params, u, tyre_relaxation=True, roll=True)
    n = len(params.axles)
    idx = [model.LATERAL_VELOCITY, model.YAW_RATE, model.ROLL_ANGLE, model.ROLL_RATE] + list(
        range(model.TRANSIENT_SLIP_0, model.TRANSIENT_SLIP_0 + n))
    x0 = model.initial_state(u)
    inp = np.zeros(model.N_INPUTS)

    def jac(p_num, h):
        cols = []
        for s in idx:
            xp, xm = x0.copy(), x0.copy()
            xp[s] += h
            xm[s] -= h
            cols.append((model.derivatives(0, xp, inp, p_num) - model.derivatives(0, xm, inp, p_num))[idx] / (2 * h))
        return np.array(cols).T

    linear = vehicle.with_options(params, **{"tyre.model": "linear"})
    scale = np.max(np.abs(sys.A))
    # linear tyre: the model is affine in these states, central differences exact to round-off
    np.testing.assert_allclose(jac(linear.numeric(), 1e-4), sys.A, rtol=0, atol=1e-9 * scale)
    # Magic Formula preset: the stiffnesses agree to the 1 % consistency rule (and the roll-centre
    # load transfer is second order at straight running), so the Jacobian agrees to 1 % of scale.
    np.testing.assert_allclose(jac(params.numeric(), 1e-6), sys.A, rtol=0, atol=1e-2 * scale)


def test_linearize_names_and_options():
    p = vehicle.load_preset("8x8_boxer_like")
    sys = vehicle.linearize(p, 11.0)
    assert sys.state_labels == ["lateral_velocity_m_s", "yaw_rate_rad_s"]
    assert sys.input_labels == ["road_wheel_angle_rad", "disturbance_fy_n", "disturbance_mz_nm"]
    assert {"yaw_rate_rad_s", "lateral_accel_m_s2", "aligning_moment_nm"} <= set(sys.output_labels)
    full = vehicle.linearize(p, 11.0, tyre_relaxation=True, roll=True, path=True)
    assert full.state_labels[4:8] == [f"axle{i}_transient_slip_rad" for i in range(1, 5)]
    assert full.state_labels[-2:] == ["heading_rad", "lateral_offset_m"]
    assert "disturbance_mx_nm" in full.input_labels
    with pytest.raises(ValueError, match="speed_mps"):
        vehicle.linearize(p, 0.0)


def test_aligning_moment_output_matches_nonlinear_model():
    # Output row of linearize vs the nonlinear model at a small steady steer (linear tyres): the
    # reflected moment is sum k_i C_M,i alpha_i in both; affine model -> round-off only.
    p = vehicle.with_options(vehicle.load_preset("8x8_boxer_like"), **{"tyre.model": "linear",
                             "tyre.relaxation_enabled": False, "roll.enabled": False})
    u = 10.0
    x, inp = affine_equilibrium(p.numeric(), u, 0.02, [model.LATERAL_VELOCITY, model.YAW_RATE])
    y = model.outputs(0.0, x, inp, p.numeric())
    sys = vehicle.linearize(p, u)
    out = sys.output_labels
    expected = sys.C[out.index("aligning_moment_nm")] @ x[[0, 1]] + sys.D[out.index("aligning_moment_nm"), 0] * 0.02
    assert y[model.OUT_ALIGNING_MOMENT] == pytest.approx(expected, rel=1e-9)
    assert y[model.OUT_ALIGNING_MOMENT] < 0.0  # steering left (+delta): tyres push the wheels back
    assert y[model.OUT_ALIGNING_MOMENT_PER_WHEEL] == pytest.approx(0.5 * y[model.OUT_ALIGNING_MOMENT], rel=1e-15)
