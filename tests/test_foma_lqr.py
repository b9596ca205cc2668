"""The LQR compensators (:mod:`foma_control.output_feedback`: under the feedforward plan, and feedback-only with
the correction's step weighed) and the plan on the loaded design model against independent mathematics:
scipy's Riccati solution, python-control's closed loops."""

from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
import pytest
from scipy.linalg import solve_discrete_are
from scipy.optimize import linear_sum_assignment

from foma_control import design as D
from foma_control.output_feedback import observer_lqr_design
from foma_control.runtime import ControllerNumeric, controller_step, no_preview
from scenarios.runtime import compose as C
from scenarios.runtime.resolve import load_resolved

FLAGSHIP = "broadside_105mm_8x8"


@pytest.fixture(scope="module")
def flagship():
    res = load_resolved(FLAGSHIP)
    return res, {}


def _variant(res, name):
    return next(v for v in res.variants if v.name == name)


def _design(res, cache, name):
    v = replace(_variant(res, name), lqr_observer=True)
    model, info = C.design_model(res, v, cache)
    lq = observer_lqr_design(model, res.foma.period_s, res.foma.lqr, res.foma.preview,
                             wheel_measured=v.actuator == "sil", measurement_std=C.measurement_std(res))
    return model, info, lq


def _matched_distance(p: np.ndarray, q: np.ndarray) -> float:
    """Largest distance between the poles ``p`` and ``q`` paired one to one (least total distance)."""
    cost = np.abs(p[:, None] - q[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


@pytest.mark.parametrize("variant", ["foma_ff", "ideal_actuator"])
def test_compensator_closed_loop_has_the_law_and_observer_poles(flagship, variant):
    """On the SIL actuator the design model is the loaded one (identified, with relaxation and roll); on the
    ideal one (where the resolved variants keep the static LQR) the vehicle alone. The gain is scipy's
    Riccati solution's; the closed loop of the sampled design model and the compensator (python-control
    ``feedback``) has the poles of A - B K and A - A L C (separation principle). Tolerances: the gain 1e-8
    relative (the same scipy solver without slycot, but on a model sampled and weighed independently here;
    the Riccati solution's condition, set by the heading and lateral weights, is about 1e6); the poles 1e-6
    (eigenvalues of the 2n-state closed loop; the heading and lateral integrators make near-double poles
    at 1, whose sensitivity is the square root of round-off, 1e-8)."""
    res, cache = flagship
    model, info, lq = _design(res, cache, variant)
    sil = variant == "foma_ff"
    assert info["method"] == ("identified_loaded" if sil else "ideal")
    assert {"roll_angle_rad", "actuator_angle_rad"} <= set(model.state_labels) or not sil
    sampled = control.c2d(model[:, 0], res.foma.period_s, method="zoh")
    a, b = np.asarray(sampled.A), np.asarray(sampled.B)
    c = np.asarray(model.C).copy()
    if not sil:
        c[D.E_WHEEL] = 0.0
    q = c.T @ np.diag(D.error_weights(res.foma.lqr)) @ c
    r = 1.0 / res.foma.lqr.max_correction_rad ** 2
    p = solve_discrete_are(a, b, q, np.array([[r]]))
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a).ravel()
    np.testing.assert_allclose(lq.gain, k, rtol=1e-8, atol=1e-8 * np.abs(k).max())
    plant = control.ss(a, b, c, np.zeros((D.N_ERRORS, 1)), res.foma.period_s)
    closed = control.feedback(plant, lq.controller, sign=1)
    expected = np.concatenate([np.linalg.eigvals(a - np.outer(b, lq.gain)),
                               np.linalg.eigvals(a - a @ lq.observer_gain @ c)])
    got = np.asarray(closed.poles())
    assert got.size == expected.size == 2 * a.shape[0]
    assert _matched_distance(got, expected) <= 1e-6
    assert np.abs(got).max() < 1.0
    # the design samples every input at once, here the correction alone: the same column to round-off
    np.testing.assert_allclose(lq.applied_b, b.ravel(), rtol=1e-12, atol=0)


def test_feedback_only_compensator_weighs_the_step_on_the_loaded_model(flagship):
    """foma_lqr: the compensator on the loaded design model (relaxation, roll, the identified actuator) whose
    state carries the last correction and whose cost weighs the step. The gain is scipy's Riccati solution
    of the augmented model ``[z; u_prev]`` (built here, not by :func:`foma_control.preview.augmented`); the
    closed loop of the sampled design model and the compensator (python-control ``feedback``) has the
    poles of Phi - Gam K and A - A L C; ``applied_b`` is ``[B; 1]``. Tolerances as in the compensator
    under the plan (above): 1e-8 relative on the gain, 1e-6 on the poles."""
    res, cache = flagship
    v = _variant(res, "foma_lqr")
    assert v.lqr_observer and v.lqr_step_weight and not v.feedforward
    closed_loop = C.build_closed_loop(res, v, cache)
    model, info = C.design_model(res, v, cache)
    assert info["method"] == "identified_loaded" and closed_loop.design["actuator_model"] == info
    assert {"roll_angle_rad", "actuator_angle_rad"} <= set(model.state_labels)
    weights = res.foma.lqr_feedback_only
    assert closed_loop.design["lqr"]["weights"] == "lqr_feedback_only"
    lq = observer_lqr_design(model, res.foma.period_s, weights, res.foma.preview, wheel_measured=True,
                             measurement_std=C.measurement_std(res), max_step_rad=weights.max_correction_step_rad)
    sampled = control.c2d(model[:, 0], res.foma.period_s, method="zoh")
    a, b = np.asarray(sampled.A), np.asarray(sampled.B)
    c = np.asarray(model.C)
    n = a.shape[0]
    phi = np.block([[a, b], [np.zeros((1, n)), np.ones((1, 1))]])
    gam = np.vstack([b, [[1.0]]])
    q = np.zeros((n + 1, n + 1))
    q[:n, :n] = c.T @ np.diag(D.error_weights(weights)) @ c
    q[n, n] = 1.0 / weights.max_correction_rad ** 2
    r = 1.0 / weights.max_correction_step_rad ** 2
    p = solve_discrete_are(phi, gam, q, np.array([[r]]))
    k = np.linalg.solve(r + gam.T @ p @ gam, gam.T @ p @ phi).ravel()
    np.testing.assert_allclose(lq.gain, k, rtol=1e-8, atol=1e-8 * np.abs(k).max())
    plant = control.ss(a, b, c, np.zeros((D.N_ERRORS, 1)), res.foma.period_s)
    closed = control.feedback(plant, lq.controller, sign=1)
    expected = np.concatenate([np.linalg.eigvals(phi - gam @ k.reshape(1, -1)),
                               np.linalg.eigvals(a - a @ lq.observer_gain @ c)])
    got = np.asarray(closed.poles())
    assert got.size == expected.size == 2 * n + 1
    assert _matched_distance(got, expected) <= 1e-6
    assert np.abs(got).max() < 1.0
    np.testing.assert_allclose(lq.applied_b, np.append(b.ravel(), 1.0), rtol=1e-12, atol=0)
    cn = closed_loop.loop.controller
    np.testing.assert_array_equal(cn.a, np.asarray(lq.controller.A))
    np.testing.assert_array_equal(cn.applied_b, lq.applied_b)


def test_the_step_compensator_holds_the_applied_correction(flagship):
    """foma_lqr's compiled compensator under the rate limit: its last state becomes the applied correction and
    its prediction ``A z_hat + B u_applied``; its law is ``u_prev - K [z_hat; u_prev]``. Exact up to the order
    of summation (1e-12 relative: the gains and the observer's are of order 1, a few ulp of their sums)."""
    res, cache = flagship
    v = _variant(res, "foma_lqr")
    model, _ = C.design_model(res, v, cache)
    weights = res.foma.lqr_feedback_only
    lq = observer_lqr_design(model, res.foma.period_s, weights, res.foma.preview, wheel_measured=True,
                             measurement_std=C.measurement_std(res), max_step_rad=weights.max_correction_step_rad)
    cn = C.build_closed_loop(res, v, cache).loop.controller
    sampled = control.c2d(model[:, 0], res.foma.period_s, method="zoh")
    a, b, c = np.asarray(sampled.A), np.asarray(sampled.B).ravel(), np.asarray(model.C)
    n = a.shape[0]
    rng = np.random.default_rng(5)
    x, e = rng.standard_normal(n) * 1e-3, rng.standard_normal(D.N_ERRORS) * 1e-3
    u_prev = 0.01
    xc = np.append(x, u_prev)
    z_hat = x + lq.observer_gain @ (e - c @ x)
    law = u_prev - lq.gain @ np.append(z_hat, u_prev)
    out, raw = controller_step(xc, e, 0, u_prev, cn, np.zeros(n + 1))
    assert raw == pytest.approx(law, rel=1e-12, abs=1e-15)
    step = res.foma.limits.rate_rad_s * res.foma.period_s
    assert abs(out - u_prev) == pytest.approx(step, rel=1e-12) and abs(raw - u_prev) > step  # the limiter acted
    assert xc[n] == pytest.approx(out, rel=1e-12)
    np.testing.assert_allclose(xc[:n], a @ z_hat + b * out, rtol=0, atol=1e-12 * np.abs(a @ z_hat).max())


def test_an_observer_follows_the_applied_correction_under_the_limiter():
    """The runtime's update of a compensator with ``applied_b`` is the observer's prediction with the applied
    (limited) correction, ``x <- A z_hat + B u_applied``; a PID-like controller (``applied_b`` zero) is frozen.
    Exact up to the order of summation (1e-14 for states of order 1)."""
    rng = np.random.default_rng(4)
    n = 3
    a_obs, b_obs = rng.standard_normal((n, n)) * 0.3, rng.standard_normal(n)
    l_gain, c_err, k = rng.standard_normal((n, D.N_ERRORS)) * 0.1, rng.standard_normal((D.N_ERRORS, n)), \
        rng.standard_normal(n)
    est = np.eye(n) - l_gain @ c_err
    a_k = a_obs - np.outer(b_obs, k)
    x, e = rng.standard_normal(n), rng.standard_normal(D.N_ERRORS)
    ff = np.full(3, 0.02)

    def controller(applied_b):
        return ControllerNumeric(a=a_k @ est, b=a_k @ l_gain, c=-k @ est, d=-k @ l_gain, applied_b=applied_b,
                                 feedforward_rad=ff, withdrawal_rad=np.zeros(3), arm_tick=-1, fired_tick=-1,
                                 confirm_ticks=0, angle_limit_rad=0.01, rate_limit_rad_s=1.0, period_s=0.005,
                                 wheel_error_used=1.0, preview=no_preview(3))

    xc, scratch = x.copy(), np.zeros(n)
    out, raw = controller_step(xc, e, 0, 0.0, controller(b_obs), scratch)
    z_hat = est @ x + l_gain @ e
    assert raw == pytest.approx(-k @ z_hat + ff[0], rel=1e-13)
    assert abs(out) == 0.005 < abs(raw)  # the rate limit acted: 1 rad/s over 5 ms
    np.testing.assert_allclose(xc, a_obs @ z_hat + b_obs * out, rtol=0, atol=1e-14)
    frozen = x.copy()
    controller_step(frozen, e, 0, 0.0, controller(np.zeros(n)), scratch)
    np.testing.assert_array_equal(frozen, x)


def test_the_plan_predicts_the_python_control_closed_loop(flagship):
    """foma_ff's plan is made on the loaded design model (aligning-moment coupling closed on the vehicle) through
    the closed loop with the compensator, whose prediction sees the feedforward. python-control's
    interconnection of the sampled design model and the compensator, driven by the recoil's open-loop
    errors (``control.forced_response`` of the continuous model, inputs linear between base ticks) and the
    plan, gives the plan's predicted peaks. Tolerance 1e-6 relative: the disturbance response through two
    discretisations (the plan's compiled one is equal to ``forced_response`` to 1e-12) and the summation
    order of two closed-loop recurrences over 1600 ticks with poles within 0.3 % of the unit circle."""
    res, cache = flagship
    v = _variant(res, "foma_ff")
    closed_loop = C.build_closed_loop(res, v, cache)
    model, info = C.design_model(res, v, cache)
    assert info["method"] == "identified_loaded" and closed_loop.design["actuator_model"] == info
    cn = closed_loop.loop.controller
    period, h, ticks = res.foma.period_s, res.base_step_s, res.foma_ticks
    times = np.arange(res.n_ticks + 1) * h
    loads = C.recoil_inputs(res, C._driver(res)[1], model, times)
    open_loop = control.forced_response(model[:, 1:], timepts=times, inputs=loads.T)
    w = np.asarray(open_loop.outputs)[:, ::ticks]
    sampled = control.c2d(model[:, 0], period, method="zoh")
    plant = control.ss(sampled.A, np.hstack([np.asarray(sampled.B), np.zeros((model.nstates, D.N_ERRORS))]),
                       sampled.C, np.hstack([np.zeros((D.N_ERRORS, 1)), np.eye(D.N_ERRORS)]), period,
                       inputs=["applied"] + [f"w{i}" for i in range(D.N_ERRORS)], outputs=list(D.ERROR_NAMES))
    n_c = cn.a.shape[0]
    comp = control.ss(cn.a, np.hstack([cn.b, cn.applied_b.reshape(-1, 1)]), cn.c.reshape(1, -1),
                      np.hstack([cn.d, [1.0]]).reshape(1, -1), period, inputs=list(D.ERROR_NAMES) + ["ff"],
                      outputs=["applied"], states=n_c)
    loop = control.interconnect([plant, comp], inplist=[f"w{i}" for i in range(D.N_ERRORS)] + ["ff"],
                                outlist=list(D.ERROR_NAMES))
    n_f = w.shape[1]
    ff = cn.feedforward_rad[:n_f]
    errors = np.asarray(control.forced_response(loop, timepts=np.arange(n_f) * period,
                                                inputs=np.vstack([w, ff])).outputs)
    plan = closed_loop.design["feedforward_plan"]
    first = plan["first_tick"]
    last = min(n_f, plan["last_tick"] + int(round(res.foma.feedforward.horizon_s / period)))
    window = errors[:, first:last]
    predicted = plan["predicted_peaks_with_feedforward"]
    for name, row in (("yaw_rate_rad_s", D.E_YAW_RATE), ("heading_rad", D.E_HEADING), ("lateral_m", D.E_LATERAL)):
        assert np.abs(window[row]).max() == pytest.approx(predicted[name], rel=1e-6), name
