"""``foma bench --smoke`` runs and its JSON has the documented fields (not a timing test)."""

from __future__ import annotations

import json
import math

from scenarios.apps.cli import main


def test_bench_smoke_json(tmp_path, capsys):
    target = tmp_path / "bench.json"
    assert main(["bench", "--smoke", "--json", str(target), "--workers", "1"]) == 0
    b = json.loads(target.read_text(encoding="utf-8"))
    assert b["smoke"] is True and b["scenario"]["duration_s"] == 1.0
    assert set(b["variants"]) == {"driver_only", "foma_pid", "foma_lqr", "foma_ff", "foma_mpc", "ideal_actuator"}
    for v in b["variants"].values():
        assert v["wall_time_s"] > 0 and math.isfinite(v["real_time_factor"]) and v["build_s"] >= 0
        assert v["ticks"] == 1000
    assert b["compile"]["first_call_in_process_s"] >= 0
    for r in b["radau_reference"]["variants"].values():
        for key in ("wall_time_s", "speed_ratio", "max_abs_diff_yaw_rate_rad_s", "max_abs_diff_road_wheel_angle_rad"):
            assert math.isfinite(r[key])
        # far below the 1e-4 acceptance over the short window (loop RK4 vs Radau at rtol 1e-10)
        assert r["max_abs_diff_road_wheel_angle_rad"] < 1e-4 and r["max_abs_diff_yaw_rate_rad_s"] < 1e-4
    p = b["python_control"]
    assert p["variant"] == "foma_ff" and p["window_s"] == 0.1 and p["speed_ratio"] > 0
    # as_nlsys replays the loop's inputs: the same plant equations (tests/test_nlsys.py bounds)
    assert p["max_abs_diff_yaw_rate_rad_s"] < 1e-4 and p["max_abs_diff_road_wheel_angle_rad"] < 1e-4
    h = b["hil_per_tick"]
    assert h["armed"] and h["aborted"] is None and h["cycles"] == 300
    for clock in ("wall", "cpu"):
        for part in ("host_cycle", "rig_tick", "whole_cycle"):
            s = h[clock][part]
            assert 0 < s["p50_us"] <= s["p99_us"] <= s["max_us"]
    assert not any("python-control" in m or "per-tick" in m for m in b["not_measured"])
    t = b["sweep_throughput"]
    assert t["runs"] == 4 and t["failed"] == 0 and t["runs_per_s"] > 0
    assert "real_time_factor" not in capsys.readouterr().err
