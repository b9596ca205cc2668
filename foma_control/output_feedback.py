"""The LQR under the feedforward plan as an output-feedback compensator: state feedback on the steady-state
Kalman estimate (the feedback-only LQR: :func:`foma_control.design.lqr_design`).

Design model: a continuous nominal model (:func:`foma_control.design.loaded_nominal_model` on the SIL
actuator, :func:`foma_control.design.nominal_model` on the ideal one; with the vehicle's relaxation and
roll), inputs ``[correction, loads...]``, outputs in the order of :data:`foma_control.design.ERROR_NAMES`,
sampled with a zero-order hold at the FOMA period: ``z_{j+1} = A z_j + B u_j``, ``e_j = C z_j``.

- Law: ``u_j = -K z_hat_j`` with ``K`` from ``control.dlqr(A, B, C' W C, r)``, ``W`` the Bryson weights
  (1/maximum^2) of the five errors (roll and the transient slips carry no weight of their own),
  ``r = 1/max_correction^2``.
- Estimate: the current-estimate Kalman filter of :mod:`foma_control.observer`,
  ``z_hat_j = x_j + L (e_j - C x_j)``, ``x_{j+1} = A z_hat_j + B u_j`` (``x``: the prior estimate).

Both together are one discrete linear system from the errors to the correction (state ``x``):

    x_{j+1} = (A - B K)(I - L C) x_j + (A - B K) L e_j,   u_j = -K (I - L C) x_j - K L e_j

the one controller form of :mod:`foma_control.design`, so the compiled loop, the feedforward planner and
the python-control oracle run the same matrices. By the separation principle its closed loop with the
design model has the poles of ``A - B K`` and of the estimation error ``A - A L C``. The prediction sees
the applied correction, not the law's: with ``B`` as the compensator's ``applied_b``
(:class:`foma_control.runtime.ControllerNumeric`) the runtime adds ``B (u_applied - u_j)``, the
feedforward and what the limiter took off, every tick.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from foma_control.design import E_WHEEL, ERROR_NAMES, error_weights
from foma_control.observer import kalman_gain, process_noise
from foma_control.params import LqrWeights, PreviewParams


@dataclass(frozen=True)
class ObserverLqrDesign:
    """Result of :func:`observer_lqr_design`: the compensator, the state-feedback and observer gains, the
    poles (z-plane)."""

    controller: control.StateSpace
    gain: np.ndarray            # K (n,) on the design model's states
    applied_b: np.ndarray       # B (n,): the prediction's input of the applied correction
    observer_gain: np.ndarray   # L (n, N_ERRORS), the wheel column zero when the wheel is not measured
    design_states: tuple[str, ...]
    closed_loop_poles: np.ndarray  # eig(A - B K)
    observer_poles: np.ndarray     # eig(A - A L C)


def observer_lqr_design(model: control.StateSpace, period_s: float, weights: LqrWeights, noise: PreviewParams, *,
                        wheel_measured: bool, measurement_std: np.ndarray) -> ObserverLqrDesign:
    """The LQR and its observer on ``model`` (module docstring), as a discrete compensator at ``period_s``.

    ``noise``: the observer's process noise (:func:`foma_control.observer.process_noise`);
    ``measurement_std``: per error [SI]; ``wheel_measured``: the road-wheel angle error is used (SIL).
    """
    sampled = control.c2d(model, period_s, method="zoh")
    a = np.asarray(sampled.A)
    b = np.asarray(sampled.B)[:, :1]
    b_load = np.asarray(sampled.B)[:, 1:]
    c = np.asarray(model.C).copy()
    if not wheel_measured:
        c[E_WHEEL, :] = 0.0
    q = c.T @ np.diag(error_weights(weights)) @ c
    r = np.array([[1.0 / weights.max_correction_rad ** 2]])
    k, _, poles = control.dlqr(a, b, q, r)
    k = np.asarray(k).reshape(1, -1)
    l_gain = kalman_gain(a, c, process_noise(b[:, 0], b_load, noise), measurement_std, wheel_measured)
    n = a.shape[0]
    estimate = np.eye(n) - l_gain @ c
    a_k = a - b @ k
    ctrl = control.ss(a_k @ estimate, a_k @ l_gain, -k @ estimate, -k @ l_gain, period_s,
                      states=[f"{s}_prior" for s in model.state_labels], inputs=list(ERROR_NAMES),
                      outputs=["correction_rad"], name="foma_lqr")
    observer_poles = np.linalg.eigvals(a - a @ l_gain @ c)
    return ObserverLqrDesign(ctrl, k.reshape(-1), b[:, 0].copy(), l_gain, tuple(model.state_labels), np.asarray(poles),
                     observer_poles)
