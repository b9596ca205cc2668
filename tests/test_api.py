"""The notebook API (:mod:`scenarios.apps.api`): the same run, validation and summary as ``foma run``,
traces and metrics as pandas tables, the report's figures, the linear and nonlinear models, and the
example script that uses all of them.

A 0.5 s cut of the flagship (the shot at 0.2 s, two variants) keeps each run short.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from scenarios.apps.api import FIGURE_NAMES, ScenarioResult, load, run_scenario
from scenarios.apps.cli import main
from scenarios.core.parameters import ParameterError
from scenarios.runtime.columns import ALL_COLUMNS

ROOT = Path(__file__).resolve().parent.parent
FLAGSHIP = ROOT / "scenarios" / "library" / "broadside_105mm_8x8.yaml"
SHORT = {"duration_s": 0.5, "firing.events.0.time_s": 0.2, "variants": ["driver_only", "foma_pid"]}


def _short_file(tmp_path: Path) -> Path:
    data = yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))
    data.update(duration_s=0.5, variants=["driver_only", "foma_pid"])
    data["firing"]["events"][0]["time_s"] = 0.2
    path = tmp_path / "short.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def short() -> ScenarioResult:
    return run_scenario("broadside_105mm_8x8", overrides=SHORT)


def test_traces_are_a_dataframe_per_variant_indexed_by_time(short):
    assert short.variants == ["driver_only", "foma_pid"] and list(short.traces) == short.variants
    for name, frame in short.traces.items():
        raw = next(v.traces for v in short.run.variants if v.name == name)
        assert isinstance(frame, pd.DataFrame) and frame.index.name == "time_s"
        assert list(frame.columns) == [c for c in ALL_COLUMNS if c != "time_s"]
        assert len(frame) == 501 and frame.index[-1] == pytest.approx(0.5, abs=1e-12)
        np.testing.assert_array_equal(frame.to_numpy(), raw[:, 1:])  # the loop's own array, unchanged


def test_the_metrics_and_summary_are_those_foma_run_writes(short, tmp_path):
    """Same resolution, same loop, same checks: summary.json of ``foma run`` on the same scenario equals the
    API's summary, metric for metric (JSON round-trips floats exactly)."""
    assert main(["run", str(_short_file(tmp_path)), "--out", str(tmp_path / "run"), "--no-rrd"]) == 0
    written = json.loads((tmp_path / "run" / "summary.json").read_text(encoding="utf-8"))
    assert list(written["variants"]) == short.variants
    for name in short.variants:
        want = written["variants"][name]["metrics"]
        assert list(short.metrics.columns) == list(want)  # whatever summary.json holds, in its order
        got = short.metrics.loc[name]
        for key, value in want.items():
            assert (np.isnan(got[key]) if value is None else got[key] == value), (name, key)
    assert written["checks"] == json.loads(json.dumps(short.summary["checks"]))


def test_a_dict_runs_like_the_file_it_came_from(short):
    data = yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))
    data.update(duration_s=0.5, variants=["driver_only", "foma_pid"])
    data["firing"]["events"][0]["time_s"] = 0.2
    before = json.dumps(data, sort_keys=True)
    from_dict = run_scenario(data)
    assert json.dumps(data, sort_keys=True) == before  # the caller's dict is not changed
    pd.testing.assert_frame_equal(from_dict.metrics, short.metrics)
    assert from_dict.summary["scenario"]["source_file"] == "scenario dict"


@pytest.mark.parametrize("overrides, message", [
    ({"speed_km_h": -3}, "speed_km_h: Input should be greater than 0"),
    ({"turret.azimuth_deg": "left"}, "turret.fixed.azimuth_deg: Input should be a valid number"),
    ({"firing.events.4.time_s": 1.0}, "firing.events.4.time_s: index 4 out of range"),
])
def test_bad_input_names_the_field(overrides, message):
    with pytest.raises(ParameterError, match=message.replace(".", r"\.")):
        run_scenario("broadside_105mm_8x8", overrides=overrides)


def test_a_bad_dict_is_refused_as_the_command_line_refuses_the_file(tmp_path, capsys):
    data = yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))
    data["speed_km_h"] = 1000
    with pytest.raises(ParameterError) as caught:
        load(data)
    assert str(caught.value) == "scenario dict: speed_km_h: Input should be less than or equal to 120 (got 1000)"
    path = tmp_path / "fast.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    assert main(["check", str(path)]) == 2
    assert capsys.readouterr().err.strip() == f"foma check: error: {path}: speed_km_h: Input should be less than " \
                                             "or equal to 120 (got 1000)"
    with pytest.raises(ParameterError, match="no-such-scenario: no such file"):
        load("no-such-scenario")
    with pytest.raises(TypeError, match="scenario: expected a file path"):
        load(42)


