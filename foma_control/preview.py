"""Receding-horizon FOMA: an LQ preview controller of the known recoil loads, with a state observer.

Design model: the error dynamics of the nominal linear vehicle and actuator model
(:func:`foma_control.design.loaded_nominal_model` or :func:`foma_control.design.nominal_model`) at the
FOMA period ``T`` (zero-order hold), ``z_{j+1} = A z_j + B u_j + d_j`` with ``d_j`` the state increment
the recoil loads cause over tick ``j`` (:func:`disturbance_increments`). The input-rate penalty uses the
augmented state ``x = [z; u_{j-1}]`` and the input ``v_j = u_j - u_{j-1}``:

    x_{j+1} = Phi x_j + Gam v_j + E d_j,   J = sum x' Q x + r_v v^2,   Q = blkdiag(C' W C, r_u)

with ``W`` the (Bryson) weights of yaw-rate, heading and lateral errors. With the Riccati solution
``P``, ``S = r_v + Gam' P Gam``, ``K = S^-1 Gam' P Phi`` and ``A_cl = Phi - Gam K``, the minimiser of
the infinite-horizon cost for a known disturbance sequence is

    v_j = -K x_j - S^-1 Gam' h_j,   h_j = sum_{k >= 0} (A_cl')^k P E d_{j+k} = P E d_j + A_cl' h_{j+1}

(:func:`preview_terms`: the backward recursion over the whole announced schedule, before time zero).
Before the first round's announced tick, while nothing has fired, the term is its mean over a prior on
the fire time (:func:`prior_terms`): ``h`` is linear in ``d``, so this is the term of the prior's mean
disturbance: with ``P`` the same for every fire time and the states the same until the fired signal,
the minimiser of the expected cost-to-go ``x'Px + 2x'E[g]`` when the waiting after the announced tick
follows the posterior (the runtime's waiting mode replaces it there).
The law is re-evaluated every FOMA tick from the estimated state; the correction is limited in rate,
then angle, by the runtime (:func:`foma_control.runtime.controller_step`). The state is estimated by a
steady-state Kalman filter (current-estimate form) on the measured errors, driven by the applied
correction and the disturbance increments the fire control expects; the model carries an unmodelled
yaw moment as a slowly decaying state (:func:`with_moment_bias`), which the filter estimates and the law
counters as it would a known load (a plant off the design vehicle turns more or less under the same
correction than the model predicts).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.linalg import solve_discrete_are

from foma_control.design import E_HEADING, E_LATERAL, E_YAW_RATE, N_ERRORS
from foma_control.observer import kalman_gain, process_noise

#: the state :func:`with_moment_bias` adds: an unmodelled yaw moment [N m]
BIAS_STATE = "yaw_moment_bias_nm"
#: the yaw-moment load input of the design models
MOMENT_INPUT = "disturbance_mz_nm"


@dataclass(frozen=True)
class PreviewDesign:
    """The discrete design model, the law's gains and the observer (SI; rows of ``c`` = error order)."""

    a: np.ndarray          # (n, n) error dynamics at the FOMA period
    b: np.ndarray          # (n,) correction input
    c: np.ndarray          # (N_ERRORS, n) errors from the state (wheel row zero when not measured)
    gain: np.ndarray       # (n + 1,) K on [z; u_prev]
    preview_row: np.ndarray  # (n + 1,) S^-1 Gam': v gets -preview_row @ h
    closed_loop: np.ndarray  # (n + 1, n + 1) A_cl'
    riccati: np.ndarray    # (n + 1, n + 1) P
    observer_gain: np.ndarray  # (n, N_ERRORS) Kalman gain of the current-estimate form
    period_s: float
    state_labels: tuple[str, ...]

    @property
    def spectral_radius(self) -> float:
        """Largest closed-loop pole radius of the law and of the observer error (z-plane); with a
        :data:`BIAS_STATE` its own decay ``exp(-T/tau)`` is among the law's poles (the correction cannot move it)."""
        law = np.abs(np.linalg.eigvals(self.closed_loop)).max()
        obs = np.abs(np.linalg.eigvals(self.a - self.a @ self.observer_gain @ self.c)).max()
        return float(max(law, obs))

    @property
    def law_spectral_radius(self) -> float:
        """Largest pole radius of the law's closed loop without the :data:`BIAS_STATE` (z-plane): the bias
        evolves on its own, so its row and column split off and the rest are the poles the law places."""
        keep = [i for i, s in enumerate(self.state_labels) if s != BIAS_STATE]
        keep.append(self.closed_loop.shape[0] - 1)  # the last correction, the law's own state
        return float(np.abs(np.linalg.eigvals(self.closed_loop[np.ix_(keep, keep)])).max())


def with_moment_bias(model: control.StateSpace, time_constant_s: float) -> control.StateSpace:
    """``model`` (continuous, a :data:`MOMENT_INPUT` among its inputs) with one more state, an unmodelled
    yaw moment ``m`` [N m] acting as that input does and decaying with ``time_constant_s`` (``m' = -m/tau``;
    no input drives it: the observer estimates it from its process noise). Outputs and inputs unchanged."""
    a, b, c, d = (np.asarray(x, dtype=float) for x in (model.A, model.B, model.C, model.D))
    n = a.shape[0]
    moment = list(model.input_labels).index(MOMENT_INPUT)
    aa = np.zeros((n + 1, n + 1))
    aa[:n, :n] = a
    aa[:n, n] = b[:, moment]
    aa[n, n] = -1.0 / time_constant_s
    bb = np.vstack([b, np.zeros((1, b.shape[1]))])
    return control.ss(aa, bb, np.hstack([c, np.zeros((c.shape[0], 1))]), d,
                      states=list(model.state_labels) + [BIAS_STATE], inputs=list(model.input_labels),
                      outputs=list(model.output_labels))


