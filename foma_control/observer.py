"""State estimation for the FOMA designs: the steady-state Kalman filter on the measured errors.

The error model is ``z_{j+1} = A z_j + B u_j + (loads)``, ``e_j = C z_j + noise``. The filter runs in
current-estimate form, ``z_hat_j = z_prior_j + L (e_j - C z_prior_j)``,
``z_prior_{j+1} = A z_hat_j + B u_j``, with the gain of the dual Riccati equation. Process noise:
the load inputs (force, moments) and the correction channel, each a standard deviation per tick;
measurement noise: per error.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_discrete_are

from foma_control.design import E_WHEEL, N_ERRORS

#: smallest measurement standard deviation the observer assumes [SI]: keeps its covariance regular
MIN_MEASUREMENT_STD = 1e-6


def process_noise(b: np.ndarray, b_load: np.ndarray, params) -> np.ndarray:
    """Process-noise covariance per tick from the loads' and the correction's standard deviations
    (``params``: :class:`foma_control.params.PreviewParams`)."""
    loads = [params.observer_force_n, params.observer_moment_nm, params.observer_moment_nm]
    g = np.hstack([b_load @ np.diag(loads[: b_load.shape[1]]), (b * params.observer_correction_rad).reshape(-1, 1)])
    return g @ g.T + np.eye(b.shape[0]) * 1e-14


def kalman_gain(a: np.ndarray, c: np.ndarray, w: np.ndarray, measurement_std: np.ndarray,
                wheel_measured: bool) -> np.ndarray:
    """Current-estimate gain ``L`` (n x N_ERRORS; the wheel column zero when not measured)."""
    rows = [i for i in range(N_ERRORS) if wheel_measured or i != E_WHEEL]
    cm = c[rows]
    v = np.diag(np.square(np.maximum(np.asarray(measurement_std, dtype=float)[rows], MIN_MEASUREMENT_STD)))
    sigma = solve_discrete_are(a.T, cm.T, w, v)  # prior covariance
    gain = np.zeros((a.shape[0], N_ERRORS))
    gain[:, rows] = sigma @ cm.T @ np.linalg.inv(cm @ sigma @ cm.T + v)
    return gain

