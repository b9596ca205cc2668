"""The feedforward plan's normal-equation solver against the original dense ``lstsq`` (SVD).

Tolerance: profile and predicted peaks agree to 1e-10 of the profile's peak (measured about 1e-14;
the stacked matrix's condition number is 12-19, squared 150-350 in the normal equations).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import toeplitz

import foma_control.feedforward as F
from scenarios.compose import build_closed_loop
from scenarios.run import load_resolved

REL_TOL = 1e-10


def test_toeplitz_helpers_match_the_dense_products():
    rng = np.random.default_rng(1)
    g = rng.standard_normal(57)
    t = toeplitz(g, np.zeros(40))
    np.testing.assert_allclose(F.toeplitz_gram(g, 40), t.T @ t, rtol=0, atol=1e-12)
    v = rng.standard_normal(57)
    np.testing.assert_allclose(F.toeplitz_transpose_apply(g, v, 40), t.T @ v, rtol=0, atol=1e-12)


def _lstsq(g, e0, scales, nv, params):
    mat, vec = F._stacked_system(g, e0, scales, nv, params)
    return np.linalg.lstsq(mat, vec, rcond=None)[0]


@pytest.mark.parametrize("variant", ["foma_ff", "ideal_actuator"])
def test_plan_matches_the_dense_least_squares(monkeypatch, variant):
    res = load_resolved("broadside_105mm_8x8")
    v = next(x for x in res.variants if x.name == variant)
    new = build_closed_loop(res, v, {})
    monkeypatch.setattr(F, "_solve_normal_equations", _lstsq)
    old = build_closed_loop(res, v, {})
    f_new, f_old = new.args[18].feedforward_rad, old.args[18].feedforward_rad
    scale = np.abs(f_old).max()
    assert scale > 1e-3
    assert np.abs(f_new - f_old).max() <= REL_TOL * scale
    p_new, p_old = new.design["feedforward_plan"], old.design["feedforward_plan"]
    assert p_new["first_tick"] == p_old["first_tick"] and p_new["last_tick"] == p_old["last_tick"]
    for key in ("predicted_peaks_feedback_only", "predicted_peaks_with_feedforward"):
        for name, value in p_old[key].items():
            assert p_new[key][name] == pytest.approx(value, rel=REL_TOL, abs=1e-15)
