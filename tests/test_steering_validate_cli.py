"""``foma validate``: the full run's outputs, the --measured round trip, and bad input."""

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from steering.experiments import MODES, mode_setup
from steering.open_loop import MANOEUVRES
from steering.simulate import simulate_open_loop, simulate_tracking

FOMA = [sys.executable, "-m", "scenarios.apps.cli"]


def run_foma(*args, cwd=None):
    return subprocess.run([*FOMA, *args], capture_output=True, text=True, cwd=cwd, timeout=600)


@pytest.fixture(scope="module")
def validation(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate") / "out"
    result = run_foma("validate", "--out", str(out))
    assert result.returncode == 0, result.stderr
    return out, json.loads((out / "validation.json").read_text()), result.stdout


def test_validation_document_has_the_promised_fields(validation):
    out, doc, stdout = validation
    tracking_keys = {
        "mode",
        "signal",
        "freq_hz",
        "amplitude_deg",
        "stable",
        "rms_error_pct",
        "max_error_pct",
        "amplitude_error_pct",
        "delay_s",
        "rise_time_10_90_s",
        "overshoot_pct",
        "dead_time_s",
    }
    assert len(doc["tracking"]) == len(MODES) * 8
    modes = {"sils", "hils_fc", "hils_nofc", "hils_table3_fc", "hils_table3_nofc"}
    assert {r["mode"] for r in doc["tracking"]} == modes
    for row in doc["tracking"]:
        assert tracking_keys <= set(row)
        if row["signal"] == "step":
            assert row["delay_s"] is None and row["rise_time_10_90_s"] is not None
        else:
            assert row["rise_time_10_90_s"] is None and row["overshoot_pct"] is None
    assert {r["maneuver"] for r in doc["open_loop"]} == {m.name for m in MANOEUVRES}
    for row in doc["open_loop"]:
        assert {"maneuver", "peak_steering_wheel_deg", "peak_wheel_angle_deg", "rms_wheel_angle_rad",
                "paper_rms_actual", "paper_rms_sim", "paper_max_error_pct", "paper_rms_difference_pct"} <= set(row)
    assert {"nominal_order", "observed_order", "error_at_default_step_rad", "reference"} <= set(doc["convergence"])
    assert len(list(out.glob("tracking_*.png"))) == 8 and len(list(out.glob("open_loop_*.png"))) == 4
    assert all(p.stat().st_size > 10_000 for p in out.glob("*.png"))
    assert "paper" in stdout and "rise 0.38 s" in stdout and "curve only" in stdout
    assert not list(out.parent.glob(".out.*")), "temporary folder left behind"


def test_steering_ratio_is_that_of_a_heavy_vehicle(validation):
    _, doc, _ = validation
    # the paper's Fig. 9: 90 deg at the steering wheel gives about 4 deg at the road wheel
    step90 = next(r for r in doc["open_loop"] if r["maneuver"] == "step_steer_90")
    assert 3.5 <= step90["peak_wheel_angle_deg"] <= 4.5
    assert 18.0 <= doc["steering_ratio"]["static_column_to_wheel"] <= 26.0


def test_step_steer_ratio_is_the_steady_angle_of_springs_in_series(validation):
    """Held 90 deg step: the wheel settles where the linkage spring K_SL and the self-centring K_fw balance.

    Closed form: ratio = G N_M (K_SL + K_fw) / K_SL (the Cardan joint gives out = in at 90 deg). The
    torsion bar and the column spring carry the 5.6 N m of the self-centring moment at the column with
    a twist of 1e-4 of the 1.57 rad, hence 0.2 % tolerance; the overshoot peak is 7 % off.
    """
    from steering.parameters import load_plant_preset

    _, doc, _ = validation
    p = load_plant_preset("paper")[0]
    expected = p.overall_steering_ratio * (p.linkage_stiffness_nm_per_rad + p.wheel_stiffness_nm_per_rad) \
        / p.linkage_stiffness_nm_per_rad
    sr = doc["steering_ratio"]
    assert sr["step_steer_90_ratio"] == pytest.approx(expected, rel=2e-3)
    assert 90.0 / sr["step_steer_90_deg_peak_wheel_angle_deg"] < 0.95 * expected


def write_log(path, header, rows):
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)


def test_measured_round_trip_open_loop(tmp_path):
    # a "rig log" made by the model itself, sampled at 2 ms in degrees and milliseconds:
    # the comparison must find the model again, up to linear interpolation (< 0.5 %)
    plant = mode_setup("sils").plant.numeric()
    t = np.arange(8000) * 1e-3
    sw = np.radians(90.0) * np.sin(2 * math.pi * 0.5 * t)
    wheel = simulate_open_loop(sw, plant)["wheel_angle_rad"]
    rows = [(1e3 * t[k], math.degrees(sw[k]), math.degrees(wheel[k])) for k in range(0, 8000, 2)]
    log = tmp_path / "rig.csv"
    write_log(log, ["time_ms", "steering_wheel_angle_deg", "wheel_angle_deg"], rows)
    out = tmp_path / "cmp"
    result = run_foma("validate", "--measured", str(log), "--out", str(out))
    assert result.returncode == 0, result.stderr
    doc = json.loads((out / "measured_comparison.json").read_text())
    assert doc["input"] == "steering_wheel_angle"
    assert doc["max_error_pct"] < 0.5 and doc["rms_difference_pct"] < 0.1
    assert (out / "measured_comparison.png").stat().st_size > 10_000


