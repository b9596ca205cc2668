"""Actuation dead time of a closed-loop rig log, read from its motor voltage with the cascade replayed.

The rig's ECU computes each tick's voltage from the command and its encoder readings (the cascade of the
model's control preset, :func:`steering.control.cascade_step`); the motor gets that voltage ``d`` ticks
later. A log that records, on the controller's ticks, the command, the wheel and column readings and the
applied voltage (:mod:`steering.synthetic_log`'s columns) therefore holds the dead time without a plant
model: the cascade replayed on the logged readings gives the commanded voltages u_k, and d minimises
J(d) = sum_k (v_k - u_{k-d})^2 over the ticks every candidate covers. Unlike the output-error fit, this does
not pass through the rig's stick-slip, whose response to a tick more or less of delay is chaotic at one
encoder count.

Logged readings within a tenth of a count (RMS) of whole counts are snapped to them first: logging noise
on an encoder reading is not what the ECU saw. The 95 % set of ticks is the profile likelihood's,
J(d) - J(d_hat) <= chi2_1(0.95) s^2 kappa with s^2 = J(d_hat) / n and kappa the residuals' autocorrelation
inflation (:func:`steering.identification.correlated_inflation`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from scenarios.core.jit import njit
from steering.control import N_CONTROLLER_STATES, cascade_reset, cascade_step

#: a log's readings are taken as encoder counts when their RMS distance to whole counts is below this share:
#: unquantised readings give 0.29 (uniform), the default logging noise 0.02-0.06, a log at rest for 60 %
#: and moving smoothly after about 0.18
SNAP_RMS_COUNTS = 0.1
#: a log's instants are the controller ticks k dt when within this share of dt (timestamp rounding, jitter)
GRID_TOLERANCE = 1e-3
#: samples each candidate lag must leave compared, beyond the largest lag
MIN_COMPARED_SAMPLES = 500
CONFIDENCE = 0.95


@njit
def replay_cascade(wheel_ref_rad, wheel_meas_rad, column_meas_rad, c):
    """The cascade's voltage command [V] at every tick on logged references and readings (no plant, no delay)."""
    n = wheel_ref_rad.shape[0]
    s = np.zeros(N_CONTROLLER_STATES)
    out = np.empty(n)
    cascade_reset(s, wheel_ref_rad[0], wheel_meas_rad[0], column_meas_rad[0], c)
    for k in range(n):
        out[k] = cascade_step(wheel_ref_rad[k], wheel_meas_rad[k], column_meas_rad[k], c, s)[0]
    return out


def snapped(reading_rad: np.ndarray, counts_per_rev: float) -> np.ndarray:
    """``reading_rad`` on whole encoder counts when it lies within :data:`SNAP_RMS_COUNTS` of them, else as is."""
    if counts_per_rev <= 0.0:
        return reading_rad
    step = 2.0 * math.pi / counts_per_rev
    counts = np.round(reading_rad / step)
    if math.sqrt(float(np.mean((reading_rad / step - counts) ** 2))) > SNAP_RMS_COUNTS:
        return reading_rad
    return counts * step


def replayable(log: dict, dt_s: float, max_ticks: int) -> str | None:
    """Why ``log`` cannot give the dead time for lags up to ``max_ticks`` (None: it can): it must be closed
    loop, have column angle and voltage, lie on the ticks k dt_s and be long enough to compare every lag."""
    if log["input_kind"] != "wheel_angle_cmd":
        return "an open-loop log"
    missing = [c for c in ("column_angle_rad", "motor_voltage_v") if c not in log]
    if missing:
        return f"no {' or '.join(missing)} column"
    t = log["time_s"]
    if not np.allclose(t, np.arange(t.size) * dt_s, rtol=0.0, atol=GRID_TOLERANCE * dt_s):
        return f"not sampled on the {dt_s * 1e3:g} ms controller ticks"
    need = max_ticks + MIN_COMPARED_SAMPLES
    if t.size < need:
        return f"{t.size} samples, under {need} (the longest lag and {MIN_COMPARED_SAMPLES})"
    return None


def commanded_voltage(log: dict, setup) -> np.ndarray:
    """The cascade of ``setup`` replayed on ``log``'s command and (snapped) readings [V]."""
    s = setup.sensors
    cascade = setup.control.numeric(setup.plant, compensate=setup.compensate)
    return replay_cascade(np.ascontiguousarray(log["input_rad"], dtype=float),
                          snapped(np.asarray(log["wheel_angle_rad"], dtype=float), s.wheel_counts_per_rev),
                          snapped(np.asarray(log["column_angle_rad"], dtype=float), s.column_counts_per_rev),
                          cascade)


def _lag_residual(v: np.ndarray, u: np.ndarray, d: int, max_ticks: int) -> np.ndarray:
    """v_k - u_{k-d} over the ticks k >= max_ticks (the same ticks for every lag d <= max_ticks)."""
    return v[max_ticks:] - u[max_ticks - d:u.size - d]


def estimate_dead_time(logs: list[dict], setup, tick_range: tuple[int, int], inflation) -> dict:
    """The dead time's least-squares lag and its 95 % set of ticks from the logs' voltage (each replayable:
    :func:`replayable`). ``inflation(residuals, n_channels)`` is the autocorrelation inflation of a residual
    sum. Returns ``ticks``, ``low_ticks``, ``high_ticks``, ``cost`` (J per tick), ``noise_variance`` and
    ``variance_inflation``."""
    lo, hi = tick_range
    ticks = np.arange(lo, hi + 1)
    pairs = [(np.asarray(log["motor_voltage_v"], dtype=float), commanded_voltage(log, setup)) for log in logs]
    costs = np.array([sum(float(np.sum(_lag_residual(v, u, int(d), hi) ** 2)) for v, u in pairs) for d in ticks])
    n = sum(v.size - hi for v, _ in pairs)
    best = int(np.argmin(costs))
    d = int(ticks[best])
    s2 = float(costs[best]) / max(n - 1, 1)
    kappa = inflation([_lag_residual(v, u, d, hi) for v, u in pairs], [1] * len(pairs))
    inside = ticks[costs - costs[best] <= stats.chi2.ppf(CONFIDENCE, 1) * s2 * kappa]
    return {"ticks": d, "low_ticks": int(inside.min()), "high_ticks": int(inside.max()),
            "cost": dict(zip(ticks.tolist(), costs.tolist(), strict=True)), "noise_variance": s2,
            "variance_inflation": kappa}
