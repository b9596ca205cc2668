"""Metrics of one variant's run, computed from its traces (true states, not the noisy sensors).

Deviations are actual minus the driver's intended motion (the reference model driven by the
driver's road-wheel angle, :mod:`foma_control.runtime`): yaw rate ``r - r_ref``, heading
``wrap(psi - psi_ref)``, lateral offset from the intended position in the intended path's frame.
They are measured over the window that starts ``lead_s`` before the first shot (the feedforward's
announced lead, the same for every variant, so a pre-emptive correction's own deviations count) and
ends with the run. ``yaw_rate_settling_time_s`` is the time after the first shot from which
``|r - r_ref|`` stays within the settling band (``metrics.yaw_rate_settling_band_deg_s``) to the end of
the run (0 if it never leaves it); it is None (not settled within the run) when the deviation is still
outside the band at the end, or came inside less than :data:`SETTLING_HOLD_S` before it. Path errors are
against the manoeuvre's road path (None for open-loop manoeuvres).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scenarios.runtime.columns import COL

#: every key :func:`compute_metrics` returns, in table order (SI units as named; lower is better for
#: each): the source of the ``<variant>.<metric>`` columns of ``results.parquet``, of ``foma tune``'s
#: per-case metrics and of the report's column order. The path errors are None for open-loop manoeuvres.
METRIC_NAMES: tuple[str, ...] = (
    "peak_yaw_rate_dev_rad_s", "peak_heading_dev_rad", "peak_lateral_dev_m", "lateral_dev_at_end_m",
    "peak_sideslip_rad", "peak_lateral_accel_m_s2", "peak_correction_rad", "peak_correction_rate_rad_s",
    "yaw_rate_settling_time_s", "peak_path_error_m", "path_error_at_end_m",
)
#: path errors are evaluated every this many base ticks (10 ms at 1 ms): the path error changes on
#: the time scale of the vehicle's lateral motion (seconds)
PATH_ERROR_STRIDE = 10
#: shortest stay in the settling band at the end of a run that counts as settled [s]: an oscillation of
#: amplitude A and angular frequency w crosses a band of half-width b in 2 b / (A w); the yaw-rate
#: deviation after the shot of ``hil_broadside_demo`` (SIL) crosses zero every 0.55-0.8 s (w 4-5.7 rad/s),
#: so 0.5 s in the band bounds what is left to A <= 2 b / (w 0.5 s), at most the band itself, and a swing
#: through zero at the run's end does not pass for settled
SETTLING_HOLD_S = 0.5


def settling_time_s(deviation: np.ndarray, band: float, step_s: float) -> float | None:
    """Time [s] from the first sample from which ``|deviation|`` stays within ``band`` to the last sample
    (0.0 if it never leaves the band); None when that stay is shorter than :data:`SETTLING_HOLD_S`
    (not settled within the run; the samples are ``step_s`` apart)."""
    outside = np.flatnonzero(np.abs(deviation) > band)
    first_inside = 0 if outside.size == 0 else int(outside[-1]) + 1
    if deviation.size - 1 - first_inside < round(SETTLING_HOLD_S / step_s):  # samples in the band after the first
        return None
    return float(first_inside * step_s)


def window_start_tick(first_shot_s: float, lead_s: float, base_step_s: float) -> int:
    return max(0, int(round((first_shot_s - lead_s) / base_step_s)))


def compute_metrics(traces: np.ndarray, first_shot_s: float, lead_s: float, base_step_s: float,
                    foma_period_ticks: int, settling_band_rad_s: float, path) -> dict[str, Any]:
    """The metrics of :data:`METRIC_NAMES` (SI), keyed by name.

    The path errors are imported here, not with the module: run folders, reports and sweep tables read
    :data:`METRIC_NAMES` without loading compiled code.
    """
    from scenarios.runtime.manoeuvres import path_errors

    k0 = window_start_tick(first_shot_s, lead_s, base_step_s)
    w = traces[k0:]
    dr = w[:, COL["yaw_rate_rad_s"]] - w[:, COL["yaw_rate_ref_rad_s"]]
    corr = traces[:, COL["foma_correction_rad"]]
    held = corr[::foma_period_ticks]
    rate = np.abs(np.diff(held)) / (foma_period_ticks * base_step_s) if held.size > 1 else np.zeros(1)
    k_shot = int(round(first_shot_s / base_step_s))
    after = traces[k_shot:, COL["yaw_rate_rad_s"]] - traces[k_shot:, COL["yaw_rate_ref_rad_s"]]
    settle = settling_time_s(after, settling_band_rad_s, base_step_s)
    out: dict[str, Any] = {
        "peak_yaw_rate_dev_rad_s": float(np.abs(dr).max()),
        "peak_heading_dev_rad": float(np.abs(w[:, COL["heading_dev_rad"]]).max()),
        "peak_lateral_dev_m": float(np.abs(w[:, COL["lateral_dev_m"]]).max()),
        "lateral_dev_at_end_m": float(abs(traces[-1, COL["lateral_dev_m"]])),
        "peak_sideslip_rad": float(np.abs(w[:, COL["sideslip_rad"]]).max()),
        "peak_lateral_accel_m_s2": float(np.abs(w[:, COL["lateral_accel_m_s2"]]).max()),
        "peak_correction_rad": float(np.abs(corr).max()),
        "peak_correction_rate_rad_s": float(rate.max()),
        "yaw_rate_settling_time_s": settle,
    }
    if path is not None:
        pe = path_errors(path, traces[k0::PATH_ERROR_STRIDE, COL["x_m"]], traces[k0::PATH_ERROR_STRIDE, COL["y_m"]])
        end = path_errors(path, traces[-1:, COL["x_m"]], traces[-1:, COL["y_m"]])
        out["peak_path_error_m"] = float(np.abs(pe).max())
        out["path_error_at_end_m"] = float(abs(end[0]))
    else:
        out["peak_path_error_m"] = None
        out["path_error_at_end_m"] = None
    return out
