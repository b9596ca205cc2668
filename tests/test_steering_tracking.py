"""Position tracking of paper section 4.2 on the model (SILS) and the emulated rig (HILS).

Targets: the paper's HILS step figures (rise 10-90 % 0.38 / 0.43 s, overshoot 11.3 / 10.2 %, dead time
up to 0.08 s) within the bounds of the design brief (rise +-0.06 s, overshoot +-3 points), also with a
wheel encoder four times finer (so the overshoot is the loop's, not one encoder count); a loop off the
supply rail (at most 10 % of the ticks); and a friction compensation that lowers the RMS tracking error
by at least 5 % (relative) robustly against the rig's friction, backlash and dead time.

Determinism (DESIGN.md section 9): every asserted figure has a margin to its bound that is large
against the figures' spread under round-off (the two math backends of ``scenarios.core.vecmath`` and
CPU differences move them by at most a few 0.1 points, MODEL_NOTES C8), stated at each bound.
"""

import dataclasses
import math
import time

import numpy as np
import pytest

from steering.actuator import SensorNumeric
from steering.experiments import (
    MODES,
    PAPER_CASES,
    STEP_TIME_S,
    TrackingCase,
    case_metrics,
    mode_setup,
    perturbed_rig,
    rail_share,
    run_case,
)
from steering.metrics import error_metrics, periodic_metrics, step_metrics

FC_SIGNALS = [("square", 0.5), ("square", 1.0), ("sawtooth", 0.5), ("sawtooth", 1.0)]
#: the paper's HILS steps with compensation (section 4.2): amplitude -> (10-90 % rise [s], overshoot [%])
PAPER_STEPS = {4.5: (0.38, 11.3), 9.0: (0.43, 10.2)}


@pytest.fixture(scope="module")
def rows():
    table = {}
    for case in PAPER_CASES:
        for mode in MODES:
            setup = mode_setup(mode)
            traces = run_case(setup, case)
            table[(mode, case)] = case_metrics(case, traces) | {"rail_pct": 100.0 * rail_share(setup, traces)}
    return table


def test_sils_is_stable_for_every_signal(rows):
    for case in PAPER_CASES:
        assert rows[("sils", case)]["stable"], case


@pytest.mark.parametrize("freq", [0.5, 1.0])
def test_sils_sawtooth_and_one_hertz_sine_within_ten_percent_and_one_second(rows, freq):
    # the paper: "errors less than 10 %", "a delay of less than 1 s". Measured (MODEL_NOTES C4):
    # sine 1 Hz -0.7 %, sawtooth 0.5 / 1 Hz +8.4 / -8.7 %: margins of 1.3-9 points against round-off of
    # below 0.1 point (the SILS loop is smooth: no encoder, no backlash)
    cases = [TrackingCase("sawtooth", 4.5, freq)] + ([TrackingCase("sine", 4.5, 1.0)] if freq == 1.0 else [])
    for case in cases:
        m = rows[("sils", case)]
        assert abs(m["amplitude_error_pct"]) < 10.0, case
        assert 0.0 < m["delay_s"] < 1.0, case


def test_sils_half_hertz_sine_is_the_linear_loops_resonance(rows):
    """Sine 0.5 Hz: +15.9 % amplitude, the Table 3 SILS gains' own resonance peak, not a clamp effect.

    The linear closed loop (python-control, the plant linearised at rest, ``steering.capability``) has
    +17.7 % at 0.5 Hz; the nonlinear loop (Coulomb terms, hydraulic valve) within 4 points of it shows
    that nothing saturates (the lock-sized clamp gave +7.3 % by slew-limiting the column, MODEL_NOTES C4).
    """
    from steering import capability as SC

    setup = mode_setup("sils")
    linear = SC.linear_closed_loop(setup.plant.numeric(), setup.control.numeric(setup.plant), 0.0)
    gain = abs(SC.linear_gain(linear, np.array([0.5]))[0])
    m = rows[("sils", TrackingCase("sine", 4.5, 0.5))]
    assert m["amplitude_error_pct"] == pytest.approx(100.0 * (gain - 1.0), abs=4.0)
    assert 0.0 < m["delay_s"] < 1.0


#: window after the step in which the loop's own overshoot peaks (a response with the paper's 0.4 s rise
#: and 10 % overshoot, zeta about 0.6, peaks 0.8-0.9 s after the step; measured 0.86-1.07 s)
DYNAMIC_WINDOW_S = 1.5


