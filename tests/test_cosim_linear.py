"""Ideal-actuator linear case against python-control's simulation of the same linear system.

Vehicle with linear tyres (relaxation and roll on: both linear), ideal actuator, open-loop steer step
by the "driver" and a 105 mm shot, FOMA LQR in the loop: the feedback-only static gain, the
compensator with an observer under the feedforward plan (:mod:`foma_control.output_feedback`, its
prediction fed the plan), and the feedback-only compensator whose state holds the last correction and whose
cost weighs its step (``lqr_feedback_only``). The oracle is built from :func:`vehicle.linearize` only: the plant sampled
at the FOMA period with a zero-order hold for the steering input (exact: the ideal actuator holds the
command between FOMA ticks, the driver's ticks are FOMA ticks) and a first-order hold for the recoil
loads (exact: the catalogue trapezoid is linear between its corners at 0, 5, 40, 45 ms after the
shot, all on FOMA ticks), the controller closed around the error outputs by ``control.interconnect``
(the plan, as the loop played it, an input), and ``control.forced_response``.

By linearity the errors against the intended motion (the nominal model's response to the driver's
steering) are the closed loop's response to the recoil alone, and the total motion is the intended
one plus the errors.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import control
import numpy as np
import pytest

import vehicle
from foma_control.design import E_WHEEL, ERROR_NAMES, lqr_design, nominal_model
from foma_control.output_feedback import observer_lqr_design
from scenarios.runtime.columns import COL
from scenarios.runtime.compose import build_closed_loop, measurement_std, simulate
from scenarios.runtime.resolve import resolve
from scenarios.runtime.schema import parse_scenario

GEOMETRY = {"ring_centre_x_m": 0.5, "ring_centre_y_m": 0.0, "ring_centre_z_m": 0.9,
            "trunnion_forward_m": 0.0, "trunnion_height_m": 0.0}
STEER_DEG = 0.1
SHOT_S = 1.0


@pytest.fixture(scope="module", params=[(False, False), (True, False), (False, True)],
                ids=["static_lqr", "compensator_with_plan", "step_compensator"])
def case(request):
    plan, step = request.param
    data = {
        "schema_version": 1, "name": "linear_oracle",
        "vehicle": {"preset": "8x8_boxer_like", "overrides": {"tyre.model": "linear"}}, "speed_km_h": 40.0,
        "manoeuvre": {"kind": "steer_step", "time_s": 0.5, "wheel_angle_deg": STEER_DEG},
        "turret": {"mode": "fixed", "geometry": GEOMETRY, "azimuth_deg": 90.0},
        "firing": {"gun": "105mm_class", "recoil_model": "pulse", "events": [{"time_s": SHOT_S}]},
        "actuator": {"kind": "ideal"},
        # wide limits: the oracle is linear, so the limiter must never act
        "controllers": {"overrides": {"limits.angle_rad": 0.5, "limits.rate_rad_s": 10.0}},
        "variants": [{"name": "lqr_ideal", "feedback": "lqr", "feedforward": plan, "actuator": "ideal"}],
        "duration_s": 3.0, "seed": 0,
    }
    res = resolve(parse_scenario(data, "oracle"), Path("oracle.yaml"))
    # the compensators are the resolved designs on the SIL actuator; here set on the ideal one
    variant = replace(res.variants[0], lqr_observer=plan or step, lqr_step_weight=step)
    closed = build_closed_loop(res, variant)
    return res, simulate(closed), closed.loop.controller.feedforward_rad, step


def _controller(res, plan: bool, step: bool) -> control.StateSpace:
    """The variant's controller from the errors and the plan to the correction (python-control)."""
    veh, u, period = res.vehicle, res.speed_m_s, res.foma.period_s
    if plan or step:
        weights = res.foma.lqr_feedback_only if step else res.foma.lqr
        lq = observer_lqr_design(nominal_model(veh, u, 0.0, relaxation=True, roll=True), period, weights,
                                 res.foma.preview, wheel_measured=False, measurement_std=measurement_std(res),
                                 max_step_rad=weights.max_correction_step_rad if step else None)
        ctrl, applied_b = lq.controller, lq.applied_b
    else:
        ctrl, applied_b = lqr_design(veh, u, 0.0, res.foma.lqr, period).controller, np.zeros(0)
    n = ctrl.nstates
    b = np.hstack([np.asarray(ctrl.B).reshape(n, len(ERROR_NAMES)), applied_b.reshape(n, 1)])
    d = np.hstack([np.asarray(ctrl.D).reshape(1, -1), [[1.0]]])
    return control.ss(np.asarray(ctrl.A).reshape(n, n), b, np.asarray(ctrl.C).reshape(1, n), d, period,
                      inputs=list(ERROR_NAMES) + ["plan_rad"], outputs=["correction_rad"])


