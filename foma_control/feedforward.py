"""Fire-control feedforward: a corrective road-wheel profile planned from the known shots.

The fire-control computer knows each shot's time, the turret azimuth and elevation and the recoil
force history before the trigger is pulled. :func:`plan_feedforward` turns that knowledge into a
correction profile ``f_j`` (one value per FOMA tick, added to the feedback's output) by linear
least squares on the variant's linear design model (on the SIL actuator
:func:`foma_control.design.loaded_nominal_model`, else :func:`foma_control.design.nominal_model`; with
tyre relaxation and roll as the vehicle has them), through the closed loop with the variant's feedback
controller, so that feedforward and feedback do not fight:

    z_{j+1} = A z_j + B u_j,   e_j = C_e (x_d,j + z_j),   u_j = C_c xc_j + D_c e_j + f_j,
    xc_{j+1} = A_c xc_j + B_c e_j + B_f f_j

(``B_f``: an observer's input of the applied correction, zero for the PID and the static LQR)
with ``x_d`` the open-loop response of the linear vehicle to the recoil loads on the base step grid
(inputs linearly interpolated between grid points, exact for the piecewise-linear pulses of the
catalogue: the discretisation of python-control's ``forced_response``, compiled,
:func:`disturbance_response`) and ``(A, B)`` the zero-order-hold model at the FOMA period.
The errors are linear in ``f``: ``e = e_0 + G f`` with ``G`` the (Toeplitz) impulse response. The
profile minimises ``sum (e_r/s_r)^2 + (e_psi/s_psi)^2 + (e_y/s_y)^2 + (f/s_f)^2 + (df/s_df)^2``
with ``|f| <= angle limit`` (scipy ``lsq_linear``), from ``lead_s`` before the first shot.

The normal-equation matrix depends on the model, the controller and the weights but not on the
loads, so its Cholesky factor is kept for the last few plans (:func:`_gram_factor`): a sweep over
azimuth, elevation or gun reuses it.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from dataclasses import dataclass

import control
import numpy as np
from scipy.linalg import cho_factor, cho_solve, expm, toeplitz
from scipy.optimize import lsq_linear

from foma_control.design import E_HEADING, E_LATERAL, E_YAW_RATE, N_ERRORS
from foma_control.params import FeedforwardParams
from scenarios.core.jit import kernel, njit


@dataclass(frozen=True)
class FeedforwardPlan:
    """The profile (rad, one value per FOMA tick over the whole run) and predicted peak errors.

    ``closed_loop``: (phi, gam_f, out_e) of the design model closed with the feedback at the FOMA
    period, from which :func:`withdrawal_profile` re-plans; ``horizon_ticks``: the plan's horizon;
    ``arm_tick``: the FOMA tick of the first announced round (:func:`tick_at_or_after`).
    """

    profile_rad: np.ndarray
    first_tick: int
    last_tick: int
    predicted_peak_without: dict[str, float]
    predicted_peak_with: dict[str, float]
    closed_loop: tuple[np.ndarray, np.ndarray, np.ndarray]
    horizon_ticks: int
    arm_tick: int


def tick_at_or_after(time_s: float, period_s: float) -> int:
    """The first FOMA tick at or after ``time_s`` (1e-9 of a period of slack for round-off)."""
    return int(np.ceil(time_s / period_s - 1e-9))


def _closed_loop(a, b, ce, ctrl, applied_b=None):
    """The design model ``(a, b)`` with errors ``ce`` closed with ``ctrl``: (phi, gam_w, gam_f, out_e, out_u,
    d_c). ``applied_b``: the controller state's input of the feedforward (an observer sees the applied
    correction, :class:`foma_control.runtime.ControllerNumeric`; None: none)."""
    ac, bc, cc, dc = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    nx, nc = a.shape[0], ac.shape[0] if ctrl.nstates else 0
    if nc == 0:
        ac, bc, cc = np.zeros((0, 0)), np.zeros((0, N_ERRORS)), np.zeros((1, 0))
    b_f = np.zeros((nc, 1)) if applied_b is None else np.asarray(applied_b, dtype=float).reshape(nc, 1)
    phi = np.zeros((nx + nc, nx + nc))
    phi[:nx, :nx] = a + b @ dc @ ce
    phi[:nx, nx:] = b @ cc
    phi[nx:, :nx] = bc @ ce
    phi[nx:, nx:] = ac
    gam_w = np.vstack([b @ dc, bc])
    gam_f = np.vstack([b, b_f])
    out_e = np.hstack([ce, np.zeros((N_ERRORS, nc))])
    out_u = np.hstack([dc @ ce, cc])
    return phi, gam_w, gam_f, out_e, out_u, dc


@kernel
def _foh_recurrence(ad, bd0, bd1, u, x):
    """``x[k+1] = ad x[k] + bd0 u[k] + bd1 u[k+1]`` from ``x[0]`` (rows = steps), in place."""
    n, m = ad.shape[0], bd0.shape[1]
    for k in range(u.shape[0] - 1):
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += ad[i, j] * x[k, j]
            for j in range(m):
                acc += bd0[i, j] * u[k, j] + bd1[i, j] * u[k + 1, j]
            x[k + 1, i] = acc


def disturbance_response(model: control.StateSpace, base_step_s: float, loads: np.ndarray) -> np.ndarray:
    """Open-loop state response from rest (rows = base ticks) of ``model`` to its inputs after the
    first, ``loads`` (rows = ticks ``k * base_step_s``), linearly interpolated between ticks.

    The discretisation of python-control's ``forced_response`` for a continuous system (the matrix
    exponential of ``[[A h, B h, 0], [0, 0, I], [0, 0, 0]]``), with the recurrence compiled: 1 ms
    instead of 0.1 s for 10 000 ticks; ``tests/test_foma_feedforward_solver.py`` compares the two.
    """
    a = np.asarray(model.A, dtype=float)
    b = np.asarray(model.B, dtype=float)[:, 1:]
    n, m = b.shape
    h = base_step_s
    block = np.zeros((n + 2 * m, n + 2 * m))
    block[:n, :n] = a * h
    block[:n, n:n + m] = b * h
    block[n:n + m, n + m:] = np.eye(m)
    e = expm(block)
    ad = np.ascontiguousarray(e[:n, :n])
    bd1 = np.ascontiguousarray(e[:n, n + m:])
    bd0 = np.ascontiguousarray(e[:n, n:n + m] - bd1)
    x = np.zeros((loads.shape[0], n))
    _foh_recurrence(ad, bd0, bd1, np.ascontiguousarray(loads, dtype=float), x)
    return x


@njit
def _closed_loop_errors(phi, gam_w, out_e, w, xi0, e):
    """Errors ``e[j] = w[j] + out_e xi_j`` of the closed loop ``xi_{j+1} = phi xi_j + gam_w w_j``
    from ``xi_0 = xi0`` (rows of ``w`` and ``e`` = FOMA ticks)."""
    n = phi.shape[0]
    ne = out_e.shape[0]
    xi = xi0.copy()
    nxt = np.zeros(n)
    for j in range(w.shape[0]):
        for r in range(ne):
            acc = w[j, r]
            for c in range(n):
                acc += out_e[r, c] * xi[c]
            e[j, r] = acc
        for r in range(n):
            acc = 0.0
            for c in range(n):
                acc += phi[r, c] * xi[c]
            for c in range(ne):
                acc += gam_w[r, c] * w[j, c]
            nxt[r] = acc
        for r in range(n):
            xi[r] = nxt[r]


def _stacked_system(g, e0, scales, nv, params, n_prefix):
    """The least-squares system ``mat @ f ~ vec`` (rows: scaled errors, the misfire's errors of the first
    ``n_prefix`` values, effort, effort steps)."""
    blocks, rhs = [], []
    for idx, scale in scales.items():
        blocks.append(toeplitz(g[:, idx], np.zeros(nv)) / scale)
        rhs.append(-e0[:, idx] / scale)
    if params.misfire_weight > 0.0 and n_prefix > 0:
        root = np.sqrt(params.misfire_weight)
        for idx, scale in scales.items():
            block = np.zeros((g.shape[0], nv))
            block[:, :n_prefix] = toeplitz(g[:, idx], np.zeros(n_prefix)) * root / scale
            blocks.append(block)
            rhs.append(np.zeros(g.shape[0]))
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


def _solve_normal_equations(g, e0, scales, nv, params, n_prefix):
    """The unbounded least-squares profile from the normal equations, by Cholesky.

    Same minimiser as ``lstsq`` on :func:`_stacked_system` (the effort rows make the matrix full
    rank; its condition number is 12-19 on the flagship, so squaring it costs nothing measurable:
    the profiles agree to 1e-12 of their peak, ``tests/test_foma_feedforward_solver.py``). The Gram
    matrix of each Toeplitz block comes from :func:`toeplitz_gram` without forming the block:
    0.9 s per plan with ``lstsq`` (5 800 x 800), a few ms here.
    """
    rhs = np.zeros(nv)
    for idx, scale in scales.items():
        col = np.ascontiguousarray(g[:, idx])
        rhs -= toeplitz_transpose_apply(col, np.ascontiguousarray(e0[:, idx]), nv) / scale ** 2
    return cho_solve(_gram_factor(g, scales, nv, params, n_prefix), rhs)


#: Cholesky factors of the last plans' normal-equation matrices, by a digest of what they depend on
_FACTORS: OrderedDict[str, tuple[np.ndarray, bool]] = OrderedDict()
_FACTORS_KEPT = 4


def _gram_factor(g, scales, nv, params, n_prefix) -> tuple[np.ndarray, bool]:
    """Cholesky factor (``cho_factor``, lower) of the normal-equation matrix, reused when the
    impulse response ``g``, the weights and the horizon are those of a recent plan.

    The misfire term adds ``w_m`` times the errors' Gram matrix of the first ``n_prefix`` values: the
    columns of a Toeplitz block are shifted copies, so that is the top-left block of the same Gram."""
    digest = hashlib.sha256(np.ascontiguousarray(g).tobytes())
    digest.update(repr((sorted(scales.items()), nv, params.correction_scale_rad,
                        params.correction_step_scale_rad, params.misfire_weight, n_prefix)).encode())
    key = digest.hexdigest()
    if key in _FACTORS:
        _FACTORS.move_to_end(key)
        return _FACTORS[key]
    gram = np.zeros((nv, nv))
    for idx, scale in scales.items():
        gram += toeplitz_gram(np.ascontiguousarray(g[:, idx]), nv) / scale ** 2
    if params.misfire_weight > 0.0 and n_prefix > 0:
        gram[:n_prefix, :n_prefix] += params.misfire_weight * gram[:n_prefix, :n_prefix]
    # effort (identity) and effort steps (first difference D: D.T D is tridiagonal)
    diag = np.full(nv, 1.0 / params.correction_scale_rad ** 2)
    s2 = 1.0 / params.correction_step_scale_rad ** 2
    dtd = np.full(nv, 2.0 * s2)
    dtd[-1] = s2
    gram[np.arange(nv), np.arange(nv)] += diag + dtd
    off = np.arange(nv - 1)
    gram[off, off + 1] -= s2
    gram[off + 1, off] -= s2
    factor = cho_factor(gram, lower=True)
    _FACTORS[key] = factor
    while len(_FACTORS) > _FACTORS_KEPT:
        _FACTORS.popitem(last=False)
    return factor


def plan_feedforward(model: control.StateSpace, controller: control.StateSpace, base_step_s: float,
                     ticks_per_period: int, loads: np.ndarray, shot_times_s: np.ndarray, *,
                     params: FeedforwardParams, angle_limit_rad: float, wheel_error_used: bool,
                     controller_applied_b: np.ndarray | None = None) -> FeedforwardPlan:
    """Plan the profile; ``loads`` holds the disturbance inputs of ``model`` (columns after the
    first input) on the base grid ``k * base_step_s``, ``k = 0..n-1``; the FOMA ticks are every
    ``ticks_per_period`` base ticks. ``controller_applied_b``: the controller's observer input of the
    applied correction (:class:`foma_control.runtime.ControllerNumeric`; None: a controller without)."""
    period = base_step_s * ticks_per_period
    xd = disturbance_response(model, base_step_s, loads)[::ticks_per_period]
    n_f = xd.shape[0]
    sampled = control.c2d(model[:, 0], period, method="zoh")
    a, b = np.asarray(sampled.A), np.asarray(sampled.B)
    ce = np.asarray(model.C).copy()
    if not wheel_error_used:
        ce[4, :] = 0.0
    phi, gam_w, gam_f, out_e, out_u, dc = _closed_loop(a, b, ce, controller, controller_applied_b)

    # baseline: feedback only
    w = np.ascontiguousarray(xd @ ce.T)
    e0 = np.empty((n_f, N_ERRORS))
    _closed_loop_errors(phi, gam_w, out_e, w, np.zeros(phi.shape[0]), e0)

    first = int(np.floor((shot_times_s.min() - params.lead_s) / period + 1e-9))
    first = max(first, 0)
    n_h = int(round(params.horizon_s / period))
    last_var = min(n_f, int(np.ceil(shot_times_s.max() / period - 1e-9)) + n_h)
    last_obj = min(n_f, last_var + n_h)
    nv, no = last_var - first, last_obj - first
    # impulse response of the errors to a unit f at tick 0
    closed = (phi, np.ascontiguousarray(gam_f[:, 0]), out_e)
    g = error_impulse_response(closed, no)

    scales = _error_scales(params)
    # the misfire: the values played before the plan is withdrawn at the announced tick
    arm = tick_at_or_after(float(shot_times_s.min()), period)
    n_prefix = int(np.clip(arm - first, 0, nv))
    x = _solve_normal_equations(g, e0[first:last_obj], scales, nv, params, n_prefix)
    if np.abs(x).max() > angle_limit_rad:  # the bound is active: bounded least squares on the full matrix
        mat, vec = _stacked_system(g, e0[first:last_obj], scales, nv, params, n_prefix)
        x = lsq_linear(mat, vec, bounds=(-angle_limit_rad, angle_limit_rad), method="bvls", tol=1e-12).x
    f = np.zeros(n_f)
    f[first:last_var] = x
    e_with = e0[first:last_obj] + np.stack([np.convolve(g[:, i], x)[:no] for i in range(N_ERRORS)], axis=1)

    def peaks(e: np.ndarray) -> dict[str, float]:
        return {"yaw_rate_rad_s": float(np.abs(e[:, E_YAW_RATE]).max()),
                "heading_rad": float(np.abs(e[:, E_HEADING]).max()),
                "lateral_m": float(np.abs(e[:, E_LATERAL]).max())}

    return FeedforwardPlan(f, first, last_var, peaks(e0[first:last_obj]), peaks(e_with), closed, n_h, arm)


def _error_scales(params: FeedforwardParams) -> dict[int, float]:
    """The plan's weighted errors and their scales (yaw rate, heading, lateral offset)."""
    return {E_YAW_RATE: params.yaw_rate_scale_rad_s, E_HEADING: params.heading_scale_rad,
            E_LATERAL: params.lateral_scale_m}


