"""The reference model's step over the driver's period with its cubic Hermite dense output
(:func:`foma_control.runtime.reference_tick`) against the same reference integrated by RK4 at every base
tick (1 ms), on the flagship (straight) and the double lane change (which steers), with the driver angle
of the driver-only run held over each driver period, the SIL actuator model and the ideal one.

Both errors are fourth order in the step (RK4's global error, the Hermite's ``H^4 max|x''''| / 384``):
halving the step divides them by about 16 (measured 15.7 from 10 to 5 ticks; a third-order error
would give 8). Tolerances: at 10 ms the largest error over every tick (measured, double lane change:
lateral velocity 2.0e-7 m/s, yaw rate 1.4e-8 rad/s, wheel angle 5.6e-9 rad, heading 1.4e-9 rad, x 1.4e-9 m,
y 2.5e-8 m; the flagship's smaller) is at most a fifth of the bounds below, themselves far below the
sensor noise and the errors the FOMA acts on (the linear interpolation of a 5 ms step erred by about
3e-6 rad/s of yaw rate).
"""

from __future__ import annotations

import numpy as np
import pytest

from foma_control.runtime import N_REFERENCE_KINEMATICS, R_HEADING, R_X, R_Y, reference_tick, reference_work
from scenarios.core.jit import njit
from scenarios.runtime.columns import COL
from scenarios.runtime.compose import (
    actuator_time_constant,
    build_closed_loop,
    common_period_ticks,
    reference_model,
    reference_step_ticks,
    simulate,
)
from scenarios.runtime.resolve import load_resolved
from vehicle import model as VM

#: bounds on (lateral velocity [m/s], yaw rate [rad/s], wheel angle [rad], heading [rad], x [m], y [m])
BOUNDS = np.array([1e-6, 1e-7, 5e-8, 1e-8, 1e-8, 2e-7])
FOURTH_ORDER_RATIO = 12.0  # halving the step: 16 for a fourth-order error, 8 for a third


@njit
def reference_traces(rn, p, angles):
    """The reference's outputs at every tick with ``angles[k]`` the driver's angle of tick ``k`` [rad] and its
    own forward speed (columns as :data:`BOUNDS`)."""
    n = angles.shape[0]
    xr = rn.x0.copy()
    work = reference_work(rn.actuator_c.shape[0])
    kin = np.zeros(N_REFERENCE_KINEMATICS)
    out = np.zeros((n, 6))
    for k in range(n):
        out[k, 0], out[k, 1], out[k, 2] = reference_tick(k, xr, kin, rn, p, angles[k], xr[VM.FORWARD_SPEED], work)
        out[k, 3], out[k, 4], out[k, 5] = kin[R_HEADING], kin[R_X], kin[R_Y]
    return out


@pytest.fixture(scope="module", params=["broadside_105mm_8x8", "double_lane_change_105mm_8x8"])
def driven(request):
    res = load_resolved(request.param)
    cache: dict = {}
    closed = build_closed_loop(res, next(v for v in res.variants if v.name == "driver_only"), cache)
    assert closed.loop.friction_ticks.shape == (1,)
    angles = np.ascontiguousarray(simulate(closed)[:, COL["driver_wheel_angle_rad"]])
    return res, cache, closed.loop.vehicle_params[0], angles


def test_step_is_the_driver_period_and_the_vehicle_keeps_the_common_one(driven):
    res = driven[0]
    assert reference_step_ticks(res) == res.driver_ticks == 10
    assert common_period_ticks(res) == 5


@pytest.mark.parametrize("actuator", ["sil", "ideal"])
def test_dense_reference_matches_the_fine_one(driven, actuator):
    res, cache, p, angles = driven
    tau = actuator_time_constant(res, actuator, cache)[0]
    fine = reference_traces(reference_model(res, tau, 1), p, angles)
    coarse_error = np.abs(reference_traces(reference_model(res, tau, reference_step_ticks(res)), p, angles) - fine)
    assert np.all(coarse_error.max(axis=0) <= BOUNDS)
    half_error = np.abs(reference_traces(reference_model(res, tau, reference_step_ticks(res) // 2), p, angles) - fine)
    assert coarse_error[:, 1].max() >= FOURTH_ORDER_RATIO * half_error[:, 1].max()
