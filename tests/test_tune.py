"""``foma tune``: cost formula, bounded seeded optimisers, bad input, the written preset.

The optimiser tests use analytic costs (no simulation). The end-to-end test tunes the flagship's PID
over two 1 s cases (shot at 0.2 s) with five cost evaluations in this process, then runs a scenario
that names the written preset: the machinery, not the quality of the optimum, is under test here.
The same tuning on a Dask ``LocalCluster`` (the ``dask_cluster`` fixture, ``conftest.py``) must
write the same preset and history.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from foma_control.params import load_foma_preset, with_overrides
from scenarios.apps.cli import EXIT_BAD_INPUT, main
from scenarios.apps.sweep import TuneCost, run_id_of
from scenarios.apps.tune import (
    FAILED_CASE_COST,
    CaseRunner,
    Knob,
    case_cost,
    case_scenario,
    dump_preset,
    load_problem,
    optimise,
    preset_document,
    report_path,
)
from scenarios.core.parameters import load_sourced_yaml
from scenarios.runtime.columns import COL, N_COLUMNS
from scenarios.runtime.metrics import compute_metrics

LIBRARY = Path(__file__).resolve().parent.parent / "scenarios" / "library"
FLAGSHIP = LIBRARY / "broadside_105mm_8x8.yaml"
SHORT = {"duration_s": 1.0, "firing.events.0.time_s": 0.2}


def write_sweep(tmp_path: Path, tune: dict | None, name: str = "tune.yaml", azimuths=(90, 60)) -> Path:
    doc = {"schema_version": 1, "name": "tiny_tune", "base": str(FLAGSHIP), "overrides": dict(SHORT),
           "parameters": [{"path": "turret.azimuth_deg", "values": list(azimuths)}]}
    if tune is not None:
        doc["tune"] = tune
    path = tmp_path / name
    path.write_text(json.dumps(doc), encoding="utf-8")  # JSON is YAML
    return path


# ------------------------------------------------------------------------------------ cost

def _trace(heading_peak: float, lateral_peak: float, correction_peak: float, h: float = 1e-3) -> np.ndarray:
    """2 s of traces: triangular heading/lateral deviations peaking at 1 s, a correction ramp of 1 s."""
    n = 2000
    t = np.arange(n + 1) * h
    tr = np.zeros((n + 1, N_COLUMNS))
    tri = np.clip(1.0 - np.abs(t - 1.0) / 0.5, 0.0, None)
    tr[:, COL["heading_dev_rad"]] = heading_peak * tri
    tr[:, COL["lateral_dev_m"]] = -lateral_peak * tri  # the metrics take magnitudes
    tr[:, COL["foma_correction_rad"]] = correction_peak * np.clip(t - 0.5, 0.0, 1.0)  # rate = peak / 1 s
    tr[100, COL["heading_dev_rad"]] = 10 * heading_peak  # at 0.1 s, before the window (0.3 s): not counted
    return tr


def _metrics(tr: np.ndarray) -> dict:
    return compute_metrics(tr, first_shot_s=0.5, lead_s=0.2, base_step_s=1e-3, foma_period_ticks=5,
                           settling_band_rad_s=1e-3, path=None)


def test_case_cost_is_the_stated_formula_on_a_known_trace():
    tuned = _metrics(_trace(heading_peak=0.01, lateral_peak=0.2, correction_peak=0.035))
    base = _metrics(_trace(heading_peak=0.02, lateral_peak=0.5, correction_peak=0.0))
    w = TuneCost(heading=2.0, lateral=0.5, yaw_rate=0.0, road_path=0.0, correction=0.3, correction_rate=0.1)
    j, terms = case_cost(tuned, base, angle_limit_rad=0.07, rate_limit_rad_s=0.35, weights=w)
    # by hand: 2 * 0.01/0.02 + 0.5 * 0.2/0.5 + 0.3 * 0.035/0.07 + 0.1 * (0.035 rad/s)/0.35
    assert terms == pytest.approx({"heading": 1.0, "lateral": 0.2, "yaw_rate": 0.0, "road_path": 0.0,
                                   "correction": 0.15, "correction_rate": 0.01}, rel=1e-9)
    assert j == pytest.approx(1.36, rel=1e-9)
    # the yaw-rate and road-path terms: the tuned variant's metric over driver_only's, times the weight
    tuned_r = {**tuned, "peak_yaw_rate_dev_rad_s": 0.03, "peak_path_error_m": 0.1}
    base_r = {**base, "peak_yaw_rate_dev_rad_s": 0.04, "peak_path_error_m": 0.4}
    w2 = TuneCost(heading=2.0, lateral=0.5, yaw_rate=2.0, road_path=4.0, correction=0.3, correction_rate=0.1)
    j2, terms2 = case_cost(tuned_r, base_r, 0.07, 0.35, w2)
    assert terms2["yaw_rate"] == pytest.approx(2.0 * 0.75, rel=1e-12)
    assert terms2["road_path"] == pytest.approx(4.0 * 0.25, rel=1e-12)
    assert j2 == pytest.approx(1.36 + 1.5 + 1.0, rel=1e-9)
    # a weighted term without its metric (no road path) fails the case
    assert case_cost({**tuned_r, "peak_path_error_m": None}, base_r, 0.07, 0.35, w2)[0] == FAILED_CASE_COST
    assert case_cost({**tuned, "peak_heading_dev_rad": float("nan")}, base, 0.07, 0.35, w)[0] == FAILED_CASE_COST
    assert case_cost({**tuned, "peak_lateral_dev_m": None}, base, 0.07, 0.35, w)[0] == FAILED_CASE_COST


# ------------------------------------------------------------------------------ optimiser

KNOBS = (Knob("a", 0.1, 10.0, 1.0, log=True), Knob("b", -1.0, 2.0, 0.0, log=False))


def _outside_cost(v):
    """Minimum outside the box, beyond a.high and below b.low: the optimum is the corner (10, -1)."""
    return -math.log(v[0]) + (v[1] + 5.0) ** 2


@pytest.mark.parametrize("method", ["nelder-mead", "powell", "differential-evolution"])
def test_bounds_respected_and_the_bound_is_found(method):
    opt = optimise(_outside_cost, KNOBS, method, maxiter=200, max_evaluations=400, seed=1)
    for h in opt.history:
        assert 0.1 <= h["values"]["a"] <= 10.0 and -1.0 <= h["values"]["b"] <= 2.0
    assert opt.history[0]["values"] == {"a": 1.0, "b": 0.0}  # the start first
    tol = 0.2 if method == "differential-evolution" else 0.02  # DE stops on its population's spread, no polish
    assert opt.values[0] == pytest.approx(10.0, rel=tol) and opt.values[1] == pytest.approx(-1.0, abs=tol)
    assert opt.cost == min(h["cost"] for h in opt.history) < opt.history[0]["cost"]


@pytest.mark.parametrize("method", ["nelder-mead", "differential-evolution"])
def test_deterministic_for_a_seed(method):
    def bowl(v):
        return (math.log10(v[0]) - 0.3) ** 2 + (v[1] - 0.7) ** 2

    a = optimise(bowl, KNOBS, method, maxiter=20, max_evaluations=60, seed=3)
    b = optimise(bowl, KNOBS, method, maxiter=20, max_evaluations=60, seed=3)
    assert a.history == b.history and a.values == b.values
    if method == "differential-evolution":
        c = optimise(bowl, KNOBS, method, maxiter=20, max_evaluations=60, seed=4)
        assert c.history != a.history


def test_evaluation_budget_and_rounding():
    calls = []
    opt = optimise(lambda v: calls.append(v) or _outside_cost(v), KNOBS, "nelder-mead", maxiter=1000,
                   max_evaluations=5, seed=0)
    assert len(opt.history) == len(calls) == 5 and "budget" in opt.stop
    assert len(set(calls)) == 5  # a repeated candidate is looked up, not re-run
    for v in calls[1:]:
        assert all(float(f"{x:.6g}") == x for x in v)  # what is evaluated is what a preset would hold


# ------------------------------------------------------------------------------ bad input

def _run_bad(capsys, argv: list[str]) -> str:
    status = main(argv)
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip() and not x.startswith("  evaluation")]
    assert status == EXIT_BAD_INPUT, err
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("tune, argv, expected", [
    ({"variant": "foma_pid", "parameters": [{"path": "pid.heading_gainn", "low": 0.5, "high": 2.0}]}, [],
     ["tune.parameters.0.path", "pid.heading_gainn", "unknown field", "heading_gain"]),
    ({"variant": "foma_pid", "parameters": [{"path": "pid.heading_gain", "low": 2.0, "high": 0.5}]}, [],
     ["tune.parameters.0", "high must be greater than low"]),
    ({"variant": "foma_pid", "parameters": [{"path": "pid.heading_gain", "low": -1.0, "high": 2.0}]}, [],
     ["tune.parameters.0.low", "pid.heading_gain", "greater than or equal to 0"]),
    ({"variant": "foma_pid", "parameters": [{"path": "pid.heading_gain", "low": 2.0, "high": 4.0}]}, [],
     ["tune.parameters.0.initial", "1.2", "outside"]),
    ({"variant": "foma_pid", "parameters": [{"path": "lqr.max_heading_rad", "low": 1e-3, "high": 1e-2}]}, [],
     ["tune.parameters.0.path", "not a design knob of variant foma_pid", "pid.*"]),
    ({"variant": "foma_ff", "parameters": [{"path": "feedforward.lead_s", "low": 0.5, "high": 1.5}]}, [],
     ["tune.parameters.0.path", "feedforward.lead_s", "not a design knob"]),
    ({"variant": "foma_pdi"}, [], ["tune.variant", "unknown variant 'foma_pdi'", "did you mean 'foma_pid'"]),
    (None, ["--variant", "foma_lqrr"], ["--variant", "unknown variant 'foma_lqrr'"]),
    (None, [], ["tune.variant", "required"]),
    ({"variant": "driver_only"}, [], ["tune.variant", "nothing to tune"]),
    ({"variant": "foma_pid", "methd": "powell"}, [], ["tune.methd", "unknown key", "method"]),
    ({"variant": "foma_pid"}, ["--maxiter", "0"], ["--maxiter", "greater than or equal to 1"]),
    ({"variant": "foma_pid"}, ["--scheduler", "tcp://127.0.0.1:8786"], ["--scheduler", "only with --executor dask"]),
    ({"variant": "foma_pid"}, ["--executor", "dask", "--scheduler", "nonsense://x"],
     ["--scheduler nonsense://x", "cannot connect", "unknown address scheme"]),
])
def test_bad_input_is_one_line_naming_the_field(tmp_path, capsys, tune, argv, expected):
    out = tmp_path / "tuned.yaml"
    line = _run_bad(capsys, ["tune", str(write_sweep(tmp_path, tune)), "--out", str(out), "--workers", "0", *argv])
    for text in expected:
        assert text in line, line
    assert list(tmp_path.iterdir()) == [tmp_path / "tune.yaml"]  # nothing written, not even a temporary file


def test_out_must_be_a_preset_file_name(tmp_path, capsys):
    line = _run_bad(capsys, ["tune", str(write_sweep(tmp_path, {"variant": "foma_pid"})), "--out",
                             str(tmp_path / "tuned.json")])
    assert line.startswith("foma tune: error: --out:") and ".yaml" in line


def test_out_that_cannot_be_written_is_refused_before_tuning(tmp_path, capsys):
    (tmp_path / "taken.yaml").mkdir()
    line = _run_bad(capsys, ["tune", str(write_sweep(tmp_path, {"variant": "foma_pid"})), "--out",
                             str(tmp_path / "taken.yaml"), "--workers", "0"])
    assert line.startswith("foma tune: error: --out ") and "is a folder; expected a file name" in line


def test_every_case_needs_the_same_controllers(tmp_path, capsys):
    path = write_sweep(tmp_path, {"variant": "foma_pid"})
    doc = json.loads(path.read_text())
    doc["parameters"] = [{"path": "controllers.preset", "values": ["default", "other.yaml"]}]
    path.write_text(json.dumps(doc))
    line = _run_bad(capsys, ["tune", str(path), "--out", str(tmp_path / "t.yaml"), "--workers", "0"])
    assert "same controller preset and overrides" in line


# ------------------------------------------------------------------------------ the preset

def test_preset_round_trip(tmp_path):
    problem = load_problem(str(write_sweep(tmp_path, {"variant": "foma_lqr"})))
    group = "lqr_feedback_only"  # foma_lqr's weights on the SIL actuator
    assert [k.path for k in problem.knobs] == [f"{group}.max_yaw_rate_rad_s", f"{group}.max_heading_rad",
                                               f"{group}.max_lateral_m"]
    assert [(k.low, k.high, k.log) for k in problem.knobs][1] == (0.001 / 4, 0.001 * 4, True)
    tuned = {f"{group}.max_heading_rad": 0.00456789, f"{group}.max_lateral_m": 0.0712345}
    path = tmp_path / "p.yaml"
    path.write_text(dump_preset(preset_document(problem, tuned, "tuned by test", "a test preset")), encoding="utf-8")
    params, sources = load_sourced_yaml(path, type(problem.foma))
    initial, initial_sources = load_foma_preset("default")
    assert params == with_overrides(initial, tuned, "expected")
    assert sources.keys() == initial_sources.keys()
    for key, source in sources.items():
        assert source == (f"tuned by test; started from {_get(initial, key)!r}" if key in tuned
                          else initial_sources[key])


def _get(params, dotted: str):
    node = params.model_dump()
    for part in dotted.split("."):
        node = node[part]
    return node


def test_run_id_follows_the_bytes_of_a_named_preset_file(tmp_path):
    preset = tmp_path / "mine.yaml"
    preset.write_text("a: 1\n", encoding="utf-8")
    scenario = {"controllers": {"preset": "mine.yaml", "overrides": {}}, "driver": {"preset": "default"}}
    first = run_id_of(scenario, tmp_path / "scenario.yaml")
    preset.write_text("a: 2\n", encoding="utf-8")
    assert run_id_of(scenario, tmp_path / "scenario.yaml") != first


def test_a_missing_preset_file_is_named(tmp_path, capsys):
    data = yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))
    data["controllers"] = {"preset": "nowhere.yaml"}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    line = _run_bad(capsys, ["check", str(path)])
    assert "foma preset 'nowhere.yaml': no such file" in line and str(tmp_path) in line


def test_the_bundled_example_is_a_valid_tuning():
    problem = load_problem("pid_tune")
    assert problem.variant == "foma_pid" and len(problem.plan.runs) == 4
    assert [k.initial for k in problem.knobs] == [0.25, 1.2, 0.02, 0.005]
    assert problem.knobs[1].high == 4.8  # the file's bounds, not the defaults
    other = load_problem("pid_tune", variant="foma_ff", method="powell")  # its defaults, not the file's pid knobs
    assert [k.path for k in other.knobs] == ["feedforward.yaw_rate_scale_rad_s", "feedforward.heading_scale_rad",
                                             "feedforward.lateral_scale_m"]
    assert other.section.method == "powell" and other.section.max_evaluations == 40


def test_pool_and_in_process_give_the_same_cases_in_order(tmp_path):
    problem = load_problem(str(write_sweep(tmp_path, {"variant": "foma_pid"})))
    cases = [case_scenario({**r.scenario, "duration_s": 0.5}, "foma_pid", {"pid.heading_gain": g})
             for r, g in zip(problem.plan.runs, (1.0, 2.0), strict=True)]
    with CaseRunner(problem.plan, 0) as inline, CaseRunner(problem.plan, 2) as pool:
        assert pool.run(cases[::-1], "foma_pid") == inline.run(cases[::-1], "foma_pid")
    assert inline.run(cases, "foma_pid")[0] != inline.run(cases, "foma_pid")[1]


# ---------------------------------------------------------------------------- end to end

@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    """Tune the PID's yaw-rate and heading gains over two 1 s cases, 5 evaluations, in this process."""
    tmp = tmp_path_factory.mktemp("tune")
    sweep = write_sweep(tmp, {"variant": "foma_pid", "max_evaluations": 5, "parameters": [
        {"path": "pid.yaw_rate_gain_s", "low": 0.05, "high": 1.0},
        {"path": "pid.heading_gain", "low": 0.3, "high": 4.0}]})
    out = tmp / "presets" / "tuned_pid.yaml"
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["tune", str(sweep), "--out", str(out), "--workers", "0"]) == 0
    return tmp, out, json.loads(report_path(out).read_text(encoding="utf-8")), printed.getvalue()


