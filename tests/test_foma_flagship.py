"""Flagship acceptance and properties of the FOMA designs on it.

The thresholds are those of :func:`scenarios.apps.run.acceptance`; they are checked on the deterministic
flagship run (seeded sensor noise), so no further tolerance applies.
"""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.apps.run import acceptance, run_resolved
from scenarios.runtime.compose import aligning_stiffness, shimmy_check
from scenarios.runtime.resolve import load_resolved


@pytest.fixture(scope="module")
def flagship():
    return run_resolved(load_resolved("broadside_105mm_8x8"))


def test_flagship_acceptance(flagship):
    acc = acceptance(flagship)
    best = acc["best_real_variant"]
    assert acc["heading_dev_reduction"][best] >= 0.70
    assert acc["shot_path_error_reduction"][best] >= 0.60
    assert acc["foma_ff_yaw_rate_dev_reduction"] >= 0.30
    # the real-actuator counterpart of the ideal-actuator bound (same design: LQR + feedforward)
    assert acc["heading_reduction_vs_ideal"]["foma_ff"] >= 0.70
    assert all(flagship.checks["corrections_within_limits"].values())


def test_driver_only_matches_the_open_loop_broadside_figures(flagship):
    """Against the intended motion, driver-only sees the open-loop shot response (by linearity the
    driver's own steering cancels out): vehicle/MODEL_NOTES.md gives -2.15 deg/s peak yaw rate for the
    same shot; the reference model's nonlinear-vs-linear mismatch and the driver's small steering
    keep the two within 5 %."""
    m = flagship.by_name()["driver_only"].metrics
    assert np.degrees(m["peak_yaw_rate_dev_rad_s"]) == pytest.approx(2.15, rel=0.05)


def test_ideal_actuator_is_the_bound(flagship):
    v = flagship.by_name()
    for name in ("foma_pid", "foma_lqr", "foma_ff"):
        assert v["ideal_actuator"].metrics["peak_heading_dev_rad"] < v[name].metrics["peak_heading_dev_rad"]


def test_feedforward_starts_before_the_shot(flagship):
    v = flagship.by_name()["foma_ff"]
    plan = v.design["feedforward_plan"]
    assert plan["start_s"] == pytest.approx(2.0 - flagship.resolved.foma.feedforward.lead_s, abs=1e-12)
    corr = v.traces[:, 10]
    k_shot = int(round(2.0 / flagship.resolved.base_step_s))
    assert np.abs(corr[:k_shot]).max() > np.radians(0.1)  # a real pre-emptive correction
    pred = plan["predicted_peaks_with_feedforward"]
    base = plan["predicted_peaks_feedback_only"]
    assert pred["heading_rad"] < base["heading_rad"] and pred["yaw_rate_rad_s"] < base["yaw_rate_rad_s"]


def test_lqr_design_is_stable_and_identification_is_recorded(flagship):
    v = flagship.by_name()["foma_lqr"]
    assert v.design["lqr"]["closed_loop_pole_radius_max"] < 1.0 and v.design["lqr"]["observer_pole_radius_max"] < 1.0
    assert v.design["linear_closed_loop_spectral_radius"] < 1.0
    ident = flagship.by_name()["foma_pid"].design["actuator_model"]
    assert ident["method"] == "identified"
    # the loaded sized actuator: 1 deg step 63 % at 60 ms (foma actuator); the first-order fit is of that order
    assert 0.03 < ident["time_constant_s"] < 0.2
    ff = flagship.by_name()["foma_ff"].design
    assert ff["lqr"]["closed_loop_pole_radius_max"] < 1.0 and ff["lqr"]["observer_pole_radius_max"] < 1.0
    assert ff["linear_closed_loop_spectral_radius"] < 1.0
    # the LQRs and the receding-horizon FOMA: the one loaded identification of the scenario, its fit
    # reported (the loaded sized actuator rises in about 90 ms: within 0.1 deg RMS over the fitted responses)
    loaded = flagship.by_name()["foma_mpc"].design["actuator_model"]
    assert ff["actuator_model"] == loaded == v.design["actuator_model"]
    assert loaded["method"] == "identified_loaded" and loaded["order"] == 3
    assert loaded["rms_error_rad"] < np.radians(0.1)


def test_shimmy_check_flags_the_paper_plant_under_the_8x8():
    res = load_resolved("broadside_105mm_8x8_paper_steering")
    assert shimmy_check(res)["stable"]  # with the scenario's steering damper
    from dataclasses import replace

    bare = replace(res, plant=res.plant.model_copy(update={"wheel_damping_nm_s_per_rad": 150.0}))
    check = shimmy_check(bare)
    assert not check["stable"] and 6.0 < check["frequency_hz"] < 9.0
    # whole-steering aligning stiffness of the 8x8 at 40 km/h: 3.4 times K_SL
    assert aligning_stiffness(res) == pytest.approx(52797, rel=1e-3)
