"""A plant that differs from the controllers' design model: consistent vehicle overrides, the scenario's
``controllers.design_vehicle``, sweep paths below an overrides mapping, and the sweep's reduction table."""

from __future__ import annotations

import math

import numpy as np
import pytest

import vehicle
from foma_control import design as D
from foma_control.output_feedback import observer_lqr_design
from foma_control.params import with_overrides
from scenarios.apps.sweep import set_path
from scenarios.core.parameters import ParameterError, read_yaml_mapping
from scenarios.outputs.reductions import BASELINE_FLOOR_SHARE, reduction_table
from scenarios.runtime.compose import build_closed_loop, measurement_std
from scenarios.runtime.resolve import resolve
from scenarios.runtime.schema import LIBRARY_DIR, parse_scenario
from steering.numerics import aligning_output
from vehicle.params import GRAVITY_M_S2

FLAGSHIP = LIBRARY_DIR / "broadside_105mm_8x8.yaml"


def _axle_stiffness_closed_form(p: vehicle.VehicleParams, load_n: float) -> float:
    """Two tyres' PAC2002 cornering stiffness at zero slip: K_y = PKY1 Fz0' sin(2 atan(Fz/(PKY2 Fz0'))) LKY."""
    c = p.tyre.coefficients
    fz0 = c.fnomin_n * p.tyre.nominal_load_scale
    fz = 0.5 * load_n
    return 2.0 * abs(c.pky1 * p.tyre.cornering_stiffness_scale * fz0 * math.sin(2.0 * math.atan(fz / (c.pky2 * fz0))))


def _overridden(changes: dict) -> vehicle.VehicleParams:
    base = vehicle.load_preset("8x8_boxer_like")
    return with_overrides(base, vehicle.consistent_overrides(base, changes), "vehicle.overrides")


@pytest.mark.parametrize("changes", [{"mass_kg": 31280.0}, {"mass_kg": 42320.0},
                                     {"tyre.cornering_stiffness_scale": 0.8},
                                     {"mass_kg": 40000.0, "tyre.cornering_stiffness_scale": 1.2}])
def test_overrides_keep_one_vehicle(changes):
    p = _overridden(changes)
    loads = vehicle.static_axle_loads(p)
    # the static loads carry the new weight (statics), each axle's linear stiffness is the tyre's slope there;
    # 1e-6: the central difference of axle_slopes (truncation ~1e-12, round-off ~1e-10) against the
    # closed form, with the symmetrised set's offsets removed (they shift the slope below 1e-6 relative)
    assert loads.sum() == pytest.approx(p.mass_kg * GRAVITY_M_S2, rel=1e-12)
    for axle, load in zip(p.axles, loads, strict=True):
        assert axle.cornering_stiffness_n_per_rad == pytest.approx(_axle_stiffness_closed_form(p, load), rel=1e-6)
    base = vehicle.load_preset("8x8_boxer_like")
    ratio = p.mass_kg / base.mass_kg
    assert p.roll.sprung_mass_kg == pytest.approx(base.roll.sprung_mass_kg * ratio, rel=1e-12)
    assert p.roll.sprung_roll_inertia_kgm2 == pytest.approx(base.roll.sprung_roll_inertia_kgm2 * ratio, rel=1e-12)


def test_explicit_stiffness_wins_and_a_wrong_one_is_refused_with_a_hint():
    base = vehicle.load_preset("8x8_boxer_like")
    keep = {"axles.0.cornering_stiffness_n_per_rad": base.axles[0].cornering_stiffness_n_per_rad}
    with pytest.raises(ParameterError, match=r"axles\.0\.cornering_stiffness_n_per_rad.*cornering_stiffness_scale"):
        with_overrides(base, vehicle.consistent_overrides(base, {"mass_kg": 42320.0, **keep}), "vehicle.overrides")


def test_list_items_are_overridable_by_index():
    base = vehicle.load_preset("8x8_boxer_like")
    p = with_overrides(base, {"axles.3.roll_damping_nms_per_rad": 1234.0}, "vehicle.overrides")
    assert p.axles[3].roll_damping_nms_per_rad == 1234.0
    with pytest.raises(ParameterError, match=r"vehicle\.overrides\.axles\.9\.x_m: unknown field"):
        with_overrides(base, {"axles.9.x_m": 1.0}, "vehicle.overrides")