def test_tune_writes_a_preset_a_scenario_can_name(tuned):
    tmp, out, report, _ = tuned
    from scenarios.apps.run import run_resolved
    from scenarios.runtime.resolve import load_resolved

    assert report["evaluations"] == 5 and len(report["history"]) == 5 and len(report["cases"]) == 2
    assert report["cost_tuned"] <= report["cost_initial"]
    assert report["cost_initial"] == pytest.approx(np.mean([c["initial"]["cost"] for c in report["cases"]]), rel=1e-12)
    for p in report["parameters"]:
        assert p["low"] <= p["tuned"] <= p["high"]
    params, sources = load_foma_preset(str(out))
    assert params.pid.yaw_rate_gain_s == report["tuned"]["pid.yaw_rate_gain_s"]
    assert params.pid.heading_gain == report["tuned"]["pid.heading_gain"]
    assert sources["pid.heading_gain"].startswith("tuned by foma tune over tiny_tune")
    assert sources["pid.lateral_gain_rad_per_m"] == load_foma_preset("default")[1]["pid.lateral_gain_rad_per_m"]

    data = yaml.safe_load(FLAGSHIP.read_text(encoding="utf-8"))
    data.update(duration_s=1.0, variants=["driver_only", "foma_pid"], controllers={"preset": "presets/tuned_pid.yaml"})
    data["firing"]["events"][0]["time_s"] = 0.2
    scenario = tmp / "uses_tuned.yaml"
    scenario.write_text(yaml.safe_dump(data), encoding="utf-8")
    assert main(["check", str(scenario)]) == 0
    run = run_resolved(load_resolved(scenario)).by_name()
    w = TuneCost(**report["weights"])
    j, _ = case_cost(run["foma_pid"].metrics, run["driver_only"].metrics, params.limits.angle_rad,
                     params.limits.rate_rad_s, w)
    # the scenario run reproduces the tuned case (same code, inputs and seed: to round-off)
    assert j == pytest.approx(report["cases"][0]["tuned"]["cost"], rel=1e-9)


