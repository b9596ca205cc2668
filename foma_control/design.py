"""Linear design models and the feedback designs (PID, the static LQR) of the FOMA outer loop (the LQR
with an observer on the SIL actuator: :mod:`foma_control.output_feedback`).

Every feedback design is a discrete linear controller at the FOMA period, held as a python-control
``StateSpace`` (``dt`` = period) from the error vector :data:`ERROR_NAMES` to the road-wheel
correction (rad). The same matrices run in the compiled loop (:mod:`foma_control.runtime`), in the
feedforward planner and in the python-control oracle of the tests: one definition of each controller.

Errors are actual minus intended motion (:mod:`foma_control.runtime`, the reference model): lateral velocity, yaw rate,
heading, lateral offset from the intended path (in the intended path's frame) and the road-wheel
angle minus the reference model's actuator angle. A positive error (vehicle left of / turning left
of the intention) asks for a negative (rightward) correction.

The design models are :func:`vehicle.linearize` with ``path=True`` in series with the first-order
actuator model ``1/(tau s + 1)`` (:func:`nominal_model`; no actuator state when ``tau = 0``: the ideal
actuator) or with the identified loaded actuator, its aligning-moment input closed on the vehicle
(:func:`loaded_nominal_model`).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

import vehicle
from foma_control.params import LqrWeights, PidGains

ERROR_NAMES = (
    "lateral_velocity_error_m_s",
    "yaw_rate_error_rad_s",
    "heading_error_rad",
    "lateral_error_m",
    "wheel_angle_error_rad",
)
E_LATERAL_VELOCITY = 0
E_YAW_RATE = 1
E_HEADING = 2
E_LATERAL = 3
E_WHEEL = 4
N_ERRORS = len(ERROR_NAMES)

#: outputs of :func:`nominal_model`, in the order of :data:`ERROR_NAMES`
MODEL_OUTPUTS = ("lateral_velocity_m_s", "yaw_rate_rad_s", "heading_rad", "lateral_offset_m", "wheel_angle_rad")


def nominal_model(params: vehicle.VehicleParams, speed_mps: float, actuator_tau_s: float, *,
                  relaxation: bool, roll: bool) -> control.StateSpace:
    """Continuous linear vehicle (straight running at ``speed_mps``) driven through the actuator model.

    Inputs: ``wheel_angle_cmd_rad``, ``disturbance_fy_n``, ``disturbance_mz_nm`` (and
    ``disturbance_mx_nm`` with ``roll``). States: those of :func:`vehicle.linearize` (with ``path``)
    plus ``actuator_angle_rad`` when ``actuator_tau_s > 0``. Outputs: :data:`MODEL_OUTPUTS`.
    """
    lin = vehicle.linearize(params, speed_mps, tyre_relaxation=relaxation, roll=roll, path=True)
    a, b = np.asarray(lin.A), np.asarray(lin.B)
    n = a.shape[0]
    states = list(lin.state_labels)
    dist_inputs = list(lin.input_labels)[1:]
    b_delta, b_dist = b[:, :1], b[:, 1:]
    pick = np.zeros((4, n))
    for row, name in enumerate(("lateral_velocity_m_s", "yaw_rate_rad_s", "heading_rad", "lateral_offset_m")):
        pick[row, states.index(name)] = 1.0
    nd = b_dist.shape[1]
    if actuator_tau_s > 0.0:
        aa = np.zeros((n + 1, n + 1))
        aa[:n, :n] = a
        aa[:n, n:] = b_delta
        aa[n, n] = -1.0 / actuator_tau_s
        bb = np.zeros((n + 1, 1 + nd))
        bb[n, 0] = 1.0 / actuator_tau_s
        bb[:n, 1:] = b_dist
        cc = np.zeros((5, n + 1))
        cc[:4, :n] = pick
        cc[4, n] = 1.0
        dd = np.zeros((5, 1 + nd))
        states = states + ["actuator_angle_rad"]
    else:
        aa, bb = a, np.hstack([b_delta, b_dist])
        cc = np.vstack([pick, np.zeros((1, n))])
        dd = np.zeros((5, 1 + nd))
        dd[4, 0] = 1.0
    return control.ss(aa, bb, cc, dd, states=states, inputs=["wheel_angle_cmd_rad"] + dist_inputs,
                      outputs=list(MODEL_OUTPUTS), name="nominal_model")


def _wheel_first(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the same actuator model in coordinates whose first state is its output ``c @ x``."""
    n = a.shape[0]
    # c and the unit vectors but the one of c's largest entry: a basis
    keep = [i for i in range(n) if i != int(np.argmax(np.abs(c)))]
    t = np.vstack([c.reshape(1, -1), np.eye(n)[keep]])
    return t @ a @ np.linalg.inv(t), t @ b


