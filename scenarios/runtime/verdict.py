"""A run's verdict: the acceptance figures, the limit and saturation checks, and their wording.

Computed and worded once here: ``foma run`` prints these lines and stores the figures in
``summary.json``; the report shows the same lines from the summary. Only numpy and the standard
library are imported (a report reads a verdict without loading compiled code). Metrics are those of
:mod:`scenarios.runtime.metrics` (SI, keyed by name).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

#: acceptance thresholds of the flagship: FOMA against driver_only, best real actuator against the ideal one.
#: The lateral figure is the shot-induced peak road-path error (the ideal-actuator bound is 69 % on the
#: flagship: the drift that builds up inside the pulse is not recoverable by steering)
ACCEPT_HEADING_REDUCTION = 0.70
ACCEPT_SHOT_PATH_REDUCTION = 0.60
ACCEPT_FF_YAW_RATE_REDUCTION = 0.30
ACCEPT_REAL_VS_IDEAL = 0.70
#: the variants :func:`acceptance` compares (it returns nothing for a run without all of them)
REAL_VARIANTS = ("foma_pid", "foma_lqr", "foma_ff")
ACCEPTANCE_VARIANTS = ("driver_only", *REAL_VARIANTS, "ideal_actuator")
#: real-actuator variants that join the acceptance when the scenario runs them
OPTIONAL_REAL_VARIANTS = ("foma_mpc",)

#: a correction within ``limit * (1 + LIMIT_RTOL)`` is within the limit (round-off slack)
LIMIT_RTOL = 1e-9
#: a peak at or above ``limit * (1 - AT_LIMIT_RTOL)`` is at the limit (saturated): the limiter clips to
#: the limit exactly up to round-off (1e-16 relative), and 1e-6 is far below a meaningful margin
AT_LIMIT_RTOL = 1e-6
#: ``|V|`` at or above ``(1 - RAIL_RTOL) * supply`` is at the rail: the drive clips the voltage to the
#: supply exactly (``steering.capability.RAIL_RTOL``), the trace files keep 17 digits
RAIL_RTOL = 1e-9


def reduction(base: float, value: float) -> float:
    """``1 - value / base`` (NaN unless ``base > 0``)."""
    return 1.0 - value / base if base > 0 else float("nan")


def acceptance(metrics: Mapping[str, Mapping[str, float]], corrections_within_limits: Mapping[str, bool]
               ) -> dict[str, Any]:
    """The flagship's acceptance figures from every variant's metrics (empty without the default variants or,
    on an open-loop manoeuvre, without a road)."""
    if not set(ACCEPTANCE_VARIANTS) <= set(metrics) or metrics["driver_only"].get("shot_peak_path_error_m") is None:
        return {}
    base = metrics["driver_only"]
    real = [*REAL_VARIANTS, *(n for n in OPTIONAL_REAL_VARIANTS if n in metrics)]
    every = [*real, "ideal_actuator"]
    head = {n: reduction(base["peak_heading_dev_rad"], metrics[n]["peak_heading_dev_rad"]) for n in every}
    path = {n: reduction(base["shot_peak_path_error_m"], metrics[n]["shot_peak_path_error_m"]) for n in every}
    best = max(real, key=lambda n: head[n])
    ff_yaw = reduction(base["peak_yaw_rate_dev_rad_s"], metrics["foma_ff"]["peak_yaw_rate_dev_rad_s"])
    ratio = {n: head[n] / head["ideal_actuator"] for n in real}
    return {
        "best_real_variant": best,
        "heading_dev_reduction": head,
        "shot_path_error_reduction": path,
        "foma_ff_yaw_rate_dev_reduction": ff_yaw,
        "heading_reduction_vs_ideal": ratio,
        "pass": {
            "best_heading_reduction_ge_70pct": head[best] >= ACCEPT_HEADING_REDUCTION,
            "best_shot_path_error_reduction_ge_60pct": path[best] >= ACCEPT_SHOT_PATH_REDUCTION,
            "foma_ff_yaw_rate_reduction_ge_30pct": ff_yaw >= ACCEPT_FF_YAW_RATE_REDUCTION,
            "real_variants_ge_70pct_of_ideal": {n: r >= ACCEPT_REAL_VS_IDEAL for n, r in ratio.items()},
            "corrections_within_limits": all(corrections_within_limits.values()),
        },
    }


def _yes(ok: bool) -> str:
    return "yes" if ok else "NO"


def acceptance_lines(acc: Mapping[str, Any]) -> list[tuple[str, bool]]:
    """(line, passed) per acceptance criterion; the ideal-actuator line passes on the best real variant."""
    if not acc:
        return []
    p = acc["pass"]
    best = acc["best_real_variant"]
    ratio = acc["heading_reduction_vs_ideal"]
    return [
        (f"best real-actuator variant {best}: peak heading dev -{100 * acc['heading_dev_reduction'][best]:.1f} % "
         f"(>= 70 %: {_yes(p['best_heading_reduction_ge_70pct'])}), shot-induced peak road-path error "
         f"-{100 * acc['shot_path_error_reduction'][best]:.1f} % "
         f"(>= 60 %: {_yes(p['best_shot_path_error_reduction_ge_60pct'])})",
         p["best_heading_reduction_ge_70pct"] and p["best_shot_path_error_reduction_ge_60pct"]),
        (f"foma_ff peak yaw-rate dev -{100 * acc['foma_ff_yaw_rate_dev_reduction']:.1f} % "
         f"(>= 30 %: {_yes(p['foma_ff_yaw_rate_reduction_ge_30pct'])})", p["foma_ff_yaw_rate_reduction_ge_30pct"]),
        ("heading-dev reduction relative to ideal_actuator: " + ", ".join(
            f"{n} {100 * r:.0f} %{'' if p['real_variants_ge_70pct_of_ideal'][n] else ' (<70 %)'}"
            for n, r in ratio.items()), p["real_variants_ge_70pct_of_ideal"][best]),
        (f"all corrections within the limits: {_yes(p['corrections_within_limits'])}", p["corrections_within_limits"]),
    ]  # fmt: skip


def format_acceptance(acc: Mapping[str, Any]) -> str:
    """The acceptance block ``foma run`` prints (empty without the default variants)."""
    lines = acceptance_lines(acc)
    return "\n".join(["acceptance:", *(f"  {text}" for text, _ in lines)]) if lines else ""


def capability_line(cap: Mapping[str, Any]) -> str:
    """One line of the SIL actuator's loaded capability (:func:`scenarios.runtime.capability.capability_summary`)."""
    rise, t63 = cap["step_1deg_rise_time_10_90_s"], cap["step_1deg_time_to_63pct_s"]
    return (f"SIL actuator, loaded: slew {math.degrees(cap['slew_rate_loaded_rad_s']):.2f} deg/s, 1 deg step rise "
            f"{'n/a' if rise is None else f'{rise * 1e3:.0f} ms'} (63 % at "
            f"{'n/a' if t63 is None else f'{t63 * 1e3:.0f} ms'}), deflection under the shot "
            f"{math.degrees(cap['shot_deflection_rad']):.2f} deg (foma actuator: the full figures)")


