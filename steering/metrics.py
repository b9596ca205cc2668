"""Tracking and validation metrics (paper sections 3.3 and 4.2).

Errors are in percent of the target's peak |r|. Periodic signals are judged on the
fundamental harmonic over whole periods after the first one (the start-up transient):
amplitude error = |Y1|/|R1| - 1 and delay = phase lag of Y1 behind R1 over 2 pi f.
Step metrics follow the paper's reading of Figs. 19-20: 10 % and 90 % crossing times,
overshoot over the final value, and dead time until the response has moved 2 % of
the step.
"""

from __future__ import annotations

import math

import numpy as np

DEAD_TIME_FRACTION = 0.02


def error_metrics(target: np.ndarray, response: np.ndarray) -> tuple[float, float]:
    """(RMS error %, maximum error %) of ``response`` against ``target``, in % of max |target|."""
    peak = float(np.max(np.abs(target)))
    if peak <= 0.0:
        raise ValueError("target is identically zero: percentage errors are undefined")
    error = np.asarray(response) - np.asarray(target)
    return 100.0 * math.sqrt(float(np.mean(error**2))) / peak, 100.0 * float(np.max(np.abs(error))) / peak


def fundamental(time_s: np.ndarray, signal: np.ndarray, freq_hz: float) -> complex:
    """Complex amplitude of the ``freq_hz`` component over whole periods after the first."""
    period = 1.0 / freq_hz
    n_periods = math.floor((time_s[-1] - time_s[0]) / period + 1e-9)
    if n_periods < 2:
        raise ValueError("need at least two whole periods to measure the fundamental")
    t0 = time_s[0] + period
    t1 = time_s[0] + n_periods * period
    window = (time_s >= t0) & (time_s < t1)
    phase = 2.0 * math.pi * freq_hz * time_s[window]
    return complex(2.0 * np.mean(signal[window] * np.exp(-1j * phase)))


def periodic_metrics(time_s, target, response, freq_hz) -> tuple[float, float]:
    """(amplitude error %, delay s) of the response's fundamental against the target's."""
    r1 = fundamental(time_s, target, freq_hz)
    y1 = fundamental(time_s, response, freq_hz)
    amplitude_error = 100.0 * (abs(y1) / abs(r1) - 1.0)
    lag = (np.angle(r1) - np.angle(y1)) % (2.0 * math.pi)
    if lag > 1.5 * math.pi:
        lag -= 2.0 * math.pi
    return amplitude_error, lag / (2.0 * math.pi * freq_hz)


def step_metrics(time_s, response, step_time_s, initial, final) -> dict[str, float | None]:
    """Rise time 10-90 %, overshoot % and dead time of a step from ``initial`` to ``final``."""
    after = time_s >= step_time_s
    t = time_s[after]
    progress = (np.asarray(response)[after] - initial) / (final - initial)

    def first_crossing(level: float) -> float | None:
        idx = np.flatnonzero(progress >= level)
        return float(t[idx[0]]) if idx.size else None

    t10 = first_crossing(0.1)
    t90 = first_crossing(0.9)
    moved = first_crossing(DEAD_TIME_FRACTION)
    return {
        "t10_s": t10,
        "t90_s": t90,
        "rise_time_10_90_s": None if t10 is None or t90 is None else t90 - t10,
        "overshoot_pct": max(0.0, 100.0 * (float(progress.max()) - 1.0)),
        "dead_time_s": None if moved is None else moved - step_time_s,
    }
