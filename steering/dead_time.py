"""Actuation dead time of a closed-loop rig log, read from its motor voltage with the cascade replayed.

The rig's ECU computes each tick's voltage from the command and its encoder readings (the cascade of the
model's control preset, :func:`steering.control.cascade_step`); the motor gets that voltage ``d`` ticks
later. A log that records, on the controller's ticks, the command, the wheel and column readings and the
applied voltage (:mod:`steering.synthetic_log`'s columns) therefore holds the dead time without a plant
model: the cascade replayed on the logged readings gives the commanded voltages u_k, and d minimises
J(d) = sum_k (v_k - u_{k-d})^2 over the ticks every candidate covers. Unlike the output-error fit, this does
not pass through the rig's stick-slip, whose response to a tick more or less of delay is chaotic at one
encoder count.

Logged readings within a quarter count (RMS) of whole counts are snapped to them first: logging noise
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

#: a log's readings are taken as encoder counts when their RMS distance to whole counts is below this share
SNAP_RMS_COUNTS = 0.25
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


def replayable(log: dict, dt_s: float) -> bool:
    """True when ``log`` is closed loop, has column angle and voltage, and is sampled on the ticks k dt_s."""
    if log["input_kind"] != "wheel_angle_cmd" or "column_angle_rad" not in log or "motor_voltage_v" not in log:
        return False
    t = log["time_s"]
    return bool(np.allclose(t, np.arange(t.size) * dt_s, rtol=0.0, atol=1e-6 * dt_s))


def commanded_voltage(log: dict, setup) -> np.ndarray:
    """The cascade of ``setup`` replayed on ``log``'s command and (snapped) readings [V]."""
    s = setup.sensors
    cascade = setup.control.numeric(setup.plant, compensate=setup.compensate)
    return replay_cascade(np.ascontiguousarray(log["input_rad"], dtype=float),
                          snapped(np.asarray(log["wheel_angle_rad"], dtype=float), s.wheel_counts_per_rev),
                          snapped(np.asarray(log["column_angle_rad"], dtype=float), s.column_counts_per_rev),
                          cascade)


def dead_time_costs(logs: list[dict], setup, tick_range: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, int]:
    """(ticks, J per tick summed over the logs, residual count) on the ticks each log covers for every candidate."""
    lo, hi = tick_range
    ticks = np.arange(lo, hi + 1)
    costs = np.zeros(ticks.size)
    n = 0
    for log in logs:
        u = commanded_voltage(log, setup)
        v = np.asarray(log["motor_voltage_v"], dtype=float)
        for i, d in enumerate(ticks):
            costs[i] += float(np.sum((v[hi:] - u[hi - d:u.size - d]) ** 2))
        n += v.size - hi
    return ticks, costs, n


def estimate_dead_time(logs: list[dict], setup, tick_range: tuple[int, int], inflation) -> dict:
    """The dead time's estimate and 95 % interval (whole ticks) from the logs' voltage (every log replayable).

    ``inflation(residuals, n_channels)`` is the autocorrelation inflation of a residual sum. Returns
    ``ticks``, ``low_ticks``, ``high_ticks``, ``cost`` (J per tick) and ``noise_variance``."""
    ticks, costs, n = dead_time_costs(logs, setup, tick_range)
    best = int(np.argmin(costs))
    d = int(ticks[best])
    residuals = []
    for log in logs:
        u = commanded_voltage(log, setup)
        v = np.asarray(log["motor_voltage_v"], dtype=float)
        residuals.append(v[tick_range[1]:] - u[tick_range[1] - d:u.size - d])
    s2 = float(costs[best]) / max(n - 1, 1)
    kappa = inflation(residuals, [1] * len(residuals))
    inside = ticks[costs - costs[best] <= stats.chi2.ppf(CONFIDENCE, 1) * s2 * kappa]
    return {"ticks": d, "low_ticks": int(inside.min()), "high_ticks": int(inside.max()),
            "cost": dict(zip(ticks.tolist(), costs.tolist(), strict=True)), "noise_variance": s2,
            "variance_inflation": kappa}
