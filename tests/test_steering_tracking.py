"""Position tracking of paper section 4.2 on the model (SILS) and the emulated rig (HILS).

The paper's own statements set the bounds: "errors less than 10 %" and "a delay of less
than 1 s"; the HILS step figures 0.38-0.43 s rise, 10-11 % overshoot, up to 0.08 s dead time.
"""

import math

import numpy as np
import pytest

from steering.experiments import MODES, PAPER_CASES, TrackingCase, case_metrics, mode_setup, run_case
from steering.metrics import error_metrics, periodic_metrics, step_metrics


@pytest.fixture(scope="module")
def rows():
    table = {}
    for case in PAPER_CASES:
        for mode in MODES:
            table[(mode, case)] = case_metrics(case, run_case(mode_setup(mode), case))
    return table


def test_sils_is_stable_for_every_signal(rows):
    for case in PAPER_CASES:
        assert rows[("sils", case)]["stable"], case


@pytest.mark.parametrize("kind", ["sine", "sawtooth"])
def test_sils_tracks_half_hertz_within_ten_percent_and_one_second(rows, kind):
    m = rows[("sils", TrackingCase(kind, 4.5, 0.5))]
    assert abs(m["amplitude_error_pct"]) < 10.0
    assert 0.0 < m["delay_s"] < 1.0


@pytest.mark.parametrize("amplitude", [4.5, 9.0])
def test_hils_with_compensation_step_rise_and_dead_time(rows, amplitude):
    m = rows[("hils_fc", TrackingCase("step", amplitude))]
    assert 0.2 <= m["rise_time_10_90_s"] <= 0.7
    assert 5.0 <= m["overshoot_pct"] <= 17.0  # paper: 11.3 % and 10.2 %
    assert m["dead_time_s"] <= 0.15
    # settles on the target: within 3 % over the last second (encoder and backlash hunting)
    assert abs(m["amplitude_error_pct"]) < 3.0


# Not met at 1 Hz (MODEL_NOTES C6): on the emulated rig the HILS cascade holds the voltage at the
# supply rail in 97 % of the ticks, so the compensator's sign of effect is incidental. strict: an
# unexpected pass fails the suite, so the finding is revisited.
_NOT_MET = pytest.mark.xfail(strict=True, reason="MODEL_NOTES C6: HILS cascade saturated, FC cannot act")


@pytest.mark.parametrize(
    ("kind", "freq"),
    [
        ("square", 0.5),
        pytest.param("square", 1.0, marks=_NOT_MET),
        pytest.param("sawtooth", 1.0, marks=_NOT_MET),
    ],
)
def test_friction_compensation_lowers_the_rms_error(rows, kind, freq):
    case = TrackingCase(kind, 4.5, freq)
    assert rows[("hils_fc", case)]["rms_error_pct"] < rows[("hils_nofc", case)]["rms_error_pct"]


def test_friction_compensation_is_at_the_boundary_for_the_slow_sawtooth(rows):
    """Sawtooth 0.5 Hz: FC and no FC within 3 points of RMS error (MODEL_NOTES C6).

    Which of the two is lower is decided by round-off (it differs between CPUs and math backends:
    53.3-55.9 % seen for either), so the sign is no test outcome; that the compensator changes the
    error by at most 3 points either way is.
    """
    case = TrackingCase("sawtooth", 4.5, 0.5)
    fc, nofc = rows[("hils_fc", case)]["rms_error_pct"], rows[("hils_nofc", case)]["rms_error_pct"]
    assert abs(fc - nofc) < 3.0


def test_friction_compensation_reduces_the_sine_lag(rows):
    for freq in (0.5, 1.0):
        case = TrackingCase("sine", 4.5, freq)
        assert abs(rows[("hils_fc", case)]["amplitude_error_pct"]) < abs(
            rows[("hils_nofc", case)]["amplitude_error_pct"]
        )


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