def error_impulse_response(closed_loop: tuple[np.ndarray, np.ndarray, np.ndarray], n: int) -> np.ndarray:
    """Errors (rows: FOMA ticks 0..n-1) of the closed loop (phi, gam_f, out_e) to a unit correction at tick 0."""
    phi, gam_f, out_e = closed_loop
    g = np.zeros((n, N_ERRORS))
    _closed_loop_errors(phi, np.zeros((phi.shape[0], N_ERRORS)), out_e, np.zeros((n - 1, N_ERRORS)), gam_f, g[1:])
    return g


def withdrawal_profile(plan: FeedforwardPlan, arm_tick: int, *, params: FeedforwardParams,
                       angle_limit_rad: float) -> np.ndarray:
    """The correction (rad, one value per FOMA tick) when the announced shot does not come.

    Played until the withdrawal: the plan up to ``arm_tick`` (the announced shot's tick). From there a
    new profile over the plan's horizon undoes what that prefix did to the (shot-free) vehicle: the
    plan's least squares (:func:`_stacked_system`: scaled yaw-rate, heading and lateral errors over two
    horizons, effort and effort steps, the first step counted from the last played value), bounded by
    the angle limit.
    """
    f = plan.profile_rad
    n_f = f.size
    first = plan.first_tick
    start = min(max(arm_tick, first), n_f)
    out = np.zeros(n_f)
    out[first:start] = f[first:start]
    n_c = min(plan.horizon_ticks, n_f - start)
    if n_c <= 0:
        return out
    n_obj = min(2 * plan.horizon_ticks, n_f - start)
    g = error_impulse_response(plan.closed_loop, start + n_obj - first + 1)
    played = out[first:start]
    scales = _error_scales(params)
    # errors at ticks start..start+n_obj-1 from the played prefix (a convolution of the impulse response)
    e_prefix = np.zeros((n_obj, N_ERRORS))
    if played.size:
        for idx in scales:
            e_prefix[:, idx] = np.convolve(g[:, idx], played)[start - first:start - first + n_obj]
    mat, vec = _stacked_system(g[:n_obj], e_prefix, scales, n_c, params, 0)
    if played.size:  # the first step counted from the last played value
        vec[-n_c] = played[-1] / params.correction_step_scale_rad
    x = np.linalg.lstsq(mat, vec, rcond=None)[0]
    if np.abs(x).max() > angle_limit_rad:
        x = lsq_linear(mat, vec, bounds=(-angle_limit_rad, angle_limit_rad), method="bvls", tol=1e-12).x
    out[start:start + n_c] = x
    return out
