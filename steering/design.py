"""Choice of the identification command (``foma identify --design-input``) and its predicted intervals.

Each candidate of :func:`steering.excitation.candidate_designs` is simulated on the preset model; the
predicted 95 % intervals are those of :mod:`steering.identification` for a log of that command with
white measurement errors: per channel the encoder's quantisation (count/sqrt(12)) and the default
logging noise (:data:`steering.synthetic_log.DEFAULT_NOISE`), the continuous parameters from the
central-difference Jacobian, the dead time from the cost of whole ticks against the F-test bound. The
design with the smallest largest relative interval is chosen. The prediction is a lower bound: on a
friction rig a fit's residual also holds the response's stick-slip roughness (see the coverage study,
``python -m studies.identify_coverage``).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

from steering.excitation import ExcitationDesign, candidate_designs
from steering.identification import (
    CHANNELS,
    CONFIDENCE,
    DEAD_TIME,
    DIFF_STEP,
    MAX_RELATIVE_CI,
    Step,
    _no_step,
    current_value,
    with_values,
)
from steering.simulate import simulate_tracking
from steering.synthetic_log import DEFAULT_NOISE


def _channel_sigmas(setup) -> dict[str, float]:
    s = setup.sensors

    def angle(counts: float) -> float:
        q = 2.0 * math.pi / counts if counts > 0 else 0.0
        return math.hypot(q / math.sqrt(12.0), DEFAULT_NOISE.angle_rad)

    return {"wheel_angle_rad": angle(s.wheel_counts_per_rev), "column_angle_rad": angle(s.column_counts_per_rev)}


def _response(setup, command: np.ndarray, sigmas: dict[str, float]) -> np.ndarray:
    traces = simulate_tracking(command, setup.plant.numeric(),
                               setup.control.numeric(setup.plant, compensate=setup.compensate), setup.sensors)
    return np.concatenate([traces[c] / sigmas[c] for c in CHANNELS])


def predict_intervals(setup, names: tuple[str, ...], command: np.ndarray) -> dict:
    """Predicted 95 % intervals of ``names`` for a log of ``command`` on ``setup`` (white errors)."""
    sigmas = _channel_sigmas(setup)
    y0 = _response(setup, command, sigmas)
    continuous = [n for n in names if n != DEAD_TIME]
    out = {}
    if continuous:
        cols = []
        for name in continuous:
            value = current_value(setup, name)
            up = _response(with_values(setup, {name: value * math.exp(DIFF_STEP)}), command, sigmas)
            down = _response(with_values(setup, {name: value * math.exp(-DIFF_STEP)}), command, sigmas)
            cols.append((up - down) / (2.0 * DIFF_STEP))
        jac = np.column_stack(cols)
        cov = np.linalg.pinv(jac.T @ jac)
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
        corr = cov / np.maximum(np.outer(sd, sd), 1e-300)
        z = stats.norm.ppf(0.5 + CONFIDENCE / 2.0)
        for i, name in enumerate(continuous):
            value = current_value(setup, name)
            rel = math.sinh(z * sd[i])
            out[name] = {"value": value, "ci_low": value * math.exp(-z * sd[i]), "ci_high": value * math.exp(z * sd[i]),
                         "relative_half_width": rel, "identifiable": rel <= MAX_RELATIVE_CI,
                         "max_abs_correlation": float(max((abs(corr[i, j]) for j in range(len(continuous)) if j != i),
                                                          default=0.0))}
    if DEAD_TIME in names:
        dt = setup.control.sample_time_s
        ticks = setup.sensors.dead_ticks
        bound = stats.chi2.ppf(CONFIDENCE, 1)
        inside = [ticks]
        for direction in (-1, 1):
            k = ticks
            while k + direction >= 0 and abs(k + direction - ticks) <= 10:
                k += direction
                y = _response(with_values(setup, {DEAD_TIME: k * dt}), command, sigmas)
                if float(np.sum((y - y0) ** 2)) > bound:
                    break
                inside.append(k)
        value = ticks * dt
        rel = (max(inside) - min(inside)) * dt / (2.0 * value) if value > 0 else 0.0
        out[DEAD_TIME] = {"value": value, "ci_low": min(inside) * dt, "ci_high": max(inside) * dt,
                          "relative_half_width": rel, "identifiable": rel <= MAX_RELATIVE_CI, "resolution_s": dt}
    return {"parameters": out, "channel_sigmas": sigmas,
            "worst_relative_half_width": max((p["relative_half_width"] for p in out.values()), default=0.0)}


def design_input(setup, names: tuple[str, ...], duration_s: float,
                 step: Step = _no_step) -> tuple[ExcitationDesign, np.ndarray, dict]:
    """The candidate whose largest predicted relative interval is smallest: (design, command, prediction)."""
    best = None
    dt = setup.control.sample_time_s
    for design in candidate_designs(duration_s):
        with step(f"sine {math.degrees(design.sine_amplitude_rad):.1f} deg at {design.sine_freq_hz:.3f} Hz"):
            command = design.command(dt)
            prediction = predict_intervals(setup, names, command)
        if best is None or prediction["worst_relative_half_width"] < best[2]["worst_relative_half_width"]:
            best = (design, command, prediction)
    return best