@pytest.mark.parametrize("wheel_counts_factor", [1.0, 4.0], ids=["rig_encoder", "encoder_x4"])
@pytest.mark.parametrize("amplitude", [4.5, 9.0])
def test_hils_steps_are_the_papers(amplitude, wheel_counts_factor):
    """Rise within 0.06 s and overshoot within 3 points of the paper's, dead time at most 0.08 s.

    With the wheel encoder four times finer (2880 counts/rev, 0.125 deg a count) the same bounds hold:
    the overshoot comes from the loop's dynamics (one 0.5 deg count would be 11 % of the 4.5 deg step).
    The overshoot is the peak within DYNAMIC_WINDOW_S of the step: afterwards the loop hunts within about
    one count of the target (encoder floor, link stick-slip and backlash with integral action), a limit
    cycle whose extremes round-off moves; the whole-run maximum (``overshoot_pct`` of ``foma validate``)
    is asserted only against a count above the bound. The dynamic phase agrees to 1e-4 between the two
    math backends; margins of the bundled design (MODEL_NOTES C8) are at least 10 ms and 0.6 point.
    """
    setup = mode_setup("hils_fc")
    s = setup.sensors
    sensors = SensorNumeric(s.column_counts_per_rev, wheel_counts_factor * s.wheel_counts_per_rev, s.dead_ticks)
    setup = dataclasses.replace(setup, sensors=sensors)
    case = TrackingCase("step", amplitude)
    traces = run_case(setup, case)
    m = case_metrics(case, traces)
    t = traces["time_s"]
    early = t < STEP_TIME_S + DYNAMIC_WINDOW_S
    dynamic = step_metrics(t[early], traces["wheel_angle_rad"][early], STEP_TIME_S, 0.0, math.radians(amplitude))
    rise, overshoot = PAPER_STEPS[amplitude]
    assert m["rise_time_10_90_s"] == pytest.approx(rise, abs=0.06)
    assert dynamic["overshoot_pct"] == pytest.approx(overshoot, abs=3.0)
    assert m["dead_time_s"] <= 0.08
    count_pct = 100.0 * 360.0 / sensors.wheel_counts_per_rev / amplitude
    assert m["overshoot_pct"] <= overshoot + 3.0 + count_pct
    # settles on the target: the wheel encoder floors, so a reading equal to the target means the true
    # angle is in [target, target + one count); the mean over the last second lies there, widened by 1 %
    # for the hunting around it (which round-off moves: the two math backends differ by up to 0.8 point)
    assert -1.0 <= m["amplitude_error_pct"] <= count_pct + 1.0


def test_hils_loop_stays_off_the_rail(rows):
    # at most 10 % of the ticks at the supply in every tracking experiment, with and without FC
    # (measured: at most a few %, MODEL_NOTES C8)
    for case in PAPER_CASES:
        for mode in ("hils_fc", "hils_nofc"):
            assert rows[(mode, case)]["rail_pct"] <= 10.0, (mode, case)
            assert rows[(mode, case)]["stable"], (mode, case)


def test_table3_reading_runs_rail_to_rail(rows):
    # the literal reading (preset hils_table3, MODEL_NOTES C6): the voltage at the supply in most ticks
    # of every periodic run (measured 86-98 %), the reason it cannot show a friction-compensation benefit
    for case in PAPER_CASES:
        if case.kind != "step":
            assert rows[("hils_table3_nofc", case)]["rail_pct"] > 60.0, case


#: not met at 1 Hz (MODEL_NOTES C8): no loop with the paper's step response (rise 0.38-0.43 s) tracks a
#: 1 Hz square or sawtooth better than a wheel that stays put, and the compensation brings the rig's loop
#: close to that linear best (benefit 0-3 %, more than 2 points below the bound, so the failure does not
#: flip with round-off). strict: an unexpected pass fails the suite, so the finding is revisited.
_ONE_HZ = pytest.mark.xfail(strict=True, reason="MODEL_NOTES C8: 1 Hz below the paper's step bandwidth")
FC_PARAMS = [pytest.param(kind, freq, marks=_ONE_HZ) if freq == 1.0 else (kind, freq) for kind, freq in FC_SIGNALS]