def correction_checks(metrics: Mapping[str, Mapping[str, float]], angle_limit_rad: float, rate_limit_rad_s: float
                      ) -> dict[str, Any]:
    """Per variant: every correction within the angle and rate limits, and which limit its peak reaches.

    ``corrections_within_limits``: ``{variant: bool}``; ``corrections_at_limit``:
    ``{variant: {"angle": bool, "rate": bool}}`` (the correction saturates that limit).
    """
    within, at = {}, {}
    for name, m in metrics.items():
        angle, rate = m["peak_correction_rad"], m["peak_correction_rate_rad_s"]
        within[name] = bool(angle <= angle_limit_rad * (1 + LIMIT_RTOL) and rate <= rate_limit_rad_s * (1 + LIMIT_RTOL))
        at[name] = {"angle": bool(angle >= angle_limit_rad * (1 - AT_LIMIT_RTOL)),
                    "rate": bool(rate >= rate_limit_rad_s * (1 - AT_LIMIT_RTOL))}
    return {"corrections_within_limits": within, "corrections_at_limit": at}


def rail_check(motor_voltage_v: np.ndarray, supply_voltage_v: float) -> dict[str, float] | None:
    """Peak ``|V|`` [V] and the share of samples at the supply rail; None without a motor (NaN voltage)."""
    volt = np.abs(np.asarray(motor_voltage_v, dtype=float))
    if not np.any(np.isfinite(volt)):
        return None
    volt = volt[np.isfinite(volt)]
    return {"supply_voltage_v": float(supply_voltage_v), "peak_voltage_v": float(volt.max()),
            "rail_share": float(np.mean(volt >= (1.0 - RAIL_RTOL) * supply_voltage_v))}
