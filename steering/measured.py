"""Comparison of the model with a user's measured rig log (``foma validate --measured``).

The CSV has a header row naming each column with its unit:

- time: ``time_s`` or ``time_ms``;
- the input, one of ``steering_wheel_angle_deg|rad`` (open loop, paper section 3: the
  angle is imposed on the model) or ``wheel_angle_cmd_deg|rad`` (closed loop: the model's
  cascade, by default the SILS one, tracks the command; ``foma validate --measured`` builds the
  model from presets with :func:`steering.experiments.preset_setup`);
- the measurement: ``wheel_angle_deg|rad``;
- optional further measurements: ``column_angle_deg|rad`` (``foma identify`` fits it with the wheel
  angle), ``motor_voltage_v`` (it gives ``foma identify`` the dead time) and ``motor_current_a`` (read).

Blank lines are skipped; every other row holds one finite number per column. Refused, one
line each naming the file (and the line): fewer than :data:`MIN_SAMPLES` samples, times that
do not increase strictly, a span over :data:`MAX_SPAN_S`, angles beyond :data:`MAX_WHEEL_ANGLE_RAD`
(road wheel, measured or commanded) or :data:`MAX_STEERING_WHEEL_ANGLE_RAD`. The input is
interpolated linearly onto the 1 ms controller grid, and the model's wheel angle is interpolated back onto the
measured instants. The metrics are those of paper Table 2 (:func:`table2_metrics`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from scenarios.core.parameters import ParameterError, read_csv_rows
from steering.experiments import mode_setup
from steering.open_loop import table2_metrics
from steering.simulate import simulate_open_loop, simulate_tracking

TIME_UNITS = {"time_s": 1.0, "time_ms": 1e-3}
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
INPUTS = ("steering_wheel_angle", "wheel_angle_cmd")
MEASURED = "wheel_angle"
#: optional measured columns: stem -> (trace name of the simulation, unit suffixes -> scale to SI)
OPTIONAL_CHANNELS = {
    "column_angle": ANGLE_UNITS,
    "motor_current": {"a": 1.0},
    "motor_voltage": {"v": 1.0},
}
#: fewest samples of a log: Table 2's maximum and RMS errors over fewer describe no manoeuvre (the
#: paper's records are 10 s at 1 ms, 10 000 samples)
MIN_SAMPLES = 10
#: longest log [s]: the model runs on the 1 ms grid over the whole span, so the span sets the work and
#: memory; the paper's tests last 10 s, the longest scenario 600 s (600 000 steps, well under a minute)
MAX_SPAN_S = 600.0
#: largest road-wheel angle [rad] (60 deg): beyond the 30-50 deg maximum Pitman-arm angle of steering
#: linkages (DESIGN.md section 3, Chrono's HMMWV), so a larger value is a unit or scaling error
MAX_WHEEL_ANGLE_RAD = math.radians(60.0)
#: largest steering-wheel angle [rad] (1 200 deg): the paper's overall ratio of about 20:1 (DESIGN.md
#: section 3) times the 60 deg road-wheel bound
MAX_STEERING_WHEEL_ANGLE_RAD = math.radians(1200.0)


def _angle_column(header: list[str], stem: str, path: Path,
                  units: dict[str, float] = ANGLE_UNITS) -> tuple[int, float] | None:
    found = [(i, name) for i, name in enumerate(header) if name.rsplit("_", 1)[0] == stem]
    if not found:
        return None
    if len(found) > 1:
        raise ParameterError(f"{path}: more than one {stem}_* column")
    index, name = found[0]
    unit = name.rsplit("_", 1)[1]
    if unit not in units:
        raise ParameterError(f"{path}: column {name!r}: unit must be {' or '.join(units)}")
    return index, units[unit]


def read_measured_csv(path: Path) -> dict[str, np.ndarray | str]:
    """Parse and check a rig log; returns time_s, input_rad, input_kind, wheel_angle_rad and, when the log has
    them, column_angle_rad, motor_current_a, motor_voltage_v (SI)."""
    path = Path(path)
    rows = read_csv_rows(path)
    if not rows or not any(cell.strip() for cell in rows[0]):
        raise ParameterError(f"{path}: expected a header row naming the columns (time_s, an input, wheel_angle_*)")
    header = [name.strip() for name in rows[0]]
    time_cols = [(i, TIME_UNITS[n]) for i, n in enumerate(header) if n in TIME_UNITS]
    if len(time_cols) != 1:
        raise ParameterError(f"{path}: needs exactly one time column (time_s or time_ms); header is {header}")
    inputs = {stem: _angle_column(header, stem, path) for stem in INPUTS}
    present = [stem for stem, col in inputs.items() if col is not None]
    if len(present) != 1:
        raise ParameterError(
            f"{path}: needs exactly one input column (steering_wheel_angle_deg|rad or wheel_angle_cmd_deg|rad)"
        )
    measured = _angle_column(header, MEASURED, path)
    if measured is None:
        raise ParameterError(f"{path}: missing measured column wheel_angle_deg or wheel_angle_rad")
    optional = {stem: _angle_column(header, stem, path, units) for stem, units in OPTIONAL_CHANNELS.items()}
    columns = ", ".join(header)
    samples = []
    for line, row in enumerate(rows[1:], start=2):
        if not any(cell.strip() for cell in row):
            continue  # a blank line
        if len(row) != len(header):
            raise ParameterError(f"{path}: line {line}: {len(row)} value(s), expected {len(header)} ({columns})")
        try:
            values = [float(cell) for cell in row]
        except ValueError:
            raise ParameterError(f"{path}: line {line}: expected a number in every column ({columns})") from None
        if not all(map(math.isfinite, values)):
            raise ParameterError(f"{path}: line {line}: expected finite numbers (no nan or inf)")
        samples.append(values)
    if len(samples) < MIN_SAMPLES:
        raise ParameterError(f"{path}: {len(samples)} sample(s); expected at least {MIN_SAMPLES} rows of numbers "
                             f"under the header")
    data = np.array(samples, dtype=float)
    time_s = data[:, time_cols[0][0]] * time_cols[0][1]
    steps = np.diff(time_s)
    if np.any(steps <= 0.0):
        k = int(np.flatnonzero(steps <= 0.0)[0])
        raise ParameterError(f"{path}: {header[time_cols[0][0]]}: time must increase strictly from row to row "
                             f"(sample {k + 2} is at or before sample {k + 1})")
    span = float(time_s[-1] - time_s[0])
    if span > MAX_SPAN_S:
        raise ParameterError(f"{path}: {header[time_cols[0][0]]}: the log spans {span:g} s; expected at most "
                             f"{MAX_SPAN_S:g} s (the model runs over the whole span at 1 ms)")
    limits = {"steering_wheel_angle": MAX_STEERING_WHEEL_ANGLE_RAD, "wheel_angle_cmd": MAX_WHEEL_ANGLE_RAD,
              MEASURED: MAX_WHEEL_ANGLE_RAD}
    for stem, col in ((present[0], inputs[present[0]]), (MEASURED, measured)):
        index, scale = col
        peak = float(np.max(np.abs(data[:, index]))) * scale
        if peak > limits[stem]:
            raise ParameterError(f"{path}: {header[index]}: peak {abs(peak / scale):g} is beyond "
                                 f"{math.degrees(limits[stem]):g} deg; expected a {stem.replace('_', ' ')} "
                                 f"in {header[index].rsplit('_', 1)[1]} (a unit or scaling error?)")
    in_index, in_scale = inputs[present[0]]
    log = {
        "time_s": time_s - time_s[0],
        "input_kind": present[0],
        "input_rad": data[:, in_index] * in_scale,
        "wheel_angle_rad": data[:, measured[0]] * measured[1],
    }
    for stem, col in optional.items():
        if col is not None:
            log[channel_name(stem)] = data[:, col[0]] * col[1]
    return log


def channel_name(stem: str) -> str:
    """The SI name of a measured channel (and of its simulated trace): ``column_angle`` -> ``column_angle_rad``."""
    return stem + {"column_angle": "_rad", "motor_current": "_a", "motor_voltage": "_v"}.get(stem, "_rad")


def simulate_log(log: dict, setup) -> dict[str, np.ndarray]:
    """The model's response to a log's input on the log's instants: wheel_angle_rad, column_angle_rad and,
    in closed loop, motor_current_a and motor_voltage_v.

    ``setup`` is a :class:`steering.experiments.ModeSetup`: the open-loop input is imposed on its plant
    (motor at 0 V); a closed-loop command is tracked by its cascade (its compensation switch) through its
    sensors and dead time, on the 1 ms controller grid.
    """
    dt = setup.control.sample_time_s
    grid = np.arange(0.0, float(log["time_s"][-1]) + 0.5 * dt, dt)
    drive = np.interp(grid, log["time_s"], log["input_rad"])
    plant = setup.plant.numeric()
    if log["input_kind"] == "steering_wheel_angle":
        traces = simulate_open_loop(drive, plant, dt)
        names = ("wheel_angle_rad", "column_angle_rad")
    else:
        cascade = setup.control.numeric(setup.plant, compensate=setup.compensate)
        traces = simulate_tracking(drive, plant, cascade, setup.sensors)
        names = ("wheel_angle_rad", "column_angle_rad", "motor_current_a", "motor_voltage_v")
    return {name: np.interp(log["time_s"], grid, traces[name]) for name in names}


def measured_metrics(log: dict, simulated_wheel_rad: np.ndarray) -> dict[str, float]:
    """Paper Table 2's metrics of the model's wheel angle against the log's, and the RMS error [rad]."""
    metrics = table2_metrics(log["wheel_angle_rad"], simulated_wheel_rad)
    return {
        "max_error_pct": metrics["max_error_pct"],
        "rms_measured_rad": metrics["rms_reference"],
        "rms_model_rad": metrics["rms_other"],
        "rms_difference_pct": metrics["rms_difference_pct"],
        "rms_error_rad": math.sqrt(float(np.mean((simulated_wheel_rad - log["wheel_angle_rad"]) ** 2))),
    }


def compare_with_measurement(path: Path, setup=None) -> tuple[dict[str, float | str], dict[str, np.ndarray]]:
    """Simulate the model on the log's input; returns (metrics, traces on the measured instants).

    ``setup`` (a :class:`steering.experiments.ModeSetup`) defaults to ``sils``: the paper's plant, the SILS
    cascade without compensation, exact sensors.
    """
    log = read_measured_csv(path)
    setup = mode_setup("sils") if setup is None else setup
    simulated = simulate_log(log, setup)["wheel_angle_rad"]
    result: dict[str, float | str] = {
        "file": str(path),
        "input": str(log["input_kind"]),
        "samples": int(log["time_s"].shape[0]),
        **measured_metrics(log, simulated),
    }
    traces = {
        "time_s": log["time_s"],
        "input_rad": log["input_rad"],
        "measured": log["wheel_angle_rad"],
        "model": simulated,
    }
    return result, traces
