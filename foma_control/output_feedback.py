"""The LQR on the SIL actuator as an output-feedback compensator: state feedback on the steady-state Kalman
estimate, under the feedforward plan and feedback-only (the static LQR of the ideal actuator:
:func:`foma_control.design.lqr_design`).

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

With a correction-step maximum (``max_step_rad``, the feedback-only LQR) the law weighs the correction's
step per tick instead of the correction alone, as the receding-horizon law does
(:func:`foma_control.preview.augmented`): design state ``[z; u_{j-1}]``, input ``v_j = u_j - u_{j-1}``,
``K = [K_z, k_u]`` from ``dlqr(Phi, Gam, blkdiag(C' W C, r), 1/max_step^2)``, and
``u_j = (1 - k_u) u_{j-1} - K_z z_hat_j``. The compensator's state is ``[x; u_{j-1}]``; its last row
holds the law's correction, and ``applied_b = [B; 1]`` makes both the prediction and the held correction
follow the applied one. The closed loop has the poles of ``Phi - Gam K`` and of ``A - A L C``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from foma_control.design import E_WHEEL, ERROR_NAMES, error_weights
from foma_control.observer import kalman_gain, process_noise
from foma_control.params import LqrWeights, PreviewParams
from foma_control.preview import augmented


@dataclass(frozen=True)
class ObserverLqrDesign:
    """Result of :func:`observer_lqr_design`: the compensator, the state-feedback and observer gains, the
    poles (z-plane)."""

    controller: control.StateSpace
    gain: np.ndarray            # K (n,) on the design model's states; (n + 1,) on [z; u_prev] with a step maximum
    applied_b: np.ndarray       # the compensator's input of the applied correction: B (n,), or [B; 1]
    observer_gain: np.ndarray   # L (n, N_ERRORS), the wheel column zero when the wheel is not measured
    design_states: tuple[str, ...]
    closed_loop_poles: np.ndarray  # eig(A - B K), or eig(Phi - Gam K)
    observer_poles: np.ndarray     # eig(A - A L C)


def observer_lqr_design(model: control.StateSpace, period_s: float, weights: LqrWeights, noise: PreviewParams, *,
                        wheel_measured: bool, measurement_std: np.ndarray,
                        max_step_rad: float | None = None) -> ObserverLqrDesign:
    """The LQR and its observer on ``model`` (module docstring), as a discrete compensator at ``period_s``.

    ``noise``: the observer's process noise (:func:`foma_control.observer.process_noise`);
    ``measurement_std``: per error [SI]; ``wheel_measured``: the road-wheel angle error is used (SIL);
    ``max_step_rad``: Bryson maximum of the correction's step per tick [rad] (None: the correction alone
    is weighed, no step state).
    """
    sampled = control.c2d(model, period_s, method="zoh")
    a = np.asarray(sampled.A)
    b = np.asarray(sampled.B)[:, :1]
    b_load = np.asarray(sampled.B)[:, 1:]
    c = np.asarray(model.C).copy()
    if not wheel_measured:
        c[E_WHEEL, :] = 0.0
    n = a.shape[0]
    q = c.T @ np.diag(error_weights(weights)) @ c
    r_u = 1.0 / weights.max_correction_rad ** 2
    l_gain = kalman_gain(a, c, process_noise(b[:, 0], b_load, noise), measurement_std, wheel_measured)
    estimate = np.eye(n) - l_gain @ c
    observer_poles = np.linalg.eigvals(a - a @ l_gain @ c)
    states = [f"{s}_prior" for s in model.state_labels]
    if max_step_rad is None:
        k, _, poles = control.dlqr(a, b, q, np.array([[r_u]]))
        k = np.asarray(k).reshape(1, -1)
        a_k = a - b @ k
        ctrl = control.ss(a_k @ estimate, a_k @ l_gain, -k @ estimate, -k @ l_gain, period_s, states=states,
                          inputs=list(ERROR_NAMES), outputs=["correction_rad"], name="foma_lqr")
        return ObserverLqrDesign(ctrl, k.reshape(-1), b[:, 0].copy(), l_gain, tuple(model.state_labels),
                                 np.asarray(poles), observer_poles)
    phi, gam, _ = augmented(a, b[:, 0])
    q_aug = np.zeros((n + 1, n + 1))
    q_aug[:n, :n] = q
    q_aug[n, n] = r_u
    k, _, poles = control.dlqr(phi, gam.reshape(-1, 1), q_aug, np.array([[1.0 / max_step_rad ** 2]]))
    k = np.asarray(k).reshape(-1)
    # u_j = c_x x + c_u u_prev + d e: the law on the corrected estimate z_hat = (I - L C) x + L e
    c_x = -k[:n] @ estimate
    c_u = 1.0 - k[n]
    d = -k[:n] @ l_gain
    out_row = np.concatenate([c_x, [c_u]])
    a_c = np.zeros((n + 1, n + 1))
    a_c[:n, :n] = a @ estimate
    a_c[:n] += np.outer(b[:, 0], out_row)
    a_c[n] = out_row
    b_c = np.vstack([a @ l_gain + np.outer(b[:, 0], d), d])
    ctrl = control.ss(a_c, b_c, out_row.reshape(1, -1), d.reshape(1, -1), period_s,
                      states=states + ["correction_prev_rad"], inputs=list(ERROR_NAMES), outputs=["correction_rad"],
                      name="foma_lqr")
    return ObserverLqrDesign(ctrl, k, np.concatenate([b[:, 0], [1.0]]), l_gain,
                             tuple(model.state_labels) + ("correction_prev_rad",), np.asarray(poles), observer_poles)