def _oracle(res, plan_rad, step):
    veh, u, period = res.vehicle, res.speed_m_s, res.foma.period_s
    lin = vehicle.linearize(veh, u, tyre_relaxation=True, roll=True, path=True)
    outs = ["lateral_velocity_m_s", "yaw_rate_rad_s", "heading_rad", "lateral_offset_m"]
    rows = [list(lin.output_labels).index(o) for o in outs]
    lin = control.ss(lin.A, lin.B, np.asarray(lin.C)[rows], np.asarray(lin.D)[rows])
    steer = control.c2d(lin[:, 0], period, method="zoh")
    dist = control.c2d(lin[:, 1:], period, method="foh")
    controller = _controller(res, bool(np.any(plan_rad)), step)
    n1, n2 = steer.nstates, dist.nstates
    a = np.block([[steer.A, np.zeros((n1, n2))], [np.zeros((n2, n1)), dist.A]])
    c = np.hstack([steer.C, dist.C])
    b = np.block([[steer.B, np.zeros((n1, 3))], [np.zeros((n2, 1)), dist.B]])
    d = np.hstack([np.zeros((4, 1)), np.asarray(dist.D)])
    # errors: the four vehicle outputs against the intended motion, and the wheel error, which the
    # controller does not read on the ideal actuator (left zero here)
    assert not np.asarray(controller.B)[:, E_WHEEL].any() and not np.asarray(controller.D)[:, E_WHEEL].any()
    plant = control.ss(a, b, np.vstack([c, np.zeros((1, n1 + n2))]), np.vstack([d, np.zeros((1, 4))]), period,
                       inputs=["correction_rad", "fy", "mz", "mx"], outputs=list(ERROR_NAMES))
    closed = control.interconnect([plant, controller], inplist=["fy", "mz", "mx", "plan_rad"],
                                  outlist=list(ERROR_NAMES[:4]) + ["correction_rad"])
    t = np.arange(int(round(res.duration_s / period)) + 1) * period
    from firing import firing_loads
    from firing.loadpath import FY, MX, MZ

    loads = np.array([firing_loads(tk, 0.0, res.recoil, res.turret) for tk in t])
    d = np.vstack([loads[:, FY], loads[:, MZ], loads[:, MX], plan_rad[: t.size]])
    err = control.forced_response(closed, timepts=t, inputs=d)
    driver = np.where(t >= 0.5 - 1e-12, np.radians(STEER_DEG), 0.0)
    intended = control.forced_response(steer, timepts=t, inputs=driver)
    return t, np.asarray(err.outputs), np.asarray(intended.outputs)


def test_loop_matches_python_control(case):
    res, tr, plan_rad, step = case
    t, err, intended = _oracle(res, plan_rad, step)
    rows = np.arange(t.size) * res.foma_ticks
    assert np.allclose(tr[rows, COL["time_s"]], t, rtol=0, atol=1e-12)
    loop = {
        "yaw_rate_error": tr[rows, COL["yaw_rate_rad_s"]] - tr[rows, COL["yaw_rate_ref_rad_s"]],
        "heading_error": tr[rows, COL["heading_dev_rad"]],
        "lateral_velocity": tr[rows, COL["lateral_velocity_m_s"]],
        "yaw_rate": tr[rows, COL["yaw_rate_rad_s"]],
        "correction": tr[rows, COL["foma_correction_rad"]],
        "lateral_error": tr[rows, COL["lateral_dev_m"]],
    }
    oracle = {
        "yaw_rate_error": err[1], "heading_error": err[2], "lateral_velocity": err[0] + intended[0],
        "yaw_rate": err[1] + intended[1], "correction": err[4], "lateral_error": err[3],
    }
    # The limiter never acted (a linear oracle needs that).
    assert np.abs(loop["correction"]).max() < 0.5 * res.foma.limits.angle_rad
    np.testing.assert_array_equal(tr[rows, COL["foma_correction_raw_rad"]], loop["correction"])
    # Tolerance: the loop integrates exact planar kinematics (world X/Y with cos/sin of the heading)
    # and measures the lateral error in the intended path's frame; python-control's model is the
    # small-heading linearisation. With |heading| <= 0.02 rad here the two differ by O(psi^2/2) =
    # 2e-4 of the lateral quantities, and through the LQR's lateral gain by the same order in the rest.
    # RK4 at 1 ms (|h lambda| <= 0.015 for the fastest, relaxation, mode) contributes < 1e-9.
    assert np.abs(tr[:, COL["heading_rad"]]).max() < 0.02
    for name in loop:
        scale = np.abs(oracle[name]).max()
        assert scale > 0.0, name
        rel = np.abs(loop[name] - oracle[name]).max() / scale
        print(f"{name}: max relative difference {rel:.2e}")
        assert rel <= 2e-4, name
    # Before the shot the errors vanish without a plan (the plan starts lead_s = 1 s before the shot, at 0):
    # the reference model is the plant's own model without loads, integrated by RK4 over the driver's
    # 10 ms period (its ticks from the Hermite dense output), the plant by RK4 over 5 ms coarse steps;
    # both errors are fourth order in the step (tests/test_reference_dense.py), the reference's 16 times
    # the plant's: measured 2.5e-7 of the yaw rate's scale, bound 1e-6.
    if np.any(plan_rad):
        return
    pre = t < SHOT_S - 1e-9
    assert np.abs(loop["yaw_rate_error"][pre]).max() <= 1e-6 * np.abs(loop["yaw_rate"]).max()
