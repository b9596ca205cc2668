"""The multirate vehicle step (:mod:`scenarios.runtime.vehicle_steps`, :mod:`scenarios.core.dense_output`):
the schedule rule, the dense output's order on a closed form, and the multirate loop against the
single-rate loop and against the continuous coupling by Radau.

Tolerances: the loop's acceptance against Radau (1e-4 rad/s of yaw rate, 1e-4 rad of road-wheel angle,
``tests/test_bench_smoke.py``) bounds the multirate loop against Radau and against the single-rate loop;
trace columns within 1e-3 of their scale (measured at most 1.1e-4; the aligning moment of the rows
inside a step, linear or quadratic interpolation, within 2e-3: measured 6.8e-4).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from firing.recoil import KIND_HALF_SINE, RecoilNumeric
from scenarios.core.dense_output import hermite, hermite_rate
from scenarios.runtime import loop as L
from scenarios.runtime.columns import COL
from scenarios.runtime.compose import build_closed_loop, common_period_ticks, simulate
from scenarios.runtime.radau import radau_reference
from scenarios.runtime.resolve import resolve
from scenarios.runtime.schema import parse_scenario
from scenarios.runtime.vehicle_steps import fine_ticks, vehicle_steps

GEOMETRY = {"ring_centre_x_m": 0.5, "ring_centre_y_m": 0.0, "ring_centre_z_m": 0.9, "trunnion_forward_m": 0.0,
            "trunnion_height_m": 0.0}
STATE_COLUMNS = ("yaw_rate_rad_s", "heading_rad", "x_m", "y_m", "lateral_velocity_m_s", "sideslip_rad",
                 "lateral_accel_m_s2", "wheel_angle_rad", "lateral_dev_m", "heading_dev_rad")
ACCEPTANCE = 1e-4  # rad/s and rad: the loop against Radau (foma bench)
OF_SCALE = 1e-3
ALIGNING_OF_SCALE = 2e-3


def resolved(**changes):
    data = {
        "schema_version": 1, "name": "multirate_test", "vehicle": {"preset": "8x8_boxer_like"}, "speed_km_h": 40.0,
        "manoeuvre": {"kind": "straight"}, "turret": {"mode": "fixed", "geometry": GEOMETRY, "azimuth_deg": 90.0},
        "firing": {"gun": "105mm_class", "recoil_model": "pulse", "events": [{"time_s": 1.0}]},
        "actuator": {"kind": "sil", "plant_overrides": {"wheel_damping_nm_s_per_rad": 800.0}},
        "variants": ["foma_ff", "ideal_actuator"], "duration_s": 1.6, "seed": 3,
    }
    data.update(changes)
    return resolve(parse_scenario(data, "test"), Path("test.yaml"))


@pytest.fixture(scope="module")
def runs():
    """Traces of each variant single-rate (1) and multirate (the reference step), and the closed loops."""
    res = resolved()
    cache: dict = {}
    out = {}
    for v in res.variants:
        for m in (1, common_period_ticks(res)):
            closed = build_closed_loop(res, v, cache, vehicle_ticks=m)
            out[v.name, m] = closed, simulate(closed)
    return res, out


def test_hermite_is_fourth_order_and_its_rate_third_on_a_closed_form():
    """x = sin(t) from t0 with exact end values and derivatives: the error within H^4 max|x''''| / 384
    (x'''' = sin, at most 1) and falling 16-fold per halving; the rate's error 8-fold."""
    theta = np.linspace(0.0, 1.0, 41)
    errors, rate_errors = [], []
    for step in (0.4, 0.2, 0.1):
        t0 = 0.7
        t = t0 + theta * step
        a, da, b, db = np.sin(t0), np.cos(t0), np.sin(t0 + step), np.cos(t0 + step)
        value = np.array([hermite(th, step, a, da, b, db) for th in theta])
        rate = np.array([hermite_rate(th, step, a, da, b, db) for th in theta])
        errors.append(np.abs(value - np.sin(t)).max())
        rate_errors.append(np.abs(rate - np.cos(t)).max())
        assert errors[-1] <= step**4 / 384.0
    ratio = np.array(errors[:-1]) / errors[1:]
    rate_ratio = np.array(rate_errors[:-1]) / rate_errors[1:]
    assert np.all((ratio > 14.0) & (ratio < 18.0)) and np.all((rate_ratio > 7.0) & (rate_ratio < 9.0))


def test_schedule_single_ticks_over_pulses_before_friction_changes_and_at_the_end():
    h = 1e-3
    pulse = RecoilNumeric(KIND_HALF_SINE, 1.0, 0.012, 0.0, np.zeros(0), np.zeros(0), np.array([0.030]))
    fine = fine_ticks(98, h, (pulse,), np.array([0, 61]))
    assert np.array_equal(np.nonzero(fine)[0], np.r_[np.arange(29, 43), 60])  # [t_k, t_k+1] meets [30, 42] ms
    steps = vehicle_steps(fine, 5)
    starts = np.nonzero(steps)[0]
    assert steps[-1] == 1 and np.array_equal(starts[:-1] + steps[starts[:-1]], starts[1:])
    coarse = starts[steps[starts] == 5]
    assert np.array_equal(coarse, [0, 5, 10, 15, 20, 45, 50, 55, 65, 70, 75, 80, 85, 90])
    assert np.all(steps[starts] > 0) and np.all(steps[::5] > 0)  # every multiple of 5 starts a step
    assert np.array_equal(vehicle_steps(fine, 1), np.ones(99, dtype=np.int64))


def test_aligning_indicator_is_the_quadratic_term_of_the_extrapolation():
    """M = 3 + 7 t + 2 t^2 (t in ticks) evaluated at ticks 8, 9, 10: the quadratic's term beyond the linear at
    the last plant mid-point of a 5-tick step from tick 10 is 2 d (d + 1), d = 4.5 ticks; 0 without three
    evaluations."""
    sv = np.zeros(L.N_SV)

    def moment(t):
        return 3.0 + 7.0 * t + 2.0 * t * t

    sv[L.SV_ALIGNING], sv[L.SV_ALIGNING_PREV], sv[L.SV_ALIGNING_PREV2] = moment(10), moment(9), moment(8)
    sv[L.SV_ALIGNING_PREV_TICK], sv[L.SV_ALIGNING_PREV2_TICK] = 9.0, 8.0
    assert L.aligning_curvature_nm(sv, 10, 5) == pytest.approx(2.0 * 4.5 * 5.5, rel=1e-12)
    sv[L.SV_ALIGNING_PREV2_TICK] = -1.0
    assert L.aligning_curvature_nm(sv, 10, 5) == 0.0


def test_refining_every_coarse_step_is_the_single_rate_loop(runs):
    """SIL with a negative tolerance: every planned coarse step runs as single ticks, bit for bit the
    single-rate loop (the multirate code path adds nothing else)."""
    res, out = runs
    closed, single = out["foma_ff", 1]
    refined = build_closed_loop(res, closed.variant, aligning_tolerance_nm=-1.0)
    assert refined.loop.vehicle_steps.max() == common_period_ticks(res)
    assert np.array_equal(simulate(refined), single, equal_nan=True)


def test_rig_and_every_tick_step_the_vehicle_every_tick():
    res = resolved(variants=["foma_ff"])
    v = res.variants[0]
    assert build_closed_loop(res, v).loop.vehicle_steps.max() == 5
    assert np.all(build_closed_loop(res, v, actuator="rig").loop.vehicle_steps == 1)
    single = resolved(variants=["foma_ff"], vehicle_integration="every_tick")
    assert np.all(build_closed_loop(single, single.variants[0]).loop.vehicle_steps == 1)


@pytest.mark.parametrize("variant", ["foma_ff", "ideal_actuator"])
def test_multirate_loop_matches_the_single_rate_loop(runs, variant):
    res, out = runs
    _, single = out[variant, 1]
    closed, multi = out[variant, common_period_ticks(res)]
    inside = closed.loop.vehicle_steps == 0
    assert inside.mean() > 0.7  # most rows come from the dense output
    for name in STATE_COLUMNS:
        c = COL[name]
        scale = np.abs(single[:, c]).max()
        assert np.abs(multi[:, c] - single[:, c]).max() <= OF_SCALE * scale, name
    c = COL["aligning_moment_nm"]
    assert np.abs(multi[:, c] - single[:, c]).max() <= ALIGNING_OF_SCALE * np.abs(single[:, c]).max()
    for name in ("yaw_rate_rad_s", "wheel_angle_rad"):
        assert np.abs(multi[:, COL[name]] - single[:, COL[name]]).max() <= ACCEPTANCE
    untouched = [COL[n] for n in ("time_s", "recoil_force_n")]  # functions of time alone
    assert np.array_equal(multi[:, untouched], single[:, untouched])


def test_dense_rows_are_as_accurate_as_the_step_ends(runs):
    """Ideal actuator (the vehicle integrated alone): against the single-rate loop, the rows inside the coarse
    steps err no more than twice the steps' ends do (interpolation error H^4/384 against RK4's global error)."""
    res, out = runs
    _, single = out["ideal_actuator", 1]
    closed, multi = out["ideal_actuator", common_period_ticks(res)]
    inside = closed.loop.vehicle_steps == 0
    for name in ("yaw_rate_rad_s", "heading_rad", "y_m", "lateral_velocity_m_s", "sideslip_rad"):
        d = np.abs(multi[:, COL[name]] - single[:, COL[name]])
        assert 0.0 < d[inside].max() <= 2.0 * d[~inside].max(), name


def test_multirate_loop_against_radau(runs):
    """The continuous coupling by Radau on the loop's held voltages, through the shot and 300 ms after."""
    res, out = runs
    closed, traces = out["foma_ff", common_period_ticks(res)]
    n = 1300
    ref = radau_reference(closed, traces, n_ticks=n)
    assert np.abs(traces[: n + 1, COL["yaw_rate_rad_s"]] - ref["yaw_rate_rad_s"]).max() <= ACCEPTANCE
    assert np.abs(traces[: n + 1, COL["wheel_angle_rad"]] - ref["road_wheel_angle_rad"]).max() <= ACCEPTANCE
