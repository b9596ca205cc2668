"""Candidate readings of paper Table 3 on the bundled plant and emulated rig (MODEL_NOTES C7).

Prints, per reading and rig variant: SILS amplitude error / delay at 0.5 Hz, the HILS step
metrics with FC, the fraction of ticks at the supply rail and the RMS error without / with FC.
Run: ``.venv/bin/python -m studies.readings_study`` (about 2 min on one core).
"""

from __future__ import annotations

import math

import numpy as np

from steering.actuator import EXACT_SENSORS
from steering.experiments import DURATION_S, TrackingCase, case_metrics, mode_setup
from steering.simulate import simulate_tracking

TABLE3 = {"sils": ((9.5, 0.01, 2.7), (33.0, 2.7, 0.03)), "hils": ((15.0, 0.01, 6.0), (40.0, 0.15, 0.03))}
REV_PER_RAD = 1.0 / (2.0 * math.pi)
DEG_PER_RAD = 180.0 / math.pi
READINGS = {
    "C1-C3 (bundled): ideal, rad, x ratio": {},
    "parallel, rad, x ratio": {"parallel": True},
    "parallel, rad, outer output = column angle": {"parallel": True, "ratio": False},
    "ideal, inner error in deg": {"inner_unit": DEG_PER_RAD},
    "ideal, inner error in revolutions": {"inner_unit": REV_PER_RAD},
}
PERIODIC = [TrackingCase(k, 4.5, f) for k in ("square", "sawtooth", "sine") for f in (0.5, 1.0)]
STEPS = [TrackingCase("step", 4.5), TrackingCase("step", 9.0)]


def cascade(setup, gains, compensate, parallel=False, ratio=True, inner_unit=1.0, filter_s=None):
    """CascadeNumeric of ``setup`` with Table 3 ``gains`` under one reading."""
    (ip, ii, idd), (op, oi, od) = gains
    c = setup.control.numeric(setup.plant, compensate=compensate)
    ki, kd = (1.0, 1.0) if parallel else (ip, ip)
    ko = 1.0 if parallel else op
    return c._replace(
        inner_kp=ip, inner_ki=ki * ii, inner_kd=kd * idd,
        outer_kp=op, outer_ki=ko * oi, outer_kd=ko * od,
        inner_error_unit_per_rad=inner_unit,
        outer_output_column_rad_per_unit=setup.plant.overall_steering_ratio if ratio else 1.0,
        derivative_filter_s=c.derivative_filter_s if filter_s is None else filter_s,
    )  # fmt: skip


def run(setup, c, sensors, case):
    """case_metrics of one run plus ``rail``: fraction of ticks at the supply voltage."""
    time_s = np.arange(round(DURATION_S / c.sample_time_s)) * c.sample_time_s
    traces = simulate_tracking(case.reference(time_s), setup.plant.numeric(), c, sensors)
    row = case_metrics(case, traces)
    row["rail"] = float(np.mean(np.abs(traces["motor_voltage_v"]) >= 0.999 * c.voltage_limit_v))
    return row


def report(name, reading, sensors, sils=True, filter_s=None):
    """Print one line block for ``reading`` on the rig with ``sensors``."""
    sils_setup, hils_setup = mode_setup("sils"), mode_setup("hils_table3_fc")
    print(f"== {name}")
    if sils:
        c = cascade(sils_setup, TABLE3["sils"], False, **reading)
        parts = []
        for kind in ("sine", "sawtooth"):
            m = run(sils_setup, c, EXACT_SENSORS, TrackingCase(kind, 4.5, 0.5))
            parts.append(f"{kind} 0.5 Hz {m['amplitude_error_pct']:+.1f} % / {m['delay_s']:.3f} s rail {m['rail']:.2f}")
        print("  SILS:", "; ".join(parts))
    hils = {fc: cascade(hils_setup, TABLE3["hils"], fc, filter_s=filter_s, **reading) for fc in (False, True)}
    for case in STEPS:
        m = run(hils_setup, hils[True], sensors, case)
        rise = "-" if m["rise_time_10_90_s"] is None else f"{m['rise_time_10_90_s']:.3f}"
        print(f"  HILS FC step {case.amplitude_deg:g} deg: rise {rise} s, overshoot {m['overshoot_pct']:.1f} %,"
              f" final {m['amplitude_error_pct']:+.1f} %")  # fmt: skip
    cells = []
    for case in PERIODIC:
        off, on = (run(hils_setup, hils[fc], sensors, case) for fc in (False, True))
        mark = "+" if on["rms_error_pct"] < off["rms_error_pct"] else "-"
        cells.append(f"{case.kind} {case.freq_hz:g}: {off['rms_error_pct']:.1f}/{on['rms_error_pct']:.1f}{mark}"
                     f" rail {off['rail']:.2f}")  # fmt: skip
    print("  HILS RMS % no-FC/FC:", "; ".join(cells), flush=True)


def main():
    bundled = mode_setup("hils_fc").sensors
    x4 = bundled._replace(dead_ticks=1, wheel_counts_per_rev=4.0 * bundled.wheel_counts_per_rev)
    for name, reading in READINGS.items():
        report(f"{name} | rig as bundled (20 ms, 720 counts/rev)", reading, bundled)
        report(f"{name} | rig 1 ms, wheel 2880 counts/rev", reading, x4, sils=False)
    rev = READINGS["ideal, inner error in revolutions"]
    for filter_s in (0.009, 0.011):
        report(f"revolutions | rig 1 ms, 2880 counts/rev, T_f {1e3 * filter_s:g} ms", rev, x4, False, filter_s)


if __name__ == "__main__":
    main()
