"""Ziegler-Nichols helper: its ultimate gain is where a closed-loop pole crosses the unit circle."""

import control
import numpy as np
import pytest

from steering.linear import linearize_plant
from steering.parameters import load_plant_preset
from steering.tuning import ultimate_point, zn_pid


@pytest.fixture(scope="module")
def inner_loop():
    plant, _ = load_plant_preset("paper")
    return control.c2d(linearize_plant(plant.numeric()), 1e-3, method="zoh")[0, 0]


def closed_loop_radius(loop, gain):
    closed = control.feedback(gain * loop, 1, sign=-1)
    return float(np.max(np.abs(closed.poles())))


def test_ultimate_gain_separates_stable_from_unstable(inner_loop):
    point = ultimate_point(inner_loop)
    # an independent test of the frequency-domain search: closed-loop pole radius
    assert closed_loop_radius(inner_loop, 0.95 * point.gain) < 1.0
    assert closed_loop_radius(inner_loop, 1.05 * point.gain) > 1.0


def test_classic_ziegler_nichols_rules():
    from steering.tuning import UltimatePoint

    gains = zn_pid(UltimatePoint(gain=10.0, period_s=0.4))
    assert gains == {"p": 6.0, "i_per_s": 5.0, "d_s": 0.05}


def test_linearisation_matches_finite_response(inner_loop):
    # the linear model's DC path from voltage to column angle is an integrator-like lag:
    # a small voltage step on the nonlinear plant and on the linear model agree after 20 ms
    # to 1 % (friction regularisation is linear within its band at these speeds)
    from steering import plant as P
    from steering.integrator import new_work, rk4_hold

    p = load_plant_preset("paper")[0].numeric()
    x = P.neutral_state(p)
    u = np.zeros(P.N_INPUTS)
    u[P.U_VOLTAGE] = 1e-4
    work = new_work()
    for _ in range(20):
        rk4_hold(x, u, p, 1e-3, 10, work)
    response = control.forced_response(inner_loop, T=np.arange(21) * 1e-3, U=np.full(21, 1e-4))
    assert x[P.X_COLUMN_ANGLE] == pytest.approx(response.outputs[-1], rel=1e-2)
