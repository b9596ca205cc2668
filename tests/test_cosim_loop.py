"""The co-simulation loop: step order, rate handling (ZOH, exact multiples), shots on ticks,
determinism, outputs.

Short scenarios (2-3 s) built from dicts keep these fast; the numbers checked are exact properties
of the loop (held values, tick alignment, bit-identical reruns), so no tolerance is needed except
where stated.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from scenarios.apps.run import run_resolved, summary_dict
from scenarios.core.parameters import ParameterError
from scenarios.runtime.columns import COL, TRACE_COLUMNS
from scenarios.runtime.compose import build_closed_loop, simulate
from scenarios.runtime.resolve import resolve
from scenarios.runtime.schema import parse_scenario

GEOMETRY = {
    "ring_centre_x_m": 0.5,
    "ring_centre_y_m": 0.0,
    "ring_centre_z_m": 0.9,
    "trunnion_forward_m": 0.0,
    "trunnion_height_m": 0.0,
}


def scenario(**changes) -> dict:
    data = {
        "schema_version": 1,
        "name": "loop_test",
        "vehicle": {"preset": "8x8_boxer_like"},
        "speed_km_h": 40.0,
        "manoeuvre": {"kind": "straight"},
        "turret": {"mode": "fixed", "geometry": GEOMETRY, "azimuth_deg": 90.0},
        "firing": {"gun": "105mm_class", "recoil_model": "pulse", "events": [{"time_s": 1.0}]},
        "actuator": {"kind": "sil", "plant_overrides": {"wheel_damping_nm_s_per_rad": 800.0}},
        "variants": ["driver_only", "foma_lqr", "foma_ff", "ideal_actuator"],
        "duration_s": 2.5,
        "seed": 3,
    }
    data.update(changes)
    return data


def resolved(**changes):
    return resolve(parse_scenario(scenario(**changes), "test"), Path("test.yaml"))


def traces_of(res, name):
    v = next(v for v in res.variants if v.name == name)
    return simulate(build_closed_loop(res, v))


@pytest.fixture(scope="module")
def base():
    res = resolved()
    return res, {v.name: simulate(build_closed_loop(res, v)) for v in res.variants}


def test_periods_must_be_whole_multiples_of_the_base_step():
    with pytest.raises(
        ParameterError, match="controllers.period_s: 0.0025 s is not a whole multiple of base_step_s 0.002"
    ):
        resolved(base_step_s=0.002, controllers={"overrides": {"period_s": 0.0025}})
    with pytest.raises(ParameterError, match="sample_time_s"):  # the 1 ms cascade on a 2 ms base step
        resolved(base_step_s=0.002, controllers={"overrides": {"period_s": 0.004}})
    with pytest.raises(ParameterError, match="driver.reaction_delay_s"):
        resolved(driver={"overrides": {"reaction_delay_s": 0.205}})
    with pytest.raises(ParameterError, match="duration_s"):
        resolved(duration_s=2.5005)


def test_declared_rates_become_tick_counts():
    res = resolved(base_step_s=0.0005, actuator={"kind": "sil", "substeps": 6})
    assert (res.driver_ticks, res.foma_ticks, res.cascade_ticks) == (20, 10, 2)
    with pytest.raises(ParameterError, match="substeps"):  # 1 ms / 2 = 0.5 ms is above the plant's 0.31 ms
        resolved(actuator={"kind": "sil", "substeps": 2})


def test_discrete_outputs_are_held_between_their_ticks(base):
    res, tr = base
    corr = tr["foma_ff"][:, COL["foma_correction_rad"]]
    drv = tr["foma_ff"][:, COL["driver_wheel_angle_rad"]]
    k = np.arange(corr.size)
    changed_corr = np.nonzero(np.diff(corr) != 0.0)[0] + 1
    changed_drv = np.nonzero(np.diff(drv) != 0.0)[0] + 1
    assert changed_corr.size > 10 and changed_drv.size > 10
    assert np.all(changed_corr % res.foma_ticks == 0)
    assert np.all(changed_drv % res.driver_ticks == 0)
    assert k.size == res.n_ticks + 1


def test_ideal_actuator_applies_the_command_at_once(base):
    _, tr = base
    t = tr["ideal_actuator"]
    assert np.array_equal(t[:, COL["wheel_angle_rad"]], t[:, COL["wheel_angle_cmd_rad"]])
    assert np.all(np.isnan(t[:, COL["motor_voltage_v"]]))


def test_step_order_command_acts_after_its_row(base):
    """Row k holds the state at t_k: a command first computed at row k moves the SIL wheel at k+1."""
    res, tr = base
    t = tr["foma_ff"]
    cmd = t[:, COL["wheel_angle_cmd_rad"]]
    wheel = t[:, COL["wheel_angle_rad"]]
    first = int(np.nonzero(cmd != 0.0)[0][0])
    assert first % res.foma_ticks == 0
    assert np.all(wheel[: first + 1] == wheel[0])
    assert wheel[first + 1] != wheel[0]


def test_shot_starts_exactly_on_its_tick(base):
    res, tr = base
    t = tr["driver_only"]
    k = int(round(1.0 / res.base_step_s))
    force = t[:, COL["recoil_force_n"]]
    assert np.all(force[: k + 1] == 0.0)  # the trapezoid rises from zero at the shot time
    assert force[k + 1] > 0.0
    # nothing moves before the shot (noise-free sensors, straight road): yaw rate exactly zero up to t_shot
    assert np.all(t[: k + 1, COL["yaw_rate_rad_s"]] == 0.0)
    assert t[k + 1, COL["yaw_rate_rad_s"]] < 0.0  # gun to the left, trunnion ahead of the CG: yaw right
    # the CG loads are those of the catalogue pulse: peak = impulse / (duration - rise)
    gun = res.gun
    peak = gun.transmitted_impulse_ns / (gun.pulse_duration_s - gun.pulse_rise_time_s)
    assert force.max() == pytest.approx(peak, rel=1e-12)  # the flat top is sampled exactly
    assert -t[:, COL["dist_fy_n"]].min() == pytest.approx(peak, rel=1e-12)


def test_burst_round_times_are_snapped_to_ticks_and_recorded():
    res = resolved(
        firing={
            "gun": "30mm_class",
            "recoil_model": "pulse",
            "events": [{"time_s": 0.5, "rounds": 4, "rate_rounds_per_min": 180.0}],
        }
    )
    ticks = res.shot_times_s / res.base_step_s
    assert np.allclose(ticks, np.round(ticks), rtol=0, atol=1e-9)
    assert np.abs(res.shot_times_s - (0.5 + np.arange(4) / 3.0)).max() <= 0.5 * res.base_step_s


def test_same_seed_same_traces_other_seed_other_traces():
    noisy = {
        "yaw_rate_noise_deg_s": 0.05,
        "heading_noise_deg": 0.05,
        "lateral_velocity_noise_m_s": 0.01,
        "position_noise_m": 0.02,
    }
    a = traces_of(resolved(sensors=noisy), "foma_lqr")
    b = traces_of(resolved(sensors=noisy), "foma_lqr")
    c = traces_of(resolved(sensors=noisy, seed=4), "foma_lqr")
    assert np.array_equal(a, b, equal_nan=True)
    assert not np.array_equal(a, c, equal_nan=True)


def test_friction_change_switches_parameters_on_its_tick():
    """Same run with a friction change at tick k, one vehicle step per tick: identical rows before k; at
    row k the state is the same but the tyre outputs (aligning moment) already use the new friction (step
    1 of the order). Multirate: the change makes the ticks before it single steps (the vehicle's
    schedule), so the rows are identical up to the start of the coarse step it would have ended, and the
    new friction applies from row k on."""
    change = {"changes": [{"time_s": 1.2, "friction_scale": 0.3}]}
    a = traces_of(resolved(vehicle_integration="every_tick"), "driver_only")
    b = traces_of(resolved(vehicle_integration="every_tick", road=change), "driver_only")
    k = 1200
    assert np.array_equal(a[:k], b[:k], equal_nan=True)
    states = [COL[c] for c in ("x_m", "y_m", "heading_rad", "lateral_velocity_m_s", "yaw_rate_rad_s")]
    assert np.array_equal(a[k, states], b[k, states])
    assert a[k, COL["aligning_moment_nm"]] != b[k, COL["aligning_moment_nm"]]
    assert not np.array_equal(a[k + 1, states], b[k + 1, states])
    res = resolved(road=change)
    m = res.foma_ticks
    multi_a = traces_of(resolved(), "driver_only")
    multi_b = traces_of(res, "driver_only")
    assert np.array_equal(multi_a[: k - m + 1], multi_b[: k - m + 1], equal_nan=True)
    assert not np.array_equal(multi_a[k - m + 1], multi_b[k - m + 1], equal_nan=True)
    steps = build_closed_loop(res, res.variants[0]).loop.vehicle_steps
    assert np.all(steps[k - m:k] == 1) and steps[k] > 0 and steps[k - 2 * m] == m


def test_outputs_are_complete_and_atomic(tmp_path, base):
    from scenarios.outputs.files import write_outputs

    res = resolved(duration_s=1.5, variants=["driver_only", "ideal_actuator"])
    run = run_resolved(res)
    out = write_outputs(tmp_path / "run", summary_dict(run), {v.name: v.traces for v in run.variants})
    with (out / "traces" / "driver_only.csv").open() as fh:
        header = next(csv.reader(fh))
    assert tuple(header) == TRACE_COLUMNS
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["variants"]) == {"driver_only", "ideal_actuator"}
    assert summary["scenario"]["seed"] == 3 and summary["scenario"]["vehicle"]["mass_kg"] == 36800
    assert "peak_heading_dev_rad" in summary["variants"]["ideal_actuator"]["metrics"]
    # a failing write leaves the previous output untouched and no temporary folder
    with pytest.raises(TypeError):
        write_outputs(out, {"bad": object()}, {})
    assert (out / "summary.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]

