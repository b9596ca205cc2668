"""FOMA building blocks: PID state-space form, limiter with conditional integration, driver geometry,
design model, reference kinematics. Exact checks unless a tolerance is stated."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vehicle
from foma_control import design as D
from foma_control.driver import MODE_PATH, DriverNumeric, driver_reset, driver_step, project
from foma_control.params import PidGains, load_foma_preset
from foma_control.runtime import ControllerNumeric, controller_step, no_preview


@pytest.mark.parametrize("wheel_gain", [0.0, 1.9])
def test_pid_state_space_is_the_documented_law(wheel_gain):
    g = PidGains(yaw_rate_gain_s=0.3, heading_gain=1.1, heading_integral_gain_per_s=0.2,
                 lateral_gain_rad_per_m=0.05, lateral_integral_gain_rad_per_m_s=0.01, wheel_gain=wheel_gain)
    c = D.pid_controller(g, 0.005)
    e = np.array([0.7, 0.01, 0.002, 0.05, 0.3])  # the lateral-velocity error is not used
    x = np.zeros(2)
    for _ in range(3):
        u = (np.asarray(c.C) @ x + np.asarray(c.D) @ e).item()
        x = np.asarray(c.A) @ x + np.asarray(c.B) @ e
    sums = 3 * 0.005 * np.array([e[D.E_HEADING], e[D.E_LATERAL]])
    expected = -(0.3 * 0.01 + 1.1 * 0.002 + 0.05 * 0.05 + 0.2 * 2 * 0.005 * 0.002 + 0.01 * 2 * 0.005 * 0.05
                 + wheel_gain * 0.3)
    assert u == pytest.approx(expected, rel=1e-13)
    assert x == pytest.approx(sums, rel=1e-13)


def _controller(ff, angle=0.01, rate=1.0):
    return ControllerNumeric(a=np.eye(1), b=np.ones((1, D.N_ERRORS)), c=np.ones(1), d=np.zeros(D.N_ERRORS),
                             applied_b=np.zeros(1),
                             feedforward_rad=np.asarray(ff, dtype=float),
                             withdrawal_rad=np.zeros(len(ff)), arm_tick=-1, fired_tick=-1, confirm_ticks=0,
                             angle_limit_rad=angle,
                             rate_limit_rad_s=rate, period_s=0.005, wheel_error_used=1.0,
                             preview=no_preview(len(ff)))


def test_limiter_rate_then_angle_and_no_windup():
    cn = _controller([0.02, 0.02, 0.02, 0.0])
    xc, scr, e = np.zeros(1), np.zeros(1), np.zeros(D.N_ERRORS)
    out, raw = controller_step(xc, e, 0, 0.0, cn, scr)
    assert (out, raw) == (pytest.approx(0.005), 0.02)  # rate: 1 rad/s * 5 ms
    out, _ = controller_step(xc, e, 1, out, cn, scr)
    out, _ = controller_step(xc, e, 2, out, cn, scr)
    assert out == 0.01  # angle limit
    e[:] = 1.0
    controller_step(xc, e, 2, out, cn, scr)  # limited: the state must not integrate
    assert xc[0] == 0.0
    out, raw = controller_step(xc, np.zeros(D.N_ERRORS), 3, 0.0, cn, scr)
    assert out == raw == 0.0 and xc[0] == 0.0


def _straight_driver(delay_ticks=0):
    x = np.arange(-20.0, 200.0, 0.25)
    return DriverNumeric(MODE_PATH, 2.0, 5.0, 1.0, 4.0, 0.002, 0.6, delay_ticks, 0.0, x, np.zeros_like(x),
                         x - x[0] - 20.0, np.zeros(1), np.zeros(1))


def test_driver_steers_back_to_the_path_by_pure_pursuit():
    dn = _straight_driver()
    state, buf = np.zeros(3), np.zeros(1)
    driver_reset(state, buf, 0.0)
    u = 10.0
    delta = driver_step(0.0, 0.0, 1.0, 0.0, u, dn, state, buf)  # 1 m left of the path, heading along it
    d = 2.0 * u
    kappa = 2.0 * (-1.0) / (d * d + 1.0)  # the preview point 20 m ahead on the path, 1 m to the right
    # the arclength step of the polyline is exact on a straight line; lag coefficient 0 = no lag
    assert delta == pytest.approx((4.0 + 0.002 * u * u) * kappa, rel=1e-12)


def test_driver_reaction_delay_is_whole_ticks():
    dn = _straight_driver(delay_ticks=3)
    state, buf = np.zeros(3), np.zeros(3)
    driver_reset(state, buf, 0.0)
    out = [driver_step(0.0, 0.0, 1.0, 0.0, 10.0, dn, state, buf) for _ in range(5)]
    assert out[:3] == [0.0, 0.0, 0.0] and out[3] != 0.0 and out[3] == out[4]


def test_projection_on_a_polyline():
    px = np.array([0.0, 10.0, 20.0])
    py = np.array([0.0, 0.0, 10.0])
    ps = np.array([0.0, 10.0, 10.0 + math.sqrt(200.0)])
    j, s, lat = project(5.0, 2.0, 0, px, py, ps)
    assert (j, s, lat) == (0, 5.0, 2.0)


def test_design_model_gains_do_not_depend_on_the_actuator_model():
    """Steady-state yaw-rate gain of the design model equals the closed-form steady cornering gain,
    with or without the actuator lag (solve-level round-off only: 1e-9)."""
    veh = vehicle.load_preset("8x8_boxer_like")
    u = 40 / 3.6
    expected = vehicle.steady_cornering(veh, u).yaw_rate_gain_per_s
    for tau in (0.0, 0.25):
        m = D.nominal_model(veh, u, tau, relaxation=True, roll=True)
        keep = [i for i, n in enumerate(m.state_labels) if n not in ("heading_rad", "lateral_offset_m")]
        a = np.asarray(m.A)[np.ix_(keep, keep)]  # heading and lateral offset are pure integrators
        b = np.asarray(m.B)[keep, 0]
        r = list(m.output_labels).index("yaw_rate_rad_s")
        dc = -np.asarray(m.C)[r, keep] @ np.linalg.solve(a, b) + np.asarray(m.D)[r, 0]
        assert dc == pytest.approx(expected, rel=1e-9)


def test_lqr_stabilises_its_design_model():
    veh = vehicle.load_preset("8x8_boxer_like")
    foma, _ = load_foma_preset("default")
    for tau in (0.0, 0.22):
        lq = D.lqr_design(veh, 40 / 3.6, tau, foma.lqr, foma.period_s)
        assert np.abs(lq.closed_loop_poles).max() < 1.0
        assert lq.gain.size == (5 if tau > 0 else 4)
