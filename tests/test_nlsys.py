"""``as_nlsys()`` against the project's own loop on a short case (the flagship's shot, 1 s run), and its
linearisation against the independently written linear single-track model.

The loop's discrete inputs (SIL: the held armature voltage; ideal: the held road-wheel command) are
replayed as zero-order holds (two time points per tick), the recoil loads evaluated on a 0.1 ms grid
with the loop's heading; ``control.input_output_response`` (solve_ivp LSODA, rtol 1e-9) then
reproduces the loop's yaw rate to 1e-5 rad/s (ideal actuator; measured 4e-6) and, SIL, yaw rate and road-wheel
angle to 1e-4 (the loop-vs-reference acceptance bound of ``foma bench``; measured 1.6e-5; the differences are
the loop's RK4 steps, its extrapolated aligning-moment hold and the load grid's interpolation).
"""

from __future__ import annotations

import control
import numpy as np
import pytest

from scenarios.apps.bench import _scenario
from scenarios.runtime.columns import COL
from scenarios.runtime.compose import build_closed_loop, simulate
from scenarios.runtime.nlsys import DISTURBANCE_NAMES, as_nlsys, initial_state, loop_inputs

TOL = {"ideal_actuator": 1e-5, "foma_ff": 1e-4}
WINDOW_S = 0.7


@pytest.mark.parametrize(
    "variant, first", [("ideal_actuator", "road_wheel_angle_rad"), ("foma_ff", "armature_voltage_v")]
)
def test_as_nlsys_matches_the_loop(variant, first):
    res, _, _ = _scenario(True)
    closed = build_closed_loop(res, next(v for v in res.variants if v.name == variant), {})
    tr = simulate(closed)
    sys = as_nlsys(closed)
    assert sys.input_labels == [first, *DISTURBANCE_NAMES]
    assert "yaw_rate_rad_s" in sys.output_labels and "road_wheel_angle_rad" in sys.output_labels
    h = res.base_step_s
    n = int(round(WINDOW_S / h))
    ticks = np.arange(n + 1) * h
    fine, inputs = loop_inputs(closed, tr, n)
    resp = control.input_output_response(
        sys,
        fine,
        inputs,
        initial_state(closed),
        solve_ivp_method="LSODA",
        solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-10, "max_step": h / 4},
    )
    at_ticks = np.searchsorted(fine, ticks - 1e-12)
    out = {name: np.asarray(resp.outputs)[i][at_ticks] for i, name in enumerate(sys.output_labels)}
    assert np.abs(tr[: n + 1, COL["yaw_rate_rad_s"]] - out["yaw_rate_rad_s"]).max() <= TOL[variant]
    if first == "armature_voltage_v":  # the ideal wheel angle is the input itself
        assert np.abs(tr[: n + 1, COL["wheel_angle_rad"]] - out["road_wheel_angle_rad"]).max() <= TOL[variant]


@pytest.mark.parametrize("relaxation, roll", [(False, False), (True, False), (True, True)])
def test_as_nlsys_linearises_to_the_independent_single_track_model(relaxation, roll):
    """python-control's linearisation of ``as_nlsys`` (ideal actuator, linear tyre) at straight running
    against :func:`vehicle.linearize`, a separate implementation of the linear n-axle model.

    Compared: the frequency responses yaw rate / road-wheel angle and yaw rate / yaw moment at 0.1-30
    rad/s. With the linear tyre the nonlinear model is linear in the lateral states at straight
    running, so python-control's forward-difference Jacobian (step 1e-6) has only the round-off of the
    quotient, of order eps |f| / (step |df/dx|), about 1e-10: measured 5e-16 relative; bound 1e-9.
    """
    import vehicle
    from scenarios.runtime.compose import ClosedLoop
    from vehicle import model as VM

    res, _, _ = _scenario(True)
    veh = vehicle.with_options(
        res.vehicle, **{"tyre.model": "linear", "tyre.relaxation_enabled": relaxation, "roll.enabled": roll}
    )
    ideal = next(v for v in res.variants if v.name == "ideal_actuator")
    closed = build_closed_loop(res, ideal, {})
    closed = ClosedLoop(ideal, closed.loop._replace(vehicle_params=(veh.numeric(),)), closed.design)
    sys = as_nlsys(closed)
    lin = sys.linearize(initial_state(closed), np.zeros(sys.ninputs))
    ref = vehicle.linearize(veh, res.speed_m_s, tyre_relaxation=relaxation, roll=roll)
    omega = np.array([0.1, 0.3, 1.0, 3.0, 10.0, 30.0])
    for inp_sys, inp_ref in (
        ("road_wheel_angle_rad", "road_wheel_angle_rad"),
        ("disturbance_mz_nm", "disturbance_mz_nm"),
    ):
        g_sys = control.frequency_response(
            lin[sys.output_labels.index("yaw_rate_rad_s"), sys.input_labels.index(inp_sys)], omega
        ).complex
        g_ref = control.frequency_response(
            ref[ref.output_labels.index("yaw_rate_rad_s"), ref.input_labels.index(inp_ref)], omega
        ).complex
        assert np.abs(np.ravel(g_sys) - np.ravel(g_ref)).max() <= 1e-9 * np.abs(g_ref).max(), inp_sys
    assert len(sys.state_labels) == VM.N_STATES
