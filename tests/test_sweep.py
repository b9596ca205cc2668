"""Sweeps: expansion (grid, seeded LHS and random), dotted paths, bad files, resume.

The runs are the flagship shortened to 0.5 s (shot at 0.2 s) with the driver-only variant, so
each costs tens of milliseconds; the sweep machinery, not the physics, is under test here.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from scenarios.apps.cli import main
from scenarios.apps.sweep import RESULTS_FILE, Sweep, load_plan, run_sweep, sample_points, set_path
from scenarios.core.parameters import ParameterError

LIBRARY = Path(__file__).resolve().parent.parent / "scenarios" / "library"
SHORT = {"duration_s": 0.5, "firing.events.0.time_s": 0.2, "variants": ["driver_only"]}


def write_sweep(tmp_path: Path, parameters, sampling=None, overrides=None, name="s.yaml", **extra) -> Path:
    doc = {
        "schema_version": 1,
        "name": "test_sweep",
        "base": str(LIBRARY / "broadside_105mm_8x8.yaml"),
        "overrides": dict(SHORT if overrides is None else overrides),
        "parameters": parameters,
        **extra,
    }
    if sampling is not None:
        doc["sampling"] = sampling
    path = tmp_path / name
    path.write_text(json.dumps(doc), encoding="utf-8")  # JSON is YAML
    return path


def test_grid_expansion_order_and_stable_ids(tmp_path):
    path = write_sweep(
        tmp_path,
        [
            {"path": "turret.azimuth_deg", "values": [0, 90, 180]},
            {"path": "road.friction_scale", "linspace": {"start": 0.5, "stop": 1.0, "num": 2}},
        ],
    )
    plan = load_plan(path)
    got = [(r.inputs["turret.azimuth_deg"], r.inputs["road.friction_scale"]) for r in plan.runs]
    assert got == [(0, 0.5), (0, 1.0), (90, 0.5), (90, 1.0), (180, 0.5), (180, 1.0)]  # first slowest
    assert plan.runs[3].scenario["turret"]["azimuth_deg"] == 90
    assert plan.runs[3].scenario["road"]["friction_scale"] == 1.0
    assert plan.runs[3].scenario["duration_s"] == 0.5
    ids = [r.run_id for r in plan.runs]
    assert len(set(ids)) == len(ids)
    assert ids == [r.run_id for r in load_plan(path).runs]  # same inputs, same ids


@pytest.mark.parametrize("method", ["lhs", "random"])
def test_sampling_reproducible_from_seed(tmp_path, method):
    params = [
        {"path": "speed_km_h", "low": 20.0, "high": 70.0},
        {"path": "turret.azimuth_deg", "values": [0, 45, 90, 135]},
        {"path": "firing.events.0.rounds", "low": 1, "high": 3, "integer": True},
    ]
    a = load_plan(write_sweep(tmp_path, params, {"method": method, "samples": 16, "seed": 7}, name="a.yaml"))
    b = load_plan(write_sweep(tmp_path, params, {"method": method, "samples": 16, "seed": 7}, name="b.yaml"))
    c = load_plan(write_sweep(tmp_path, params, {"method": method, "samples": 16, "seed": 8}, name="c.yaml"))
    assert [r.inputs for r in a.runs] == [r.inputs for r in b.runs]
    assert [r.inputs for r in a.runs] != [r.inputs for r in c.runs]
    speeds = np.array([r.inputs["speed_km_h"] for r in a.runs])
    assert np.all((speeds >= 20) & (speeds <= 70))
    assert {r.inputs["turret.azimuth_deg"] for r in a.runs} <= {0, 45, 90, 135}
    assert {r.inputs["firing.events.0.rounds"] for r in a.runs} <= {1, 2, 3}
    assert all(isinstance(r.scenario["firing"]["events"][0]["rounds"], int) for r in a.runs)


def test_lhs_is_stratified():
    sweep = Sweep.model_validate(
        {
            "schema_version": 1,
            "name": "x",
            "base": "b",
            "parameters": [{"path": "speed_km_h", "low": 0.0, "high": 1.0}, {"path": "seed", "low": 0.0, "high": 1.0}],
            "sampling": {"method": "lhs", "samples": 10, "seed": 3},
        }
    )
    pts = np.array(sample_points(sweep))
    for j in range(2):  # a Latin hypercube: exactly one point in each of the 10 strata of every axis
        assert sorted(np.floor(pts[:, j] * 10).astype(int).tolist()) == list(range(10))


def test_set_path_lists_and_new_sections():
    data = {"firing": {"events": [{"time_s": 2.0}]}, "controllers": {"preset": "default"}}
    set_path(data, "firing.events.0.time_s", 1.0, "w")
    set_path(data, "controllers.overrides.pid.heading_gain", 2.0, "w")
    assert data["firing"]["events"][0]["time_s"] == 1.0
    assert data["controllers"]["overrides"] == {"pid.heading_gain": 2.0}  # one dotted key below overrides
    with pytest.raises(ParameterError, match="index 3 out of range"):
        set_path(data, "firing.events.3.time_s", 1.0, "w")
    with pytest.raises(ParameterError, match="is a value"):
        set_path(data, "controllers.preset.x", 1.0, "w")


@pytest.mark.parametrize(
    "doc_change, expected",
    [
        ({"parameterz": []}, "parameterz: unknown key (did you mean 'parameters'?)"),
        ({"parameters": [{"path": "speed_km_h", "low": 1.0, "high": 2.0}]}, "grid sampling needs values or linspace"),
        (
            {"parameters": [{"path": "turret.azimuth_deg", "values": [0, 400]}]},
            "run 1 (turret.azimuth_deg=400): broadside_105mm_8x8.yaml: turret.fixed.azimuth_deg: "
            "Input should be less than or equal to 360",
        ),
        (
            {"parameters": [{"path": "turret.azimuth_dg", "values": [0]}]},
            "azimuth_dg: unknown key (did you mean 'azimuth_deg'?)",
        ),
        (
            {"parameters": [{"path": "speed_km_h", "values": [30]}], "sampling": {"method": "lhs", "samples": 4}},
            "lhs sampling needs samples and seed",
        ),
        ({"base": "no_such_scenario"}, "base: no scenario file 'no_such_scenario'"),
        (
            {"parameters": [{"path": "firing.events.0.time_s", "values": [0.2005]}]},
            "firing.events.0.time_s: 0.2005 s is not a whole multiple of base_step_s",
        ),
    ],
)
def test_bad_sweep_files_exit_2_with_one_line(tmp_path, capsys, doc_change, expected):
    doc = {
        "schema_version": 1,
        "name": "bad",
        "base": str(LIBRARY / "broadside_105mm_8x8.yaml"),
        "overrides": SHORT,
        "parameters": [{"path": "speed_km_h", "values": [30]}],
        **doc_change,
    }
    path = tmp_path / "bad.yaml"
    path.write_text(json.dumps(doc), encoding="utf-8")
    out = tmp_path / "out"
    rc = main(["sweep", str(path), "--out", str(out), "--workers", "0"])
    err = capsys.readouterr().err
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("foma sweep: error: "), err
    assert expected in lines[0]
    assert "Traceback" not in err
    assert not out.exists()


def _metric_table(path: Path):
    t = pq.read_table(path)
    keep = [c for c in t.column_names if not c.endswith("wall_time_s") and c != "source_digest"]
    return t.select(keep).to_pylist()


class Interrupt(KeyboardInterrupt):
    pass


def test_resume_after_interruption(tmp_path):
    path = write_sweep(tmp_path, [{"path": "turret.azimuth_deg", "values": [0, 60, 120, 180, 240, 300]}])
    plan = load_plan(path)
    out = tmp_path / "out"
    seen = []

    def stop_after_three(result):
        seen.append(result["run_id"])
        if len(seen) == 3:
            raise Interrupt  # as Ctrl-C after the third finished run

    with pytest.raises(Interrupt):
        run_sweep(plan, out, workers=0, chunk_rows=2, on_result=stop_after_three, figures=False)
    table = pq.read_table(out / RESULTS_FILE)  # consistent: complete rows of finished runs only
    assert table.num_rows == 3
    assert table.column("run_id").to_pylist() == [r.run_id for r in plan.runs[:3]]
    assert table.column("driver_only.peak_heading_dev_rad").null_count == 0
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]

    resumed = run_sweep(plan, out, workers=0, figures=False)
    assert (resumed.computed, resumed.skipped, resumed.failed) == (3, 3, 0)
    again = run_sweep(plan, out, workers=0, figures=False)
    assert again.computed == 0 and again.skipped == 6

    fresh = tmp_path / "fresh"
    run_sweep(plan, fresh, workers=0, figures=False)
    assert _metric_table(out / RESULTS_FILE) == _metric_table(fresh / RESULTS_FILE)


def test_foreign_table_is_refused(tmp_path):
    a = load_plan(write_sweep(tmp_path, [{"path": "turret.azimuth_deg", "values": [0]}], name="a.yaml"))
    b = load_plan(write_sweep(tmp_path, [{"path": "turret.azimuth_deg", "values": [90]}], name="b.yaml"))
    run_sweep(a, tmp_path / "out", workers=0, figures=False)
    with pytest.raises(ParameterError, match="not in this sweep"):
        run_sweep(b, tmp_path / "out", workers=0, figures=False)


def test_cli_sweep_writes_table_and_polar_figure(tmp_path, capsys):
    path = write_sweep(
        tmp_path,
        [{"path": "turret.azimuth_deg", "values": [0, 90, 180, 270]}, {"path": "speed_km_h", "values": [30, 50]}],
        overrides={**SHORT, "variants": ["driver_only", "foma_pid"]},
    )
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "0"]) == 0
    table = pq.read_table(out / RESULTS_FILE)
    assert table.num_rows == 8
    for col in (
        "run_id",
        "turret.azimuth_deg",
        "speed_km_h",
        "error",
        "driver_only.peak_heading_dev_rad",
        "foma_pid.peak_heading_dev_rad",
        "foma_pid.lateral_dev_at_end_m",
    ):
        assert col in table.column_names
    heading = np.array(table.column("driver_only.peak_heading_dev_rad").to_pylist())
    az = np.array(table.column("turret.azimuth_deg").to_pylist())
    # the broadside shots (90, 270 deg) yaw the hull far more than the shots along the hull axis
    assert heading[az == 90].min() > 10 * heading[az == 0].max()
    assert (out / "figures" / "heading_dev_polar.png").stat().st_size > 1000
    assert (out / "figures" / "metrics_over_speed_km_h.png").is_file()
    printed = capsys.readouterr().out
    assert "8 run(s) computed" in printed
    # reductions over the broadside runs only: the shots along the hull axis are no baseline for a ratio
    reductions = json.loads((out / "reductions.json").read_text())["metrics"]["peak_heading_dev_rad"]
    assert reductions["runs_with_effect"] == 4 and "reduction against driver_only over 8 run(s)" in printed
    assert (out / "figures" / "reductions.png").is_file()


def test_bundled_example_expands():
    plan = load_plan(LIBRARY / "sweeps" / "azimuth_sweep.yaml")
    assert len(plan.runs) == 24 and plan.variants == ("driver_only", "foma_ff")


def test_metrics_over_plots_the_road_path_error_where_runs_have_one():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from scenarios.apps.sweep import _metrics_over

    rows = [{"speed_km_h": v, "a.peak_heading_dev_rad": 0.01, "a.shot_peak_path_error_m": 0.1 * v,
             "a.lateral_dev_at_end_m": 0.2} for v in (30, 50)]
    fig = _metrics_over(plt, rows, "speed_km_h", ["a"])
    assert fig.axes[1].get_ylabel() == "shot-induced peak road-path error (m)"
    np.testing.assert_allclose(fig.axes[1].lines[0].get_ydata(), [3.0, 5.0])
    plt.close(fig)
    open_loop = [{**r, "a.shot_peak_path_error_m": None} for r in rows]  # no road path: the intended motion
    fig = _metrics_over(plt, open_loop, "speed_km_h", ["a"])
    assert fig.axes[1].get_ylabel().startswith("lateral deviation from the intended motion")
    plt.close(fig)
