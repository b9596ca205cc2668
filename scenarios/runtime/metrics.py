"""Metrics of one variant's run, computed from its traces (true states, not the noisy sensors).

The primary lateral figure is the **road-path error**: the signed distance of the vehicle's CG from
the manoeuvre's road path (peak and at the end; None for open-loop manoeuvres). It contains the
driver's own tracking error of the manoeuvre; the **shot-induced** figures isolate the shot's share:
the variant's run minus its shot-free twin (the same scenario, seed and variant without rounds and
without fire-control plan), sample by sample: road-path error, heading (on a road: relative to the
road's tangent at the nearest point, so that a turn's along-track lag, the recoil's loss of speed
that no steering can undo, is not read as a heading change) and yaw rate (None without a twin).

Deviations from the driver's intended motion (secondary, labelled ``*_dev_*``) are actual minus the
reference model driven by the driver's road-wheel angle (:mod:`foma_control.runtime`): yaw rate
``r - r_ref``, heading ``wrap(psi - psi_ref)``, lateral offset from the intended position in the
intended path's frame. Every metric is measured over the window that starts ``lead_s`` before the
first shot (the feedforward's announced lead, the same for every variant, so a pre-emptive
correction's own deviations count) and ends with the run. ``yaw_rate_settling_time_s`` is the time
after the first shot from which ``|r - r_ref|`` stays within the settling band
(``metrics.yaw_rate_settling_band_deg_s``) to the end of the run (0 if it never leaves it); it is None (not
settled within the run) when the deviation is still outside the band at the end, or came inside less than
:data:`SETTLING_HOLD_S` before it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from scenarios.runtime.columns import COL

#: every key :func:`compute_metrics` returns, in table order (SI units as named; lower is better for
#: each): the source of the ``<variant>.<metric>`` columns of ``results.parquet``, of ``foma tune``'s
#: per-case metrics and of the report's column order. The path errors are None for open-loop manoeuvres.
METRIC_NAMES: tuple[str, ...] = (
    "peak_path_error_m", "path_error_at_end_m",
    "shot_peak_path_error_m", "shot_path_error_at_end_m", "shot_peak_heading_change_rad",
    "shot_peak_yaw_rate_change_rad_s",
    "peak_yaw_rate_dev_rad_s", "peak_heading_dev_rad", "peak_lateral_dev_m", "lateral_dev_at_end_m",
    "peak_sideslip_rad", "peak_lateral_accel_m_s2", "peak_correction_rad", "peak_correction_rate_rad_s",
    "yaw_rate_settling_time_s",
)
#: the shot-induced metrics (None when the run has no shot-free twin)
SHOT_METRIC_NAMES: tuple[str, ...] = tuple(m for m in METRIC_NAMES if m.startswith("shot_"))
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


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def compute_metrics(traces: np.ndarray, first_shot_s: float, lead_s: float, base_step_s: float,
                    foma_period_ticks: int, settling_band_rad_s: float, path,
                    shot_free_traces: np.ndarray | None = None) -> dict[str, Any]:
    """The metrics of :data:`METRIC_NAMES` (SI), keyed by name.

    ``shot_free_traces``: the traces of the same variant without the rounds (same rows), for the
    shot-induced metrics; without them those are None.

    The path errors are imported here, not with the module: run folders, reports and sweep tables read
    :data:`METRIC_NAMES` without loading compiled code.
    """
    from scenarios.runtime.manoeuvres import path_errors, path_projection

    k0 = window_start_tick(first_shot_s, lead_s, base_step_s)
    w = traces[k0:]
    dr = w[:, COL["yaw_rate_rad_s"]] - w[:, COL["yaw_rate_ref_rad_s"]]
    corr = traces[:, COL["foma_correction_rad"]]
    held = corr[::foma_period_ticks]
    rate = np.abs(np.diff(held)) / (foma_period_ticks * base_step_s) if held.size > 1 else np.zeros(1)
    k_shot = int(round(first_shot_s / base_step_s))
    after = traces[k_shot:, COL["yaw_rate_rad_s"]] - traces[k_shot:, COL["yaw_rate_ref_rad_s"]]
    settle = settling_time_s(after, settling_band_rad_s, base_step_s)
    out: dict[str, Any] = dict.fromkeys(METRIC_NAMES)
    out |= {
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

    def road_errors(tr: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Path errors and heading relative to the road every PATH_ERROR_STRIDE ticks, path error at the end."""
        sub = tr[k0::PATH_ERROR_STRIDE]
        pe, road_heading = path_projection(path, sub[:, COL["x_m"]], sub[:, COL["y_m"]])
        end = float(path_errors(path, tr[-1:, COL["x_m"]], tr[-1:, COL["y_m"]])[0])
        return pe, sub[:, COL["heading_rad"]] - road_heading, end

    if path is not None:
        pe, rel_heading, end = road_errors(traces)
        out["peak_path_error_m"] = float(np.abs(pe).max())
        out["path_error_at_end_m"] = abs(end)
    if shot_free_traces is not None:
        if shot_free_traces.shape != traces.shape:
            raise ValueError("shot_free_traces: not the shape of traces")
        q = shot_free_traces[k0:]
        out["shot_peak_yaw_rate_change_rad_s"] = float(
            np.abs(w[:, COL["yaw_rate_rad_s"]] - q[:, COL["yaw_rate_rad_s"]]).max())
        if path is None:
            out["shot_peak_heading_change_rad"] = float(
                np.abs(_wrap(w[:, COL["heading_rad"]] - q[:, COL["heading_rad"]])).max())
        else:
            pe0, rel_heading0, end0 = road_errors(shot_free_traces)
            out["shot_peak_heading_change_rad"] = float(np.abs(_wrap(rel_heading - rel_heading0)).max())
            out["shot_peak_path_error_m"] = float(np.abs(pe - pe0).max())
            out["shot_path_error_at_end_m"] = abs(end - end0)
    return out
