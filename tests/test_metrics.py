"""One metric list, :data:`scenarios.runtime.metrics.METRIC_NAMES`: what is computed, tabled and reported.

``compute_metrics`` must return exactly the listed keys (a metric added there and not to the list
would silently miss the sweep table and ``foma tune``); the sweep table has one column per listed
metric and variant; the report labels every one and orders its columns by the list. The modules that
only read the names (run folders, report, sweep) must not load the compiled loop.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scenarios.apps.sweep import load_plan, table_schema
from scenarios.outputs.runfolder import RunData
from scenarios.runtime.columns import COL, N_COLUMNS
from scenarios.runtime.manoeuvres import build_path
from scenarios.runtime.metrics import METRIC_NAMES, SETTLING_HOLD_S, SHOT_METRIC_NAMES, compute_metrics, settling_time_s
from scenarios.runtime.schema import Straight

LIBRARY = Path(__file__).resolve().parent.parent / "scenarios" / "library"
ROOT = Path(__file__).resolve().parent.parent
OFFSET_M = 0.3


def _traces(h: float = 1e-3) -> np.ndarray:
    """2 s along +x at 10 m/s, 0.3 m to the left of the road from 1 s on; a yaw-rate deviation pulse."""
    t = np.arange(2001) * h
    tr = np.zeros((t.size, N_COLUMNS))
    tr[:, COL["x_m"]] = 5.0 + 10.0 * t
    tr[:, COL["y_m"]] = np.where(t >= 1.0, OFFSET_M, 0.0)
    tr[:, COL["yaw_rate_rad_s"]] = 0.02 * np.exp(-(((t - 0.8) / 0.05) ** 2))
    return tr


@pytest.mark.parametrize("road", [None, Straight(kind="straight")], ids=["open_loop", "straight_road"])
def test_compute_metrics_returns_exactly_the_listed_keys(road):
    path = None if road is None else build_path(road, 40.0)
    m = compute_metrics(
        _traces(),
        first_shot_s=0.5,
        lead_s=0.1,
        base_step_s=1e-3,
        foma_period_ticks=5,
        settling_band_rad_s=1e-3,
        path=path,
    )
    assert tuple(m) == METRIC_NAMES  # the same keys in the same (table) order
    assert m["peak_yaw_rate_dev_rad_s"] == pytest.approx(0.02, rel=1e-9)  # the pulse peaks on a tick
    if road is None:
        assert m["peak_path_error_m"] is None and m["path_error_at_end_m"] is None
    else:  # the road is the x axis: the path error is the offset (to round-off)
        assert m["peak_path_error_m"] == pytest.approx(OFFSET_M, abs=1e-12)
        assert m["path_error_at_end_m"] == pytest.approx(OFFSET_M, abs=1e-12)


def test_the_sweep_table_has_one_column_per_metric_and_variant(tmp_path):
    doc = {
        "schema_version": 1,
        "name": "columns",
        "base": str(LIBRARY / "broadside_105mm_8x8.yaml"),
        "overrides": {"variants": ["driver_only", "foma_pid"]},
        "parameters": [{"path": "turret.azimuth_deg", "values": [90]}],
    }
    path = tmp_path / "sweep.yaml"
    path.write_text(json.dumps(doc), encoding="utf-8")
    names = table_schema(load_plan(path)).names
    for v in ("driver_only", "foma_pid"):
        assert [n.removeprefix(f"{v}.") for n in names if n.startswith(f"{v}.")] == [
            *METRIC_NAMES,
            "wall_time_s",
            "corrections_within_limits",
        ]


def test_the_report_labels_every_metric_and_orders_by_the_list():
    from scenarios.outputs.metric_legend import has_entry
    from scenarios.outputs.report import metrics_table

    assert all(has_entry(m) for m in METRIC_NAMES)
    shuffled = {k: 1.0 for k in reversed(METRIC_NAMES)} | {"an_extra_metric": 2.0}
    run = RunData(summary={}, traces={"driver_only": {}}, metrics={"driver_only": shuffled})
    names, _, computed = metrics_table(run)
    assert names == [*METRIC_NAMES, "an_extra_metric"] and not computed


def test_reading_the_names_does_not_load_the_loop():
    code = (
        "import sys, scenarios.outputs.runfolder, scenarios.outputs.report, scenarios.apps.sweep, "
        "scenarios.runtime.metrics; "
        "print('scenarios.runtime.loop' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out.stderr


H_S = 1e-3


def test_settling_time_of_an_exponential_decay_is_where_it_enters_the_band():
    """A e^(-t/tau) enters the band b at t* = tau ln(A/b) = 0.4605 s (0.517 of a sample past 460 ms, so
    round-off cannot move the last sample outside the band): the first sample inside is 461."""
    tau, band = 0.2, 0.1
    t = np.arange(2001) * H_S
    settle = settling_time_s(np.exp(-t / tau), band, H_S)
    assert settle == pytest.approx(0.461, abs=1e-12)
    assert tau * np.log(1.0 / band) < settle <= tau * np.log(1.0 / band) + H_S


def test_not_settled_when_outside_the_band_at_the_end_or_inside_it_too_briefly():
    t = np.arange(2001) * H_S
    assert settling_time_s(np.sin(2 * np.pi * t), 0.1, H_S) is None  # still swinging at the end
    short = np.exp(-t[:862] / 0.2)  # inside from 0.461 s to 0.861 s: 0.4 s < SETTLING_HOLD_S
    assert settling_time_s(short, 0.1, H_S) is None
    assert settling_time_s(np.zeros(2001), 0.1, H_S) == 0.0  # never leaves the band


def test_the_hold_counts_samples_exactly():
    hold = round(SETTLING_HOLD_S / H_S)
    assert settling_time_s(np.r_[np.ones(10), np.zeros(hold + 1)], 0.5, H_S) == pytest.approx(0.01, abs=1e-15)
    assert settling_time_s(np.r_[np.ones(10), np.zeros(hold)], 0.5, H_S) is None


def test_compute_metrics_reports_none_when_the_run_ends_before_settling():
    tr = _traces()
    tr[:, COL["yaw_rate_rad_s"]] = np.where(np.arange(len(tr)) * H_S >= 0.5, 0.02, 0.0)  # a step that stays
    m = compute_metrics(tr, first_shot_s=0.5, lead_s=0.1, base_step_s=H_S, foma_period_ticks=5,
                        settling_band_rad_s=1e-3, path=None)
    assert m["yaw_rate_settling_time_s"] is None
    m = compute_metrics(_traces(), first_shot_s=0.5, lead_s=0.1, base_step_s=H_S, foma_period_ticks=5,
                        settling_band_rad_s=1e-3, path=None)
    leaves = 0.8 + 0.05 * np.sqrt(np.log(0.02 / 1e-3)) - 0.5  # the pulse falls below the band 0.3866 s after the shot
    assert leaves < m["yaw_rate_settling_time_s"] <= leaves + H_S


def test_shot_induced_metrics_are_the_run_minus_its_shot_free_twin():
    """A twin that stays on the road and has no yaw-rate pulse: the shot's share is the whole offset and
    pulse; a twin equal to the run: zero; without a twin: None."""
    path = build_path(Straight(kind="straight"), 40.0)
    run = _traces()
    twin = _traces()
    twin[:, COL["y_m"]] = 0.0
    twin[:, COL["yaw_rate_rad_s"]] = 0.0
    twin[:, COL["heading_rad"]] = -0.01
    args = dict(first_shot_s=0.5, lead_s=0.1, base_step_s=1e-3, foma_period_ticks=5, settling_band_rad_s=1e-3,
                path=path)
    m = compute_metrics(run, shot_free_traces=twin, **args)
    assert m["shot_peak_path_error_m"] == pytest.approx(OFFSET_M, abs=1e-12)
    assert m["shot_path_error_at_end_m"] == pytest.approx(OFFSET_M, abs=1e-12)
    assert m["shot_peak_yaw_rate_change_rad_s"] == pytest.approx(0.02, rel=1e-9)
    assert m["shot_peak_heading_change_rad"] == pytest.approx(0.01, abs=1e-12)
    same = compute_metrics(run, shot_free_traces=run.copy(), **args)
    assert all(same[k] == 0.0 for k in SHOT_METRIC_NAMES)
    assert all(compute_metrics(run, **args)[k] is None for k in SHOT_METRIC_NAMES)
