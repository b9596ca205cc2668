"""The feedforward plan's normal-equation solver against the original dense ``lstsq`` (SVD).

Tolerance: profile and predicted peaks agree to 1e-10 of the profile's peak (measured about 1e-14;
the stacked matrix's condition number is 12-19, squared 150-350 in the normal equations).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import toeplitz

import foma_control.feedforward as F
from scenarios.runtime.compose import build_closed_loop
from scenarios.runtime.resolve import load_resolved

REL_TOL = 1e-10


def test_toeplitz_helpers_match_the_dense_products():
    rng = np.random.default_rng(1)
    g = rng.standard_normal(57)
    t = toeplitz(g, np.zeros(40))
    np.testing.assert_allclose(F.toeplitz_gram(g, 40), t.T @ t, rtol=0, atol=1e-12)
    v = rng.standard_normal(57)
    np.testing.assert_allclose(F.toeplitz_transpose_apply(g, v, 40), t.T @ v, rtol=0, atol=1e-12)


def _lstsq(g, e0, scales, nv, params, n_prefix):
    mat, vec = F._stacked_system(g, e0, scales, nv, params, n_prefix)
    return np.linalg.lstsq(mat, vec, rcond=None)[0]


@pytest.mark.parametrize("variant", ["foma_ff", "ideal_actuator"])
def test_plan_matches_the_dense_least_squares(monkeypatch, variant):
    res = load_resolved("broadside_105mm_8x8")
    v = next(x for x in res.variants if x.name == variant)
    new = build_closed_loop(res, v, {})
    monkeypatch.setattr(F, "_solve_normal_equations", _lstsq)
    old = build_closed_loop(res, v, {})
    f_new, f_old = new.loop.controller.feedforward_rad, old.loop.controller.feedforward_rad
    scale = np.abs(f_old).max()
    assert scale > 1e-3
    assert np.abs(f_new - f_old).max() <= REL_TOL * scale
    p_new, p_old = new.design["feedforward_plan"], old.design["feedforward_plan"]
    assert p_new["first_tick"] == p_old["first_tick"] and p_new["last_tick"] == p_old["last_tick"]
    for key in ("predicted_peaks_feedback_only", "predicted_peaks_with_feedforward"):
        for name, value in p_old[key].items():
            assert p_new[key][name] == pytest.approx(value, rel=REL_TOL, abs=1e-15)


def test_disturbance_response_matches_python_control_forced_response():
    """Same discretisation as ``control.forced_response`` (first-order hold): equal to round-off.

    Tolerance 1e-12 of the response's peak: both evaluate one matrix exponential and the same
    recurrence, so only the summation order differs.
    """
    from foma_control.design import nominal_model

    res = load_resolved("broadside_105mm_8x8")
    model = nominal_model(res.vehicle, res.speed_m_s, 0.05, relaxation=True, roll=True)
    rng = np.random.default_rng(3)
    n, h = 600, res.base_step_s
    loads = np.zeros((n, model.ninputs - 1))
    loads[100:160] = rng.standard_normal((60, model.ninputs - 1)) * [4e4, 5e4, 2e4][: model.ninputs - 1]
    ours = F.disturbance_response(model, h, loads)
    ref = control_forced(model, np.arange(n) * h, loads)
    peak = np.abs(ref).max(axis=0)
    assert peak.max() > 0.0
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-12 * peak.max())


def control_forced(model, times, loads):
    import control

    resp = control.forced_response(model[:, 1:], timepts=times, inputs=loads.T, return_states=True)
    return np.asarray(resp.states).T


def test_gram_factor_is_reused_only_for_the_same_system():
    res = load_resolved("broadside_105mm_8x8")
    params = res.foma.feedforward
    rng = np.random.default_rng(5)
    g = rng.standard_normal((90, 5))
    scales = {1: 0.01, 2: 0.02}
    F._FACTORS.clear()
    a = F._gram_factor(g, scales, 40, params, 0)
    assert F._gram_factor(g.copy(), dict(scales), 40, params, 0) is a  # same content: reused
    other = g.copy()
    other[3, 1] += 1e-9
    b = F._gram_factor(other, scales, 40, params, 0)
    assert b is not a and len(F._FACTORS) == 2  # any change of the impulse response: a new factor
    assert F._gram_factor(g, {1: 0.01, 2: 0.03}, 40, params, 0) is not a  # other weights
    errors = sum(toeplitz(g[:, i], np.zeros(40)).T @ toeplitz(g[:, i], np.zeros(40)) / s ** 2
                 for i, s in scales.items())
    d = np.eye(40) - np.eye(40, k=-1)
    t = errors + np.eye(40) / params.correction_scale_rad ** 2 + d.T @ d / params.correction_step_scale_rad ** 2
    lower = np.tril(a[0])
    np.testing.assert_allclose(lower @ lower.T, t, rtol=1e-12, atol=0)
    # the misfire term: the errors of the first 10 values alone, weighted (dense products as the reference)
    m = F._gram_factor(g, scales, 40, params, 10)
    first10 = sum(toeplitz(g[:, i], np.zeros(10)).T @ toeplitz(g[:, i], np.zeros(10)) / s ** 2
                  for i, s in scales.items())
    t[:10, :10] += params.misfire_weight * first10
    lower = np.tril(m[0])
    np.testing.assert_allclose(lower @ lower.T, t, rtol=1e-12, atol=0)
