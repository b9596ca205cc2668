"""The PID's wheel term (:func:`foma_control.design.pid_wheel_gain`) on the identified loaded actuator against
independent mathematics: python-control's steady gain of the closed wheel loop, and the closed-loop poles of
the PID on the loaded design model against python-control's ``feedback``."""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from foma_control import design as D
from foma_control.feedforward import _closed_loop
from scenarios.runtime import compose as C
from scenarios.runtime.resolve import load_resolved
from steering.numerics import aligning_output

PAPER = "broadside_105mm_8x8_paper_steering"
FLAGSHIP = "broadside_105mm_8x8"


@pytest.fixture(scope="module")
def paper():
    res = load_resolved(PAPER)
    cache: dict = {}
    return res, cache, C.loaded_actuator(res, cache)


def _pid(res):
    return next(v for v in res.variants if v.name == "foma_pid")


def _wheel_gain(res, act) -> float:
    return D.pid_wheel_gain(D.aligning_yield(act), res.foma.pid.max_aligning_yield, act.command_dc_gain)


def test_the_wheel_gain_brings_the_steady_yield_to_its_bound(paper):
    """The identified actuator (inputs: command, external moment; output: the wheel) with its command closed by
    ``-k_w`` on the wheel (python-control ``feedback`` with a 2x1 gain, ``dcgain``): its steady wheel angle per
    moment times ``K_al`` is the preset's bound. Tolerance 1e-5 relative: python-control solves the closed
    3-state loop's steady state, the rule is the closed form from the open loop's two steady gains; the
    identified model has a near-double pole (-5.9079 and -5.9080 1/s) whose two modes carry opposite
    residues about 2e5 times the steady moment gain, so each steady gain is a difference of numbers that
    much larger and the two computations agree to about 1e-6 (measured 9.4e-7)."""
    res, _, act = paper
    k_w = _wheel_gain(res, act)
    assert D.aligning_yield(act) > 3 * res.foma.pid.max_aligning_yield  # the paper steering yields 0.13
    plant = control.ss(act.a, act.b, np.asarray(act.c).reshape(1, -1), np.zeros((1, 2)))
    closed = control.feedback(plant, np.array([[k_w], [0.0]]))
    steady = np.asarray(control.dcgain(closed)).reshape(1, 2)
    assert abs(steady[0, 1]) * act.aligning_stiffness_nm_per_rad == pytest.approx(
        res.foma.pid.max_aligning_yield, rel=1e-5)
    assert steady[0, 0] == pytest.approx(act.command_dc_gain / (1.0 + k_w * act.command_dc_gain), rel=1e-5)


def test_the_built_pid_carries_the_wheel_term_only_where_the_wheel_yields(paper):
    """The compiled controller's wheel column is ``-k_w`` on the paper steering (exact: the same number) and 0
    on the sized flagship steering (its yield, 0.027, below the bound 0.04)."""
    res, cache, act = paper
    loop = C.build_closed_loop(res, _pid(res), cache).loop
    assert loop.controller.d[D.E_WHEEL] == -_wheel_gain(res, act)
    flagship = load_resolved(FLAGSHIP)
    flagship_cache: dict = {}
    assert D.aligning_yield(C.loaded_actuator(flagship, flagship_cache)) < flagship.foma.pid.max_aligning_yield
    assert C.build_closed_loop(flagship, _pid(flagship), flagship_cache).loop.controller.d[D.E_WHEEL] == 0.0


def _least_damped_fast_mode(poles: np.ndarray, period_s: float) -> float:
    """Damping ratio of the least damped oscillatory closed-loop mode faster than 1 rad/s (the z-plane poles
    mapped by ``s = ln z / T``; the slower ones are the heading and path loops the driver closes)."""
    s = np.log(poles.astype(complex)) / period_s
    fast = s[(np.abs(s) > 1.0) & (s.imag > 1e-6)]
    return float(np.min(-fast.real / np.abs(fast)))


def _matched_distance(p: np.ndarray, q: np.ndarray) -> float:
    cost = np.abs(p[:, None] - q[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


def test_the_wheel_term_damps_the_steering_yaw_mode(paper):
    """The PID on the paper steering's loaded design model (the identified actuator closed on the vehicle, with
    relaxation and roll, sampled at the FOMA period): python-control's closed loop (``feedback``) has the poles
    of the loop's own closed-loop matrix (:func:`foma_control.feedforward._closed_loop`, the one the reported
    linear spectral radius uses) within 1e-6 (eigenvalues of a 15-state loop whose heading and path
    integrators make near-double poles at 1: square root of round-off, 1e-8). The wheel term moves the
    steering-yaw mode (about 0.8 Hz) from damping 0.18 to 0.43; the bounds 0.25 and 0.35 are far from both,
    so no round-off decides them."""
    res, _, act = paper
    veh = res.design_vehicle
    model = D.loaded_nominal_model(veh, res.speed_m_s, act, aligning_output(res.scenario.actuator.aligning_moment),
                                   relaxation=veh.tyre.relaxation_enabled, roll=veh.roll.enabled)
    period = res.foma.period_s
    sampled = control.c2d(model[:, 0], period, method="zoh")
    a, b, c = np.asarray(sampled.A), np.asarray(sampled.B), np.asarray(model.C)
    plant = control.ss(a, b, c, np.zeros((D.N_ERRORS, 1)), period)
    damping = {}
    for k_w in (0.0, _wheel_gain(res, act)):
        pid = D.pid_controller(res.foma.pid, period, k_w)
        got = np.asarray(control.feedback(plant, pid, sign=1).poles())
        expected = np.linalg.eigvals(_closed_loop(a, b, c, pid)[0])
        assert got.size == expected.size == a.shape[0] + pid.nstates
        assert _matched_distance(got, expected) <= 1e-6
        damping[k_w] = _least_damped_fast_mode(expected, period)
    without, with_term = damping.values()
    assert without < 0.25 and with_term > 0.35, damping
