"""The run's verdict (scenarios.runtime.verdict): acceptance figures and lines, limit and rail checks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scenarios.runtime import verdict

ROOT = Path(__file__).resolve().parent.parent


def _metrics(heading: dict[str, float]) -> dict[str, dict[str, float]]:
    """driver_only with unit deviations; the others' heading as given, shot-induced road-path error 0.25,
    yaw rate 0.5."""
    out = {"driver_only": {"peak_heading_dev_rad": 1.0, "shot_peak_path_error_m": 1.0, "peak_yaw_rate_dev_rad_s": 1.0}}
    for name, value in heading.items():
        out[name] = {"peak_heading_dev_rad": value, "shot_peak_path_error_m": 0.25, "peak_yaw_rate_dev_rad_s": 0.5}
    return out


def test_acceptance_figures_and_the_printed_block() -> None:
    metrics = _metrics({"foma_pid": 0.5, "foma_lqr": 0.6, "foma_ff": 0.125, "ideal_actuator": 0.0})
    acc = verdict.acceptance(metrics, {v: True for v in metrics})
    assert acc["best_real_variant"] == "foma_ff"
    assert acc["heading_dev_reduction"]["foma_ff"] == pytest.approx(0.875)  # 1 - 0.125 / 1, exact in binary
    assert acc["heading_reduction_vs_ideal"]["foma_pid"] == pytest.approx(0.5)
    assert verdict.format_acceptance(acc) == "\n".join([
        "acceptance:",
        "  best real-actuator variant foma_ff: peak heading dev -87.5 % (>= 70 %: yes), shot-induced peak road-path "
        "error -75.0 % (>= 60 %: yes)",
        "  foma_ff peak yaw-rate dev -50.0 % (>= 30 %: yes)",
        "  heading-dev reduction relative to ideal_actuator: foma_pid 50 % (<70 %), foma_lqr 40 % (<70 %), "
        "foma_ff 88 %",
        "  all corrections within the limits: yes",
    ])  # fmt: skip
    assert [ok for _, ok in verdict.acceptance_lines(acc)] == [True, True, True, True]


def test_a_failed_criterion_fails_its_line() -> None:
    metrics = _metrics({"foma_pid": 0.5, "foma_lqr": 0.6, "foma_ff": 0.5, "ideal_actuator": 0.0})
    acc = verdict.acceptance(metrics, {"driver_only": True, "foma_ff": False})
    lines = verdict.acceptance_lines(acc)
    # the best real variant (foma_pid, first of the tie) reduces 50 % < 70 %, half the ideal's 100 % (< 70 %);
    # a correction beyond a limit
    assert acc["best_real_variant"] == "foma_pid"
    assert [ok for _, ok in lines] == [False, True, False, False]
    assert "(>= 70 %: NO)" in lines[0][0] and lines[3][0].endswith(": NO")
    assert verdict.acceptance({"driver_only": metrics["driver_only"]}, {}) == {}
    off_road = {v: {**m, "shot_peak_path_error_m": None} for v, m in metrics.items()}
    assert verdict.acceptance(off_road, {v: True for v in metrics}) == {}  # an open-loop manoeuvre: no road
    assert verdict.format_acceptance({}) == ""


def test_correction_checks_within_and_at_the_limits() -> None:
    angle, rate = 0.0698, 0.349
    metrics = {
        "at_rate": {"peak_correction_rad": 0.03, "peak_correction_rate_rad_s": rate},
        "round_off": {"peak_correction_rad": angle * (1 + 1e-12), "peak_correction_rate_rad_s": 0.1},
        "below": {"peak_correction_rad": 0.03, "peak_correction_rate_rad_s": rate * (1 - 1e-3)},
        "beyond": {"peak_correction_rad": 0.03, "peak_correction_rate_rad_s": rate * 1.01},
    }
    out = verdict.correction_checks(metrics, angle, rate)
    assert out["corrections_within_limits"] == {"at_rate": True, "round_off": True, "below": True, "beyond": False}
    assert out["corrections_at_limit"] == {"at_rate": {"angle": False, "rate": True},
                                           "round_off": {"angle": True, "rate": False},
                                           "below": {"angle": False, "rate": False},
                                           "beyond": {"angle": False, "rate": True}}  # fmt: skip


def test_rail_check() -> None:
    volt = np.array([0.0, 12.0, -24.0, 24.0, 23.9])
    assert verdict.rail_check(volt, 24.0) == {"supply_voltage_v": 24.0, "peak_voltage_v": 24.0, "rail_share": 0.4}
    assert verdict.rail_check(np.full(4, np.nan), 24.0) is None  # the ideal actuator has no motor


def test_the_verdict_loads_no_compiled_code() -> None:
    code = "import sys, scenarios.runtime.verdict; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out.stderr
