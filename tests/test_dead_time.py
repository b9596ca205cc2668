"""Dead time read from a closed-loop log's voltage: the cascade replayed against the tracking loop itself."""

from __future__ import annotations

import math

import numpy as np
import pytest

from steering.dead_time import commanded_voltage, estimate_dead_time, replayable, snapped
from steering.experiments import mode_setup
from steering.identification import correlated_inflation, dead_time_from_voltage, dead_time_ticks, with_values
from steering.synthetic_log import LogNoise, synthesise_log

DT_S = 1e-3
COMMAND = np.radians(4.5) * np.sin(2 * math.pi * 0.5 * np.arange(4000) * DT_S)


def _rig(dead_ticks: int):
    return with_values(mode_setup("hils_nofc"), {"actuation_dead_time_s": dead_ticks * DT_S})


def test_replayed_cascade_is_the_loops_command_delayed():
    # noiseless log: the replay sees the readings the loop's cascade saw, so its voltage d ticks earlier is
    # the applied one to round-off (same arithmetic on the same numbers; 1e-9 V for the reading's floor)
    setup = _rig(7)
    log = synthesise_log(setup, COMMAND, seed=0, noise=LogNoise(0.0, 0.0, 0.0))
    u = commanded_voltage(log, setup)
    np.testing.assert_allclose(log["motor_voltage_v"][7:], u[:-7], rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(log["motor_voltage_v"][:7], 0.0, atol=0.0)


@pytest.mark.parametrize("dead_ticks", [0, 1, 13, 26])
def test_dead_time_is_found_through_logging_noise(dead_ticks):
    # default logging noise (0.2 mrad angles, 50 mV voltage): the cost one tick off is 30x or more the
    # minimum's on these logs, so the estimate is exact and the 95 % set one tick
    setup = _rig(dead_ticks)
    log = synthesise_log(setup, COMMAND, seed=dead_ticks)
    est = estimate_dead_time([log], mode_setup("hils_nofc"), dead_time_ticks(DT_S), correlated_inflation)
    assert est["ticks"] == dead_ticks and est["low_ticks"] == est["high_ticks"] == dead_ticks
    costs = est["cost"]
    neighbours = [costs[k] for k in (dead_ticks - 1, dead_ticks + 1) if k in costs]
    assert min(neighbours) > 10.0 * costs[dead_ticks]
    entry, why = dead_time_from_voltage([log], mode_setup("hils_nofc"), dead_time_ticks(DT_S))
    assert why is None and entry["identifiable"] and entry["ci_low"] <= dead_ticks * DT_S <= entry["ci_high"]
    # half a tick each side, clipped at the range's 0
    assert entry["ci_high"] - entry["ci_low"] == pytest.approx((0.5 if dead_ticks == 0 else 1.0) * DT_S, abs=1e-15)


def test_logs_that_cannot_be_replayed_fall_back_with_the_reason():
    log = synthesise_log(_rig(3), COMMAND[:1000], seed=0)
    assert replayable(log, DT_S, 60) is None
    short = {k: (v[:400] if isinstance(v, np.ndarray) else v) for k, v in log.items()}
    cases = {"no motor_voltage_v column": {k: v for k, v in log.items() if k != "motor_voltage_v"},
             "an open-loop log": {**log, "input_kind": "steering_wheel_angle"},
             "not sampled on the 1 ms controller ticks": {**log, "time_s": log["time_s"] * 1.5},
             "400 samples, under 560 (the longest lag and 500)": short}
    for why, bad in cases.items():
        assert replayable(bad, DT_S, 60) == why
        entry, reason = dead_time_from_voltage([log, bad], mode_setup("hils_nofc"), dead_time_ticks(DT_S))
        assert entry is None and reason == f"log 2 cannot be replayed ({why})"
    # timestamps rounded to the microsecond (an epoch-based logger): still on the ticks
    jittered = {**log, "time_s": np.round(log["time_s"] + 1e-7 * np.sin(np.arange(1000)), 6)}
    assert replayable(jittered, DT_S, 60) is None


def test_a_cascade_that_does_not_explain_the_voltage_falls_back():
    # a log taken with friction compensation on, replayed without it: the lag's cost is flat over many
    # ticks (the voltage differs by the compensation everywhere), so the dead time is not claimed
    rig = with_values(mode_setup("hils_fc"), {"actuation_dead_time_s": 20 * DT_S})
    log = synthesise_log(rig, COMMAND, seed=0)
    entry, why = dead_time_from_voltage([log], mode_setup("hils_nofc"), dead_time_ticks(DT_S))
    assert entry is None and "--compensate" in why
    entry, why = dead_time_from_voltage([log], mode_setup("hils_fc"), dead_time_ticks(DT_S))
    assert why is None and entry["value"] == pytest.approx(20 * DT_S, abs=1e-15)


def test_readings_snap_to_whole_counts_only_near_them():
    step = 2 * math.pi / 720
    counts = np.arange(-50, 50) * step
    rng = np.random.default_rng(0)
    noisy = counts + rng.normal(0.0, 0.05 * step, counts.size)
    np.testing.assert_allclose(snapped(noisy, 720.0), counts, atol=1e-15)
    half = counts + 0.5 * step  # a log of true angles half a count off the grid: left as is
    np.testing.assert_array_equal(snapped(half, 720.0), half)
    np.testing.assert_array_equal(snapped(noisy, 0.0), noisy)
    # unquantised: at rest on 0 for 60 % of the log, then a smooth ramp over many counts (RMS 0.18 count)
    resting = np.concatenate([np.zeros(600), np.linspace(0.0, 37.3 * step, 400)])
    np.testing.assert_array_equal(snapped(resting, 720.0), resting)
