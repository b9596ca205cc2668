"""Fire control that arms and confirms: the feedforward plan against late, early and misfired rounds.

The plan is armed by the announced time (``firing.events[0].time_s``) and confirmed by the first
round's fired signal (``fire_offset_s`` later, none with ``misfire``): it waits up to the confirmation
window holding its value, plays on from the fired time, or is withdrawn
(:func:`foma_control.runtime.feedforward_value`, :func:`foma_control.feedforward.withdrawal_profile`).
"""

from __future__ import annotations

import numpy as np
import pytest

from foma_control import design as D
from foma_control.runtime import ControllerNumeric, feedforward_value, no_preview
from scenarios.apps.run import run_resolved
from scenarios.core.parameters import ParameterError
from scenarios.runtime.resolve import resolve
from scenarios.runtime.schema import load_scenario

FLAGSHIP = "broadside_105mm_8x8"


def _controller(arm: int, fired: int, confirm: int) -> ControllerNumeric:
    return ControllerNumeric(a=np.zeros((0, 0)), b=np.zeros((0, D.N_ERRORS)), c=np.zeros(0), d=np.zeros(D.N_ERRORS),
                             applied_b=np.zeros(0),
                             feedforward_rad=np.arange(20, dtype=float), withdrawal_rad=-np.arange(20, dtype=float),
                             arm_tick=arm, fired_tick=fired, confirm_ticks=confirm, angle_limit_rad=1.0,
                             rate_limit_rad_s=1.0, period_s=0.005, wheel_error_used=0.0,
                             preview=no_preview(20))


def _played(cn) -> list[float]:
    return [feedforward_value(cn, j) for j in range(20)]


def test_playback_on_time_is_the_plan():
    assert _played(_controller(8, 8, 3)) == list(range(20))
    assert _played(_controller(-1, -1, 3)) == list(range(20))


def test_playback_early_jumps_to_the_shot_part_at_the_fired_tick():
    # fired at 6, announced at 8: ticks 6.. play the plan from 8
    assert _played(_controller(8, 6, 3)) == [0, 1, 2, 3, 4, 5] + [min(j + 2, 19) for j in range(6, 20)]


def test_playback_late_withdraws_until_the_fired_tick_then_plays_the_shot_part():
    # announced 8, fired 10 (within 3): the withdrawal at 8 and 9, then the plan from 8 at tick 10
    assert _played(_controller(8, 10, 3)) == list(range(8)) + [-8, -9] + [min(j - 2, 19) for j in range(10, 20)]


def test_playback_without_a_fired_signal_withdraws_at_the_announced_tick():
    assert _played(_controller(8, -1, 3)) == list(range(8)) + [-j for j in range(8, 20)]
    # a hang-fire after the window is treated as a misfire by the plan (the feedback meets the shot)
    assert _played(_controller(8, 12, 3)) == list(range(8)) + [-j for j in range(8, 20)]


def test_offsets_and_misfires_on_later_events_are_refused():
    sc, _ = load_scenario(FLAGSHIP)
    first = sc.firing.events[0].model_dump()
    for later in ({"misfire": True}, {"fire_offset_s": 0.05}):
        data = {**sc.firing.model_dump(), "events": [first, {**first, "time_s": 5.0, **later}]}
        with pytest.raises(ValueError, match="first event only"):
            type(sc.firing).model_validate(data)


def test_a_fire_offset_off_the_base_step_is_refused():
    sc, path = load_scenario(FLAGSHIP)
    ev = sc.firing.events[0].model_copy(update={"fire_offset_s": 0.0004})
    bad = sc.model_copy(update={"firing": sc.firing.model_copy(update={"events": [ev]})})
    with pytest.raises(ParameterError, match="fire_offset_s"):
        resolve(bad, path)


def _run(**event):
    sc, path = load_scenario(FLAGSHIP)
    weight = event.pop("misfire_weight", None)
    ev = sc.firing.events[0].model_copy(update=event)
    firing = sc.firing.model_copy(update={"events": [ev] + list(sc.firing.events[1:])})
    update = {"firing": firing, "variants": ["driver_only", "foma_ff"]}
    if weight is not None:
        update["controllers"] = sc.controllers.model_copy(
            update={"overrides": {**sc.controllers.overrides, "feedforward.misfire_weight": weight}})
    sc = sc.model_copy(update=update)
    return run_resolved(resolve(sc, path)).by_name()


@pytest.fixture(scope="module")
def on_time():
    return _run()


def _heading(run, variant: str) -> float:
    return run[variant].metrics["peak_heading_dev_rad"]


def _reduction(run) -> float:
    return 1.0 - _heading(run, "foma_ff") / _heading(run, "driver_only")


def test_the_withdrawal_undoes_part_of_a_misfired_plan(on_time):
    """Default plan (misfire weight 0): withdrawn at the announced time, the misfire costs 76 % of the shot's
    heading effect on the driver alone (measured); held at its last pre-shot value for the 100 ms window
    instead it cost 94 %, so the bound is the shot's own effect with a margin of a fifth."""
    withdrawn = _run(misfire=True)
    assert withdrawn["foma_ff"].design["feedforward_plan"]["withdrawn"]
    assert _heading(withdrawn, "foma_ff") < 0.8 * _heading(on_time, "driver_only")


def test_the_misfire_weight_trades_on_time_reduction_for_misfire_cost(on_time):
    """Weight 1 (the misfire's errors as costly as the shot's): the misfire costs at most a fifth of the
    shot's heading effect (measured 17 %), paid with on-time reduction (measured 85 % -> 77 %)."""
    weighted_misfire = _run(misfire=True, misfire_weight=1.0)
    weighted = _run(misfire_weight=1.0)
    assert _heading(weighted_misfire, "foma_ff") <= 0.20 * _heading(on_time, "driver_only")
    assert _reduction(weighted) < _reduction(on_time)


def test_a_round_50_ms_early_costs_at_most_5_points_of_heading_reduction(on_time):
    run = _run(fire_offset_s=-0.05)
    assert not run["foma_ff"].design["feedforward_plan"]["withdrawn"]
    assert _reduction(run) >= _reduction(on_time) - 0.05
