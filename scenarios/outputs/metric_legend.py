"""What each metric of :data:`scenarios.runtime.metrics.METRIC_NAMES` means, for tables people read.

Every metric gets a label, a display unit (angles in degrees; SI otherwise, the unit read from the
name's suffix), a one-line description and whether a comparison with ``driver_only`` means anything
(an outcome: lower is better; an effort such as the correction is not better or worse by being
smaller). A metric without an entry here still gets a label and unit from its name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: the window of the peaks: see :mod:`scenarios.runtime.metrics`
_WINDOW = "from the feedforward's lead before the first shot to the end"


@dataclass(frozen=True)
class MetricLegend:
    """A metric as shown: ``label`` with ``unit``, SI value times ``scale``, a one-line ``description``."""

    name: str
    label: str
    unit: str
    scale: float
    description: str
    outcome: bool = True  # lower is better: compared with the baseline in percent

    @property
    def header(self) -> str:
        return f"{self.label} [{self.unit}]" if self.unit else self.label


#: (suffix, display unit, factor from SI), longest suffixes first
_UNITS = (("_rad_s", "deg/s", 180.0 / math.pi), ("_m_s2", "m/s²", 1.0), ("_m_s", "m/s", 1.0),
          ("_rad", "deg", 180.0 / math.pi), ("_nm", "N m", 1.0), ("_m", "m", 1.0), ("_s", "s", 1.0),
          ("_v", "V", 1.0), ("_pct", "%", 1.0))  # fmt: skip

#: a baseline below this (display units) makes a percentage meaningless ("n/a (baseline ≈ 0)")
BASELINE_FLOOR = {"deg": 0.01, "deg/s": 0.01, "m": 0.005, "m/s²": 0.01, "m/s": 0.01, "s": 0.01, "N m": 1.0,
                  "V": 0.01, "%": 0.1}  # fmt: skip

_ENTRIES: dict[str, tuple[str, str, bool]] = {
    "peak_yaw_rate_dev_rad_s": ("peak yaw-rate dev.", f"largest |r - r_ref|, yaw rate against the driver's intended "
                                f"motion, {_WINDOW}", True),
    "peak_heading_dev_rad": ("peak heading dev.", f"largest |psi - psi_ref|, heading against the intended heading, "
                             f"{_WINDOW}", True),
    "peak_lateral_dev_m": ("peak lateral dev. (intended)", f"largest distance from the driver's intended position "
                           f"(secondary: the road path error is the distance from the road), {_WINDOW}", True),
    "lateral_dev_at_end_m": ("lateral dev. at end (intended)", "distance from the driver's intended position at the "
                             "end of the run", True),
    "peak_sideslip_rad": ("peak sideslip", f"largest body sideslip angle |beta| at the CG, {_WINDOW}", True),
    "peak_lateral_accel_m_s2": ("peak lateral accel.", f"largest |a_y| at the CG, {_WINDOW}", True),
    "peak_correction_rad": ("peak correction", "largest FOMA road-wheel correction over the run (an effort: no "
                            "comparison)", False),
    "peak_correction_rate_rad_s": ("peak correction rate", "largest rate of the correction between FOMA ticks (an "
                                   "effort: no comparison)", False),
    "yaw_rate_settling_time_s": ("yaw-rate settling time", "time after the first shot from which |r - r_ref| stays "
                                 "within the settling band to the end, for at least 0.5 s (0: it never leaves it; "
                                 "none: not settled within the run)", True),
    "peak_path_error_m": ("peak road-path error", f"largest distance from the road (the manoeuvre's path), {_WINDOW}",
                          True),
    "path_error_at_end_m": ("road-path error at end", "distance from the road at the end of the run", True),
    "shot_peak_path_error_m": ("shot-induced peak road-path error", "largest difference of the distance from the road "
                               "between the run and its shot-free twin (same seed and variant, no rounds, no plan)",
                               True),
    "shot_path_error_at_end_m": ("shot-induced road-path error at end", "that difference at the end of the run", True),
    "shot_peak_heading_change_rad": ("shot-induced peak heading change", "largest heading difference (against the "
                                     "road's tangent) between the run and its shot-free twin", True),
    "shot_peak_yaw_rate_change_rad_s": ("shot-induced peak yaw-rate change", "largest yaw-rate difference between the "
                                        "run and its shot-free twin", True),
}  # fmt: skip


#: what a metric's None means, where it is not "not applicable" (console table and report)
NONE_TEXT = {"yaw_rate_settling_time_s": "not settled"}


def _unit_of(name: str) -> tuple[str, str, float]:
    """(name without its unit suffix, display unit, factor from SI)."""
    for suffix, unit, scale in _UNITS:
        if name.endswith(suffix):
            return name[: -len(suffix)], unit, scale
    return name, "", 1.0


def legend(name: str) -> MetricLegend:
    """The legend of metric ``name`` (from its name alone when it has no entry)."""
    stem, unit, scale = _unit_of(name)
    if name in _ENTRIES:
        label, description, outcome = _ENTRIES[name]
    else:
        label = stem.replace("_", " ")
        description, outcome = f"{label} (no description recorded)", True
    return MetricLegend(name, label, unit, scale, description, outcome)


def has_entry(name: str) -> bool:
    return name in _ENTRIES


def change_vs_baseline(legend_: MetricLegend, value: float, baseline: float) -> float | str | None:
    """``value / baseline - 1`` (negative: smaller than the baseline), ``"baseline ≈ 0"`` when ``|baseline|`` is
    below :data:`BASELINE_FLOOR` in display units, None when not compared (an effort, or no finite value)."""
    if not legend_.outcome or not (math.isfinite(value) and math.isfinite(baseline)):
        return None
    if abs(baseline) * legend_.scale < BASELINE_FLOOR.get(legend_.unit, 1e-12):
        return "baseline ≈ 0"
    return abs(value) / abs(baseline) - 1.0