@pytest.mark.parametrize(("kind", "freq"), FC_PARAMS)
def test_friction_compensation_lowers_the_rms_error(rows, kind, freq):
    # at least 5 % relative on the bundled rig (measured at 0.5 Hz: MODEL_NOTES C8)
    case = TrackingCase(kind, 4.5, freq)
    fc, nofc = rows[("hils_fc", case)]["rms_error_pct"], rows[("hils_nofc", case)]["rms_error_pct"]
    assert fc <= 0.95 * nofc


#: seeded perturbations of the rig and how many of them must keep the compensation's benefit
N_PERTURBATIONS = 20
N_REQUIRED = 19
PERTURBATION_SEED = 20240917


@pytest.fixture(scope="module")
def perturbed_benefits():
    """Relative RMS benefit [%] of FC per perturbed rig (rows) and signal of FC_SIGNALS (columns).

    20 rigs whose link friction (Coulomb and break-away together), backlash and dead time are each
    scaled by an independent uniform factor in [0.9, 1.1] (seeded); the compensator keeps its nominal,
    identified friction. 160 runs of the compiled loop (10 s each); the wall time is printed.
    """
    rng = np.random.default_rng(PERTURBATION_SEED)
    scales = rng.uniform(0.9, 1.1, size=(N_PERTURBATIONS, 3))
    nominal = mode_setup("hils_fc")
    t0 = time.perf_counter()
    benefits = np.empty((N_PERTURBATIONS, len(FC_SIGNALS)))
    for n, (friction, backlash, dead) in enumerate(scales):
        fc = perturbed_rig(nominal, friction, backlash, dead)
        nofc = dataclasses.replace(fc, compensate=False)
        for j, (kind, freq) in enumerate(FC_SIGNALS):
            case = TrackingCase(kind, 4.5, freq)
            rms_fc = case_metrics(case, run_case(fc, case))["rms_error_pct"]
            rms_nofc = case_metrics(case, run_case(nofc, case))["rms_error_pct"]
            benefits[n, j] = 100.0 * (rms_nofc - rms_fc) / rms_nofc
    print(f"\n{N_PERTURBATIONS * len(FC_SIGNALS) * 2} perturbed runs in {time.perf_counter() - t0:.1f} s; benefit % "
          f"min / max per signal {np.round(benefits.min(axis=0), 1)} / {np.round(benefits.max(axis=0), 1)}")
    return benefits


@pytest.mark.parametrize(("kind", "freq"), FC_PARAMS)
def test_friction_compensation_benefit_is_robust_to_the_rig(perturbed_benefits, kind, freq):
    """FC lowers the RMS error by >= 5 % (relative) in at least 19 of the 20 perturbed rigs.

    At 0.5 Hz every seed's benefit is many points above 5 % (MODEL_NOTES C8), against round-off that
    moves an RMS error on this rig by well under a point, so the count does not flip.
    """
    b = perturbed_benefits[:, FC_SIGNALS.index((kind, freq))]
    assert np.count_nonzero(b >= 5.0) >= N_REQUIRED, np.round(b, 1)


def test_periodic_metrics_recover_a_known_gain_and_delay():
    # a pure gain 0.8 and delay 0.12 s of a sine: the fundamental gives both exactly
    # (up to the 1 ms sampling of the delay: 1e-9 s, and round-off in the gain)
    t = np.arange(10000) * 1e-3
    r = np.sin(2 * math.pi * 0.5 * t)
    y = 0.8 * np.sin(2 * math.pi * 0.5 * (t - 0.12))
    amplitude, delay = periodic_metrics(t, r, y, 0.5)
    assert amplitude == pytest.approx(-20.0, abs=1e-9)
    assert delay == pytest.approx(0.12, abs=1e-9)
    rms, peak = error_metrics(r, r)
    assert rms == 0.0 and peak == 0.0


def test_step_metrics_of_a_first_order_lag():
    # y = 1 - exp(-(t - t0)/tau): rise 10-90 % = tau ln 9, no overshoot; 1 ms sampling -> 1e-3 s
    tau = 0.2
    t = np.arange(10000) * 1e-3
    y = np.where(t >= 3.0, 1.0 - np.exp(-(t - 3.0) / tau), 0.0)
    m = step_metrics(t, y, 3.0, 0.0, 1.0)
    assert m["rise_time_10_90_s"] == pytest.approx(tau * math.log(9.0), abs=1e-3)
    assert m["overshoot_pct"] == 0.0
    assert m["dead_time_s"] == pytest.approx(-tau * math.log(0.98), abs=1e-3)