def augmented(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Phi, Gam, E) of the augmented model ``x = [z; u_prev]``, input ``v = u - u_prev``."""
    n = a.shape[0]
    phi = np.zeros((n + 1, n + 1))
    phi[:n, :n] = a
    phi[:n, n] = b
    phi[n, n] = 1.0
    gam = np.zeros(n + 1)
    gam[:n] = b
    gam[n] = 1.0
    e = np.vstack([np.eye(n), np.zeros((1, n))])
    return phi, gam, e


def state_weight(c: np.ndarray, weights) -> np.ndarray:
    """``C' W C`` for the yaw-rate, heading and lateral errors (``weights``: the Bryson scales)."""
    w = np.zeros(N_ERRORS)
    w[E_YAW_RATE] = 1.0 / weights.yaw_rate_scale_rad_s ** 2
    w[E_HEADING] = 1.0 / weights.heading_scale_rad ** 2
    w[E_LATERAL] = 1.0 / weights.lateral_scale_m ** 2
    return c.T @ np.diag(w) @ c


def preview_design(model: control.StateSpace, period_s: float, weights, *, wheel_measured: bool,
                   measurement_std: np.ndarray) -> PreviewDesign:
    """The law (DARE on the augmented model) and the observer (DARE of the dual) for ``model``.

    ``model``: continuous, inputs ``[correction, loads...]``, outputs in the order of the errors.
    ``weights``: :class:`foma_control.params.PreviewParams` (a state :data:`BIAS_STATE`, from
    :func:`with_moment_bias`, gets its ``moment_bias_noise_nm`` per tick). ``measurement_std``: per error, the
    standard deviation of its measurement [SI] (:func:`foma_control.observer.kalman_gain`).
    """
    sampled = control.c2d(model, period_s, method="zoh")
    a = np.asarray(sampled.A)
    b = np.asarray(sampled.B)[:, 0].copy()
    b_load = np.asarray(sampled.B)[:, 1:]
    c = np.asarray(model.C).copy()
    if not wheel_measured:
        c[4, :] = 0.0
    n = a.shape[0]
    phi, gam, _ = augmented(a, b)
    q = np.zeros((n + 1, n + 1))
    q[:n, :n] = state_weight(c, weights)
    q[n, n] = 1.0 / weights.correction_scale_rad ** 2
    r = np.array([[1.0 / weights.correction_step_scale_rad ** 2]])
    p = solve_discrete_are(phi, gam.reshape(-1, 1), q, r)
    s = float(r[0, 0] + gam @ p @ gam)
    gain = (gam @ p @ phi) / s
    a_cl = phi - np.outer(gam, gain)
    noise = process_noise(b, b_load, weights)
    if BIAS_STATE in model.state_labels:
        k = list(model.state_labels).index(BIAS_STATE)
        noise[k, k] += weights.moment_bias_noise_nm ** 2
    l_full = kalman_gain(a, c, noise, measurement_std, wheel_measured)
    return PreviewDesign(a=a, b=b, c=c, gain=gain, preview_row=gam / s, closed_loop=a_cl.T.copy(), riccati=p,
                         observer_gain=l_full, period_s=period_s, state_labels=tuple(model.state_labels))


def disturbance_increments(design: PreviewDesign, xd: np.ndarray) -> np.ndarray:
    """``d_j = xd_{j+1} - A xd_j`` (rows: FOMA ticks; the last row zero) from the open-loop disturbance
    response ``xd`` at the FOMA ticks: exact for the linear model's response to the same loads."""
    d = np.zeros_like(xd)
    d[:-1] = xd[1:] - xd[:-1] @ design.a.T
    return d


def preview_terms(design: PreviewDesign, d: np.ndarray) -> np.ndarray:
    """``S^-1 Gam' h_j`` per FOMA tick (the preview part of ``v_j``, to be subtracted) for the whole
    known increment sequence ``d`` (zero after its end), by the backward recursion of ``h``."""
    n_t, n = d.shape
    p_e = design.riccati[:, :n]
    h = np.zeros(n + 1)
    out = np.zeros(n_t)
    for j in range(n_t - 1, -1, -1):
        h = p_e @ d[j] + design.closed_loop @ h
        out[j] = design.preview_row @ h
    return out


def prior_terms(design: PreviewDesign, d: np.ndarray, late_share: float, window_ticks: int) -> np.ndarray:
    """The first event's preview terms as the mean over a prior on its fire time (read before its
    announced tick while no round has fired): :func:`preview_terms` of the prior's mean increments,
    ``(1 - late_share)`` times the announced ``d`` plus ``late_share`` spread evenly over ``d`` delayed by
    1 to ``window_ticks`` ticks (the confirmation window; the delayed rows past the end dropped, as
    :func:`preview_terms` drops every increment after the run). Without a late share: ``preview_terms``."""
    if late_share == 0.0 or window_ticks <= 0:
        return preview_terms(design, d)
    mean = (1.0 - late_share) * d
    for s in range(1, window_ticks + 1):
        mean[s:] += late_share / window_ticks * d[:-s]
    return preview_terms(design, mean)
