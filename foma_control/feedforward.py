"""Fire-control feedforward: a corrective road-wheel profile planned from the known shots.

The fire-control computer knows each shot's time, the turret azimuth and elevation and the recoil
force history before the trigger is pulled. :func:`plan_feedforward` turns that knowledge into a
correction profile ``f_j`` (one value per FOMA tick, added to the feedback's output) by linear
least squares on the nominal linear model (:func:`foma_control.design.nominal_model`, with tyre
relaxation and roll as the vehicle has them), through the closed loop with the variant's feedback
controller, so that feedforward and feedback do not fight:

    z_{j+1} = A z_j + B u_j,   e_j = C_e (x_d,j + z_j),   u_j = C_c xc_j + D_c e_j + f_j,
    xc_{j+1} = A_c xc_j + B_c e_j

with ``x_d`` the open-loop response of the linear vehicle to the recoil loads (computed on the base
step grid with python-control's ``forced_response``, whose linear interpolation is exact for the
piecewise-linear pulses of the catalogue) and ``(A, B)`` the zero-order-hold model at the FOMA period.
The errors are linear in ``f``: ``e = e_0 + G f`` with ``G`` the (Toeplitz) impulse response. The
profile minimises ``sum (e_r/s_r)^2 + (e_psi/s_psi)^2 + (e_y/s_y)^2 + (f/s_f)^2 + (df/s_df)^2``
with ``|f| <= angle limit`` (scipy ``lsq_linear``), from ``lead_s`` before the first shot.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.linalg import cho_factor, cho_solve, toeplitz
from scipy.optimize import lsq_linear

from foma_control.design import E_HEADING, E_LATERAL, E_YAW_RATE, N_ERRORS
from foma_control.params import FeedforwardParams
from scenarios.jit import njit


@dataclass(frozen=True)
class FeedforwardPlan:
    """The profile (rad, one value per FOMA tick over the whole run) and predicted peak errors."""

    profile_rad: np.ndarray
    first_tick: int
    last_tick: int
    predicted_peak_without: dict[str, float]
    predicted_peak_with: dict[str, float]


def _closed_loop(a, b, ce, ctrl):
    ac, bc, cc, dc = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    nx, nc = a.shape[0], ac.shape[0] if ctrl.nstates else 0
    if nc == 0:
        ac, bc, cc = np.zeros((0, 0)), np.zeros((0, N_ERRORS)), np.zeros((1, 0))
    phi = np.zeros((nx + nc, nx + nc))
    phi[:nx, :nx] = a + b @ dc @ ce
    phi[:nx, nx:] = b @ cc
    phi[nx:, :nx] = bc @ ce
    phi[nx:, nx:] = ac
    gam_w = np.vstack([b @ dc, bc])
    gam_f = np.vstack([b, np.zeros((nc, 1))])
    out_e = np.hstack([ce, np.zeros((N_ERRORS, nc))])
    out_u = np.hstack([dc @ ce, cc])
    return phi, gam_w, gam_f, out_e, out_u, dc


def disturbance_response(model: control.StateSpace, base_times_s: np.ndarray, loads: np.ndarray) -> np.ndarray:
    """Open-loop state response (rows = base ticks) of ``model`` to the disturbance inputs ``loads``."""
    resp = control.forced_response(model[:, 1:], timepts=base_times_s, inputs=loads.T, return_states=True)
    return np.asarray(resp.states).T


def _stacked_system(g, e0, scales, nv, params):
    """The least-squares system ``mat @ f ~ vec`` (rows: scaled errors, effort, effort steps)."""
    blocks, rhs = [], []
    for idx, scale in scales.items():
        blocks.append(toeplitz(g[:, idx], np.zeros(nv)) / scale)
        rhs.append(-e0[:, idx] / scale)
    blocks.append(np.eye(nv) / params.correction_scale_rad)
    rhs.append(np.zeros(nv))
    blocks.append((np.eye(nv) - np.eye(nv, k=-1)) / params.correction_step_scale_rad)
    rhs.append(np.zeros(nv))
    return np.vstack(blocks), np.concatenate(rhs)


@njit
def toeplitz_gram(g, nv):
    """``T.T @ T`` for ``T = toeplitz(g, zeros(nv))`` (``len(g)`` x ``nv``, lower triangular) in
    O(nv len(g)): entry (j-d, j) is ``sum_{m < len(g)-j} g[m] g[m+d]``, a running sum over j."""
    no = g.shape[0]
    out = np.zeros((nv, nv))
    for d in range(nv):
        s = 0.0
        m = 0
        for j in range(nv - 1, d - 1, -1):
            top = no - j
            while m < top:
                s += g[m] * g[m + d]
                m += 1
            out[j - d, j] = s
            out[j, j - d] = s
    return out


@njit
def toeplitz_transpose_apply(g, v, nv):
    """``T.T @ v`` for the same ``T``: ``sum_{k >= j} g[k-j] v[k]``."""
    no = g.shape[0]
    out = np.zeros(nv)
    for j in range(nv):
        s = 0.0
        for k in range(j, no):
            s += g[k - j] * v[k]
        out[j] = s
    return out


def _solve_normal_equations(g, e0, scales, nv, params):
    """The unbounded least-squares profile from the normal equations, by Cholesky.

    Same minimiser as ``lstsq`` on :func:`_stacked_system` (the effort rows make the matrix full
    rank; its condition number is 12-19 on the flagship, so squaring it costs nothing measurable:
    the profiles agree to 1e-12 of their peak, ``tests/test_foma_feedforward_solver.py``). The Gram
    matrix of each Toeplitz block comes from :func:`toeplitz_gram` without forming the block:
    0.9 s per plan with ``lstsq`` (5 800 x 800), a few ms here.
    """
    gram = np.zeros((nv, nv))
    rhs = np.zeros(nv)
    for idx, scale in scales.items():
        col = np.ascontiguousarray(g[:, idx])
        gram += toeplitz_gram(col, nv) / scale ** 2
        rhs -= toeplitz_transpose_apply(col, np.ascontiguousarray(e0[:, idx]), nv) / scale ** 2
    # effort (identity) and effort steps (first difference D: D.T D is tridiagonal)
    diag = np.full(nv, 1.0 / params.correction_scale_rad ** 2)
    s2 = 1.0 / params.correction_step_scale_rad ** 2
    dtd = np.full(nv, 2.0 * s2)
    dtd[-1] = s2
    gram[np.arange(nv), np.arange(nv)] += diag + dtd
    off = np.arange(nv - 1)
    gram[off, off + 1] -= s2
    gram[off + 1, off] -= s2
    return cho_solve(cho_factor(gram, lower=True), rhs)


def plan_feedforward(model: control.StateSpace, controller: control.StateSpace, base_step_s: float,
                     ticks_per_period: int, loads: np.ndarray, shot_times_s: np.ndarray,
                     params: FeedforwardParams, angle_limit_rad: float, wheel_error_used: bool) -> FeedforwardPlan:
    """Plan the profile; ``loads`` holds the disturbance inputs of ``model`` (columns after the
    first input) on the base grid ``k * base_step_s``, ``k = 0..n-1``; the FOMA ticks are every
    ``ticks_per_period`` base ticks."""
    n_base = loads.shape[0]
    period = base_step_s * ticks_per_period
    times = np.arange(n_base) * base_step_s
    xd = disturbance_response(model, times, loads)[::ticks_per_period]
    n_f = xd.shape[0]
    sampled = control.c2d(model[:, 0], period, method="zoh")
    a, b = np.asarray(sampled.A), np.asarray(sampled.B)
    ce = np.asarray(model.C).copy()
    if not wheel_error_used:
        ce[4, :] = 0.0
    phi, gam_w, gam_f, out_e, out_u, dc = _closed_loop(a, b, ce, controller)

    # baseline: feedback only
    w = xd @ ce.T
    xi = np.zeros(phi.shape[0])
    e0 = np.empty((n_f, N_ERRORS))
    for j in range(n_f):
        e0[j] = w[j] + out_e @ xi
        xi = phi @ xi + gam_w @ w[j]

    first = int(np.floor((shot_times_s.min() - params.lead_s) / period + 1e-9))
    first = max(first, 0)
    n_h = int(round(params.horizon_s / period))
    last_var = min(n_f, int(np.ceil(shot_times_s.max() / period - 1e-9)) + n_h)
    last_obj = min(n_f, last_var + n_h)
    nv, no = last_var - first, last_obj - first
    # impulse response of the errors to a unit f at tick 0
    g = np.zeros((no, N_ERRORS))
    xi = gam_f[:, 0].copy()
    for j in range(1, no):
        g[j] = out_e @ xi
        xi = phi @ xi

    scales = {E_YAW_RATE: params.yaw_rate_scale_rad_s, E_HEADING: params.heading_scale_rad,
              E_LATERAL: params.lateral_scale_m}
    x = _solve_normal_equations(g, e0[first:last_obj], scales, nv, params)
    if np.abs(x).max() > angle_limit_rad:  # the bound is active: bounded least squares on the full matrix
        mat, vec = _stacked_system(g, e0[first:last_obj], scales, nv, params)
        x = lsq_linear(mat, vec, bounds=(-angle_limit_rad, angle_limit_rad), method="bvls", tol=1e-12).x
    f = np.zeros(n_f)
    f[first:last_var] = x
    e_with = e0[first:last_obj] + np.stack([np.convolve(g[:, i], x)[:no] for i in range(N_ERRORS)], axis=1)

    def peaks(e: np.ndarray) -> dict[str, float]:
        return {"yaw_rate_rad_s": float(np.abs(e[:, E_YAW_RATE]).max()),
                "heading_rad": float(np.abs(e[:, E_HEADING]).max()),
                "lateral_m": float(np.abs(e[:, E_LATERAL]).max())}

    return FeedforwardPlan(f, first, last_var, peaks(e0[first:last_obj]), peaks(e_with))