def test_plot_draws_every_variant(short):
    fig = short.plot("yaw_rate")  # one panel per variant
    assert {"driver_only", "foma_pid"} <= {ax.get_title() for ax in fig.axes}
    assert set(short.figures()) == set(FIGURE_NAMES)
    with pytest.raises(ValueError, match="plot: name must be one of deviations, heading"):
        short.plot("yaw")


def test_linearize_has_the_closed_form_steady_yaw_rate_gain(short):
    """The single-track model's DC gain r/delta against the closed-form understeer-gradient expression
    (:func:`vehicle.steady_cornering`, written separately); both linear: round-off only (rel 1e-9)."""
    import control

    from vehicle.linear import steady_cornering

    res = short.resolved
    lin = short.linearize(tyre_relaxation=False, roll=False)
    gain = control.dcgain(lin)[lin.output_labels.index("yaw_rate_rad_s"),
                               lin.input_labels.index("road_wheel_angle_rad")]
    assert gain == pytest.approx(steady_cornering(res.vehicle, res.speed_m_s).yaw_rate_gain_per_s, rel=1e-9)
    full = short.linearize()  # the vehicle's own features by default
    assert ("roll_angle_rad" in full.state_labels) == res.vehicle.roll.enabled
    assert any(s.endswith("transient_slip_rad") for s in full.state_labels) == res.vehicle.tyre.relaxation_enabled


def test_as_nlsys_is_the_runtime_system_of_the_variant(short):
    from scenarios.runtime.compose import build_closed_loop
    from scenarios.runtime.nlsys import as_nlsys, initial_state

    res = short.resolved
    direct = as_nlsys(build_closed_loop(res, res.variants[1]))
    sys_ = short.as_nlsys("foma_pid")
    assert sys_.input_labels == direct.input_labels and sys_.state_labels == direct.state_labels
    x0 = short.initial_state("foma_pid")
    np.testing.assert_array_equal(x0, initial_state(build_closed_loop(res, res.variants[1])))
    u = np.r_[1.0, 0.0, 200.0, 0.0, 500.0]
    np.testing.assert_array_equal(sys_.dynamics(0.0, x0, u), direct.dynamics(0.0, x0, u))
    with pytest.raises(ValueError, match="variant: must be one of driver_only, foma_pid"):
        short.as_nlsys("foma_lqr")


def test_write_makes_a_run_folder_the_report_reads(short, tmp_path):
    from scenarios.outputs.report import write_report

    folder = short.write(tmp_path / "api_run")
    assert (folder / "summary.json").is_file() and (folder / "traces" / "foma_pid.csv").is_file()
    assert write_report(folder).is_file()


def test_the_example_script_runs(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    proc = subprocess.run([sys.executable, "examples/api_quickstart.py", "--out", str(tmp_path / "ex")], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "ex" / "yaw_rate.png").stat().st_size > 0
    assert (tmp_path / "ex" / "run" / "summary.json").is_file()
    for text in ("peak yaw-rate deviation [deg/s]", "foma_ff at 45 deg azimuth", "steady yaw rate", "as_nlsys: "):
        assert text in proc.stdout, proc.stdout


def test_variants_and_metrics_are_read_from_the_run_not_from_a_list(short):
    """A variant or metric the project adds (another controller, another summary figure) appears as it is."""
    from dataclasses import replace

    from scenarios.apps.run import RunResult

    extra = [replace(v, name="foma_mpc" if v.name == "foma_pid" else v.name,
                     metrics={**v.metrics, "peak_extra_m": 1.5, "extra_note": "text"}) for v in short.run.variants]
    result = ScenarioResult(RunResult(short.resolved, extra, dict(short.run.checks)))
    assert result.variants == ["driver_only", "foma_mpc"] and list(result.traces) == result.variants
    assert result.metrics.loc["foma_mpc", "peak_extra_m"] == 1.5
    assert result.metrics["extra_note"].tolist() == ["text", "text"]
    assert result.metrics["peak_yaw_rate_dev_rad_s"].dtype == float