def _flagship(**changes) -> dict:
    data = read_yaml_mapping(FLAGSHIP)
    data["variants"] = ["driver_only", "foma_lqr"]
    for path, value in changes.items():
        set_path(data, path, value, "test")
    return data


def test_design_vehicle_is_what_the_lqr_is_designed_on():
    data = _flagship(**{"vehicle.overrides.mass_kg": 42320.0, "controllers.design_vehicle.preset": "8x8_boxer_like"})
    res = resolve(parse_scenario(data, str(FLAGSHIP)), FLAGSHIP)
    nominal = vehicle.load_preset("8x8_boxer_like")
    assert res.vehicle.mass_kg == 42320.0 and res.design_vehicle == nominal
    lqr_variant = next(v for v in res.variants if v.name == "foma_lqr")
    cache: dict = {}
    closed = build_closed_loop(res, lqr_variant, cache)
    model = D.loaded_nominal_model(nominal, res.speed_m_s, cache["sil_loaded_identification"],
                                   aligning_output(res.scenario.actuator.aligning_moment),
                                   relaxation=nominal.tyre.relaxation_enabled, roll=nominal.roll.enabled)
    weights = res.foma.lqr_feedback_only
    expected = observer_lqr_design(model, res.foma.period_s, weights, res.foma.preview, wheel_measured=True,
                                   measurement_std=measurement_std(res),
                                   max_step_rad=weights.max_correction_step_rad).gain
    np.testing.assert_array_equal(np.asarray(closed.design["lqr"]["gain"]), expected)
    summary = res.as_dict()
    assert summary["design_vehicle"]["mass_kg"] == 36800.0 and summary["vehicle"]["mass_kg"] == 42320.0


def test_without_design_vehicle_the_design_is_the_plant():
    res = resolve(parse_scenario(_flagship(**{"vehicle.overrides.mass_kg": 42320.0}), str(FLAGSHIP)), FLAGSHIP)
    assert res.design_vehicle is res.vehicle
    assert res.as_dict()["design_vehicle"] == "the plant vehicle"


def test_sweep_path_below_overrides_is_one_dotted_key():
    data = {"vehicle": {"preset": "x"}}
    set_path(data, "vehicle.overrides.tyre.cornering_stiffness_scale", 0.9, "t")
    set_path(data, "controllers.design_vehicle.overrides.axles.0.x_m", 2.0, "t")
    assert data["vehicle"]["overrides"] == {"tyre.cornering_stiffness_scale": 0.9}
    assert data["controllers"]["design_vehicle"]["overrides"] == {"axles.0.x_m": 2.0}


def test_reduction_table_by_hand():
    # driver-only headings 1.0, 0.8, 0.05 (below 10 % of the median 0.8: excess only) and a misfire run
    rows = [
        {"error": None, "firing.events.0.misfire": False, "driver_only.peak_heading_dev_rad": 1.0,
         "foma_ff.peak_heading_dev_rad": 0.2},
        {"error": None, "firing.events.0.misfire": False, "driver_only.peak_heading_dev_rad": 0.8,
         "foma_ff.peak_heading_dev_rad": 0.4},
        {"error": None, "firing.events.0.misfire": False, "driver_only.peak_heading_dev_rad": 0.05,
         "foma_ff.peak_heading_dev_rad": 0.06},
        {"error": None, "firing.events.0.misfire": True, "driver_only.peak_heading_dev_rad": 0.01,
         "foma_ff.peak_heading_dev_rad": 0.08},
        {"error": "broken", "driver_only.peak_heading_dev_rad": None, "foma_ff.peak_heading_dev_rad": None},
    ]
    assert BASELINE_FLOOR_SHARE * 0.8 > 0.05
    t = reduction_table(rows, ["driver_only", "foma_ff"])
    h = t["metrics"]["peak_heading_dev_rad"]
    assert t["runs"] == 4 and t["misfire_runs"] == 1 and h["median_driver_only"] == pytest.approx(0.8)
    ff = h["variants"]["foma_ff"]
    assert ff["reduction"] == {"runs": 2, "min": pytest.approx(0.5), "median": pytest.approx(0.65),
                               "max": pytest.approx(0.8)}
    assert ff["excess_where_small"]["max"] == pytest.approx(0.01)
    assert ff["misfire_share_of_shot"]["max"] == pytest.approx(0.1)