def test_dask_executor_gives_the_same_preset_and_history(tuned, dask_cluster):
    tmp, out, report, _ = tuned
    dask_out = tmp / "dask" / out.name
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["tune", report["sweep_file"], "--out", str(dask_out), "--executor", "dask",
                     "--scheduler", dask_cluster.scheduler_address]) == 0
    # every case ran on the cluster: the baseline and each evaluation, once per case
    runs = dask_cluster.scheduler.task_prefixes["run_task"].state_counts["memory"]
    assert runs == len(report["cases"]) * (1 + report["evaluations"])
    dask_report = json.loads(report_path(dask_out).read_text(encoding="utf-8"))
    assert dask_report["history"] == report["history"]
    assert dask_report["cases"] == report["cases"]
    assert dask_report["tuned"] == report["tuned"] and dask_report["stop"] == report["stop"]
    if dask_report["date"] == report["date"]:  # the preset's sources name the day
        assert dask_out.read_text(encoding="utf-8") == out.read_text(encoding="utf-8")
    assert load_foma_preset(str(dask_out))[0] == load_foma_preset(str(out))[0]


def test_tune_prints_the_cost_per_case(tuned):
    _, _, report, printed = tuned
    rows = [line.split() for line in printed.splitlines()]
    table = {r[0]: r for r in rows if r and r[0] in ("0", "1", "mean")}
    assert float(table["0"][2]) == pytest.approx(report["cases"][0]["initial"]["cost"], abs=1e-4)
    assert float(table["1"][3]) == pytest.approx(report["cases"][1]["tuned"]["cost"], abs=1e-4)
    assert float(table["mean"][1]) == pytest.approx(report["cost_initial"], abs=1e-4)
    assert float(table["mean"][2]) == pytest.approx(report["cost_tuned"], abs=1e-4)
