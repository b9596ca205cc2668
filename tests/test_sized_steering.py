"""The vehicle-sized steering presets (``steering/sizing.py``) and the ``sized`` cascade against their targets.

Targets (under the vehicle's own aligning stiffness at 40 km/h): loaded slew at least 25 deg/s at the
road wheel; 1 deg loaded step with 10-90 % rise at most 0.12 s and overshoot at most 10 %; deflection
under the flagship's recoil aligning moment at most 0.25 deg; the road-wheel mode stable without a
damper. The flagship's moment is applied to every sized steering (the rule's design load, a 105 mm
class broadside). The figures are those ``foma actuator`` computes (``steering.capability``) on deterministic
runs; their distance to the targets (slew 33-36 deg/s, rise 47-85 ms, overshoot <= 1 %, deflection
<= 0.22 deg, measured with ``python -m studies.actuator_table``) is far above any round-off, so the
targets themselves are the bounds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios.apps.run import run_resolved
from scenarios.runtime.capability import relaxation_time, shot_aligning_moment
from scenarios.runtime.compose import shimmy_check
from scenarios.runtime.resolve import load_resolved, resolve
from scenarios.runtime.schema import load_scenario
from steering import capability as SC
from steering.sizing import RULE, SIZED_VEHICLES, demand, preset_path, preset_text, sized_params
from steering.tracking_config import load_control_preset

FLAGSHIP = "broadside_105mm_8x8"


@pytest.fixture(scope="module")
def flagship_moment():
    res = load_resolved(FLAGSHIP)
    return shot_aligning_moment(res), relaxation_time(res)


def test_the_rules_design_moment_is_the_flagships_shot(flagship_moment):
    """The rule's constant (steering may not import the scenarios) against the computed moment: 1 %."""
    moment, _ = flagship_moment
    assert float(np.max(np.abs(moment))) == pytest.approx(RULE.design_moment_nm, rel=0.01)


@pytest.mark.parametrize("vehicle", SIZED_VEHICLES)
def test_bundled_preset_is_the_sizing_rule(vehicle):
    assert preset_path(vehicle).read_text(encoding="utf-8") == preset_text(vehicle), \
        "stale preset: run python -m steering.sizing"


@pytest.mark.parametrize("vehicle", SIZED_VEHICLES)
def test_sized_steering_meets_the_targets(vehicle, flagship_moment):
    params = sized_params(vehicle)
    plant = params.numeric()
    cascade = load_control_preset("sized")[0].numeric(params)
    k_al = demand(vehicle).aligning_stiffness_nm_per_rad
    rate, _ = SC.slew(SC.SLEW_STEP_RAD, k_al, plant, cascade, 4)
    assert math.degrees(rate) >= 25.0
    # the assisted piston cannot outrun the pump: the loaded slew is below Q_s / (A_p r_p)
    assert rate < SC.pump_flow_slew_bound(plant)
    step = SC.step_figures(math.radians(1.0), k_al, plant, cascade, 4)
    assert step.rise_time_10_90_s is not None and step.rise_time_10_90_s <= 0.12
    assert step.overshoot_pct <= 10.0
    moment, relaxation = flagship_moment
    deflection, _ = SC.moment_deflection(moment, k_al, plant, cascade, 4, relaxation)
    assert math.degrees(deflection) <= 0.25


@pytest.mark.parametrize("name", ["broadside_105mm_8x8", "broadside_105mm_6x6", "burst_30mm_4x4"])
@pytest.mark.parametrize("speed_km_h", [20.0, 40.0, 70.0])
def test_the_road_wheel_mode_is_stable_without_a_damper(name, speed_km_h):
    sc, path = load_scenario(name)
    assert "wheel_damping_nm_s_per_rad" not in sc.actuator.plant_overrides
    check = shimmy_check(resolve(sc.model_copy(update={"speed_km_h": speed_km_h}), path))
    assert check["stable"], check["message"]


def test_the_paper_steering_twin_differs_only_in_its_actuator():
    """The twin differs in its actuator section and in the PID's gain on that steering's wheel angle."""
    sized, _ = load_scenario(FLAGSHIP)
    paper, _ = load_scenario("broadside_105mm_8x8_paper_steering")
    for field in type(sized).model_fields:
        if field not in ("actuator", "name", "description", "controllers"):
            assert getattr(paper, field) == getattr(sized, field), field
    assert paper.controllers.overrides == {"pid.wheel_gain": 2.5}
    assert paper.controllers.model_copy(update={"overrides": {}}) == sized.controllers
    assert (paper.actuator.plant_preset, paper.actuator.control_preset) == ("paper", "sils")


@pytest.fixture(scope="module")
def flagship_run():
    return run_resolved(load_resolved(FLAGSHIP))


def test_sized_sil_loop_does_not_chatter(flagship_run):
    """Motor voltage of every SIL variant in straight driving: RMS <= 2 V, <= 1 % of ticks at the rail.

    Straight driving: outside the second after the shot, and for a feedforward variant also outside its
    planned manoeuvre before the shot (from the plan's start; for the receding-horizon FOMA from the tick
    the shot enters its preview). The scenario's seeded sensor noise reaches
    the actuator through the driver's and the FOMA's commands (200 Hz).
    """
    res = flagship_run.resolved
    shot = float(res.shot_times_s[0])
    limit = res.plant.supply_voltage_v
    from scenarios.runtime.columns import COL

    for v in flagship_run.variants:
        if v.name == "ideal_actuator":
            continue
        t = v.traces[:, COL["time_s"]]
        volts = v.traces[:, COL["motor_voltage_v"]]
        start = v.design.get("feedforward_plan", {}).get("start_s", shot)
        if "preview" in v.design:
            start = v.design["preview"]["announce_tick"] * res.foma.period_s
        outside = ~((t >= min(start, shot)) & (t < shot + 1.0))
        assert np.sqrt(np.mean(volts[outside] ** 2)) <= 2.0, v.name
        assert np.mean(np.abs(volts[outside]) >= (1.0 - 1e-9) * limit) <= 0.01, v.name
