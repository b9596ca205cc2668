"""The PID's wheel term (``pid.wheel_gain``) against independent mathematics: the closed-loop poles of the PID
on the paper steering's loaded design model against python-control's ``feedback``; where it acts."""

from __future__ import annotations

import dataclasses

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


def test_the_built_pid_carries_the_scenarios_wheel_gain_on_the_sil_actuator_only(paper):
    """The compiled controller's wheel column is ``-pid.wheel_gain`` (exact: the same number): 2.5 from the
    paper-steering scenario's override, 0 from the preset on the sized flagship; the ideal actuator's PID has
    none whatever the gain."""
    res, cache, _ = paper
    assert res.foma.pid.wheel_gain == 2.5
    assert C.build_closed_loop(res, _pid(res), cache).loop.controller.d[D.E_WHEEL] == -2.5
    ideal_pid = dataclasses.replace(_pid(res), name="pid_on_ideal", actuator="ideal")
    assert C.build_closed_loop(res, ideal_pid, cache).loop.controller.d[D.E_WHEEL] == 0.0
    flagship = load_resolved(FLAGSHIP)
    assert flagship.foma.pid.wheel_gain == 0.0
    assert C.build_closed_loop(flagship, _pid(flagship), {}).loop.controller.d[D.E_WHEEL] == 0.0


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
    steering-yaw mode (about 0.8 Hz) from damping 0.18 to 0.50; the bounds 0.25 and 0.35 are far from both,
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
    for k_w in (0.0, res.foma.pid.wheel_gain):
        pid = D.pid_controller(res.foma.pid.model_copy(update={"wheel_gain": k_w}), period)
        got = np.asarray(control.feedback(plant, pid, sign=1).poles())
        expected = np.linalg.eigvals(_closed_loop(a, b, c, pid)[0])
        assert got.size == expected.size == a.shape[0] + pid.nstates
        assert _matched_distance(got, expected) <= 1e-6
        damping[k_w] = _least_damped_fast_mode(expected, period)
    without, with_term = damping.values()
    assert without < 0.25 and with_term > 0.35, damping