def test_measured_round_trip_closed_loop_and_a_real_difference(tmp_path):
    setup = mode_setup("sils")
    t = np.arange(6000) * 1e-3
    cmd = np.radians(4.5) * np.sin(2 * math.pi * 0.5 * t)
    wheel = simulate_tracking(cmd, setup.plant.numeric(), setup.control.numeric(setup.plant))["wheel_angle_rad"]
    log = tmp_path / "rig.csv"
    write_log(
        log, ["time_s", "wheel_angle_cmd_rad", "wheel_angle_rad"], [(t[k], cmd[k], 1.1 * wheel[k]) for k in range(6000)]
    )
    result = run_foma("validate", "--measured", str(log), "--out", str(tmp_path / "cmp"))
    assert result.returncode == 0, result.stderr
    doc = json.loads((tmp_path / "cmp" / "measured_comparison.json").read_text())
    # the log is the model scaled by 1.1: RMS difference 1 - 1/1.1 = 9.09 %
    assert doc["rms_difference_pct"] == pytest.approx(100 * (1 - 1 / 1.1), abs=0.05)


def _rows(first, second, n=12):
    """``n`` samples: the first row ``first``, the others ``second`` with the time counted up."""
    return [first] + [(second[0] + i, *second[1:]) for i in range(n - 1)]


@pytest.mark.parametrize(
    ("header", "rows", "message"),
    [
        (["time_s", "wheel_angle_deg"], _rows((0, 1), (1, 2)), "needs exactly one input column"),
        (["time_s", "steering_wheel_angle_deg"], _rows((0, 1), (1, 2)), "missing measured column"),
        (["t", "steering_wheel_angle_deg", "wheel_angle_deg"], _rows((0, 1, 1), (1, 2, 2)), "time column"),
        (["time_s", "steering_wheel_angle_grad", "wheel_angle_deg"], _rows((0, 1, 1), (1, 2, 2)),
         "unit must be deg or rad"),
        (["time_s", "steering_wheel_angle_deg", "wheel_angle_deg"], _rows((0, 1, 1), (0, 2, 2)), "time must increase"),
        (["time_s", "steering_wheel_angle_deg", "wheel_angle_deg"], _rows((0, 1, 1), (1, "x", 2)),
         "expected a number"),
    ],
)
def test_bad_measured_logs_exit_2_with_one_line(tmp_path, capsys, header, rows, message):
    from scenarios.apps.cli import main

    log = tmp_path / "bad.csv"
    write_log(log, header, rows)
    out = tmp_path / "never"
    assert main(["validate", "--measured", str(log), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and str(log) in err
    assert "Traceback" not in err
    assert not out.exists()


def test_missing_measured_file_exits_2(tmp_path, capsys):
    from scenarios.apps.cli import main

    assert main(["validate", "--measured", str(tmp_path / "nope.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "cannot read file" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_measured_against_a_rig_preset_finds_the_rig_again(tmp_path):
    # a noiseless log of the emulated rig (hils_nofc: paper_rig with the hils cascade) at the CSV's 9 significant
    # digits: validated on --rig-preset paper_rig it is the same model, so its error is that of the log's wheel
    # encoder reading against the true angle the model reports. Within 25 %, not to round-off: the rig's loop is
    # chaotic at one encoder count (steering/MODEL_NOTES I1), and the CSV's rounding of the command moves the
    # counts' instants (measured 4 % off). The default model (the paper plant, SILS cascade, no link friction)
    # is farther off than that
    from scenarios.apps.cli import main
    from steering.synthetic_log import LogNoise, synthesise_log, write_log_csv

    setup = mode_setup("hils_nofc")
    command = np.radians(4.5) * np.sin(2 * math.pi * 0.5 * np.arange(3000) * 1e-3)
    log = synthesise_log(setup, command, seed=0, noise=LogNoise(0.0, 0.0, 0.0))
    path = tmp_path / "rig.csv"
    write_log_csv(path, log)
    traces = simulate_tracking(command, setup.plant.numeric(), setup.control.numeric(setup.plant), setup.sensors)
    quantisation = math.sqrt(float(np.mean((traces["wheel_angle_rad"] - traces["wheel_angle_meas_rad"]) ** 2)))
    assert main(["validate", "--measured", str(path), "--rig-preset", "paper_rig", "--out", str(tmp_path / "a")]) == 0
    on_rig = json.loads((tmp_path / "a" / "measured_comparison.json").read_text())
    assert on_rig["model"]["rig_preset"] == "paper_rig"
    assert on_rig["rms_error_rad"] == pytest.approx(quantisation, rel=0.25)
    assert main(["validate", "--measured", str(path), "--out", str(tmp_path / "b")]) == 0
    on_model = json.loads((tmp_path / "b" / "measured_comparison.json").read_text())
    assert on_model["rms_error_rad"] > 1.5 * quantisation


@pytest.mark.parametrize(("argv", "message"), [
    (["--rig-preset", "paper_rig"], "--rig-preset: applies to --measured only"),
    (["--measured", "LOG", "--plant-preset", "no_such_plant"], "no_such_plant"),
    (["--measured", "LOG", "--control-preset", "sils", "--compensate"], "--compensate"),
])
def test_bad_model_options_exit_2_with_one_line(tmp_path, capsys, argv, message):
    from scenarios.apps.cli import main

    log = tmp_path / "rig.csv"
    write_log(log, ["time_s", "wheel_angle_cmd_rad", "wheel_angle_rad"], _rows((0, 0, 0), (1, 0, 0)))
    out = tmp_path / "never"
    argv = [str(log) if a == "LOG" else a for a in argv]
    assert main(["validate", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    assert not out.exists()