def loaded_nominal_model(params: vehicle.VehicleParams, speed_mps: float, actuator, aligning_output: str, *,
                         relaxation: bool, roll: bool) -> control.StateSpace:
    """Continuous linear vehicle driven through the identified loaded actuator
    (:class:`foma_control.actuator_model.LoadedActuatorModel`), its moment input closed on the vehicle.

    The actuator was identified against ``-K_al * delta + M_ext``; the vehicle's aligning moment
    ``M_al = C_m x + D_m delta (+ D_w w)`` (output ``aligning_output`` of :func:`vehicle.linearize`) makes
    ``M_ext = M_al + K_al * delta``. Inputs, outputs and vehicle states as :func:`nominal_model`; the
    actuator states follow, the first being the road-wheel angle (``actuator_angle_rad``).
    """
    lin = vehicle.linearize(params, speed_mps, tyre_relaxation=relaxation, roll=roll, path=True)
    a, b = np.asarray(lin.A), np.asarray(lin.B)
    n = a.shape[0]
    states = list(lin.state_labels)
    dist_inputs = list(lin.input_labels)[1:]
    out = list(lin.output_labels).index(aligning_output)
    c_m, d_m = np.asarray(lin.C)[out], np.asarray(lin.D)[out]
    a_act, b_act = _wheel_first(np.asarray(actuator.a), np.asarray(actuator.b), np.asarray(actuator.c))
    na = a_act.shape[0]
    nd = b.shape[1] - 1
    k_al = actuator.aligning_stiffness_nm_per_rad
    aa = np.zeros((n + na, n + na))
    aa[:n, :n] = a
    aa[:n, n] = b[:, 0]
    aa[n:, :n] = np.outer(b_act[:, 1], c_m)
    aa[n:, n:] = a_act
    aa[n:, n] += b_act[:, 1] * (d_m[0] + k_al)
    bb = np.zeros((n + na, 1 + nd))
    bb[:n, 1:] = b[:, 1:]
    bb[n:, 0] = b_act[:, 0]
    bb[n:, 1:] = np.outer(b_act[:, 1], d_m[1:])
    cc = np.zeros((5, n + na))
    for row, name in enumerate(("lateral_velocity_m_s", "yaw_rate_rad_s", "heading_rad", "lateral_offset_m")):
        cc[row, states.index(name)] = 1.0
    cc[4, n] = 1.0
    names = states + ["actuator_angle_rad"] + [f"actuator_state{i + 2}" for i in range(na - 1)]
    return control.ss(aa, bb, cc, np.zeros((5, 1 + nd)), states=names, inputs=["wheel_angle_cmd_rad"] + dist_inputs,
                      outputs=list(MODEL_OUTPUTS), name="loaded_nominal_model")


def static_controller(gain_row: np.ndarray, period_s: float, name: str) -> control.StateSpace:
    """Memoryless discrete controller ``correction = gain_row @ errors``."""
    return control.ss(np.zeros((0, 0)), np.zeros((0, N_ERRORS)), np.zeros((1, 0)),
                      np.asarray(gain_row, dtype=float).reshape(1, N_ERRORS), period_s,
                      inputs=list(ERROR_NAMES), outputs=["correction_rad"], name=name)


def pid_controller(gains: PidGains, period_s: float) -> control.StateSpace:
    """The PID of :class:`foma_control.params.PidGains` as a discrete state space (forward-Euler sums)."""
    t = period_s
    a = np.eye(2)
    b = np.zeros((2, N_ERRORS))
    b[0, E_HEADING] = t
    b[1, E_LATERAL] = t
    c = -np.array([[gains.heading_integral_gain_per_s, gains.lateral_integral_gain_rad_per_m_s]])
    d = np.zeros((1, N_ERRORS))
    d[0, E_YAW_RATE] = -gains.yaw_rate_gain_s
    d[0, E_HEADING] = -gains.heading_gain
    d[0, E_LATERAL] = -gains.lateral_gain_rad_per_m
    d[0, E_WHEEL] = -gains.wheel_gain
    return control.ss(a, b, c, d, period_s, states=["heading_error_sum_rad_s", "lateral_error_sum_m_s"],
                      inputs=list(ERROR_NAMES), outputs=["correction_rad"], name="foma_pid")


@dataclass(frozen=True)
class LqrDesign:
    """Result of :func:`lqr_design`: the controller, the gain, and the closed-loop poles (z-plane)."""

    controller: control.StateSpace
    gain: np.ndarray
    design_states: tuple[str, ...]
    closed_loop_poles: np.ndarray


def error_weights(weights: LqrWeights) -> np.ndarray:
    """Bryson weights ``1/maximum^2`` of the errors, in the order of :data:`ERROR_NAMES`."""
    maxima = [weights.max_lateral_velocity_m_s, weights.max_yaw_rate_rad_s, weights.max_heading_rad,
              weights.max_lateral_m, weights.max_actuator_rad]
    return 1.0 / np.square(maxima)


def lqr_design(params: vehicle.VehicleParams, speed_mps: float, actuator_tau_s: float,
               weights: LqrWeights, period_s: float) -> LqrDesign:
    """Discrete static LQR (python-control ``dlqr``) at the FOMA period on the yaw-plane design model
    (the LQR on the ideal actuator; on the SIL actuator the LQR is the compensator of
    :mod:`foma_control.output_feedback`).

    Design model: :func:`nominal_model` without tyre relaxation and roll (the states the controller
    measures: lateral velocity, yaw rate, heading, lateral offset, actuator angle), sampled with a
    zero-order hold at ``period_s`` because the correction is held between controller ticks.
    """
    model = nominal_model(params, speed_mps, actuator_tau_s, relaxation=False, roll=False)
    sampled = control.c2d(model[:, 0], period_s, method="zoh")
    # the design states are the errors in order; the ideal actuator (tau 0) has no actuator state
    q = np.diag(error_weights(weights)[: N_ERRORS if actuator_tau_s > 0.0 else N_ERRORS - 1])
    r = np.array([[1.0 / weights.max_correction_rad ** 2]])
    k, _, poles = control.dlqr(sampled.A, sampled.B, q, r)
    k = np.asarray(k).reshape(-1)
    row = np.zeros(N_ERRORS)
    row[: k.size] = -k  # design states are ordered as ERROR_NAMES
    return LqrDesign(static_controller(row, period_s, "foma_lqr"), k, tuple(model.state_labels),
                     np.asarray(poles))


def no_controller(period_s: float) -> control.StateSpace:
    """Zero correction (driver only)."""
    return static_controller(np.zeros(N_ERRORS), period_s, "none")
