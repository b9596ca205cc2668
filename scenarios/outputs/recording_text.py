"""The recording's text: the scenario and its metrics as Markdown, and one line per shot.

Metrics are enumerated from the summary (any variant, any metric); a name's unit suffix says how it
is shown: ``_rad`` in deg, ``_rad_s`` in deg/s, other SI suffixes as they are.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

#: metric-name suffix -> (unit shown, factor from the SI value), longest suffix first
_UNITS: tuple[tuple[str, str, float], ...] = (
    ("_rad_s", "deg/s", 180.0 / math.pi),
    ("_m_s2", "m/s²", 1.0),
    ("_rad", "deg", 180.0 / math.pi),
    ("_nm", "kN·m", 1e-3),
    ("_n", "kN", 1e-3),
    ("_m", "m", 1.0),
    ("_s", "s", 1.0),
)


def metric_heading(name: str) -> tuple[str, str, float]:
    """(label, unit, factor) of a metric name: ``peak_heading_dev_rad`` -> ``("peak heading dev", "deg", 57.3)``."""
    for suffix, unit, factor in _UNITS:
        if name.endswith(suffix):
            return name[: -len(suffix)].replace("_", " "), unit, factor
    return name.replace("_", " "), "", 1.0


def _number(value: Any, factor: float) -> str:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return "n/a"
    return f"{value * factor:.4g}"


def _scenario_lines(summary: Mapping[str, Any]) -> list[str]:
    scenario = summary.get("scenario") if isinstance(summary.get("scenario"), Mapping) else {}
    written = scenario.get("as_written") if isinstance(scenario.get("as_written"), Mapping) else {}
    name = written.get("name") or scenario.get("name") or "run"
    lines = [f"# {name}", ""]
    description = written.get("description")
    if isinstance(description, str) and description.strip():
        lines += [" ".join(description.split()), ""]
    facts = []
    vehicle = scenario.get("vehicle")
    if isinstance(vehicle, Mapping) and vehicle.get("name"):
        mass = vehicle.get("mass_kg")
        facts.append(f"vehicle {vehicle['name']}" + (f", {mass / 1e3:.1f} t" if isinstance(mass, (int, float)) else ""))
    speed = scenario.get("speed_m_s")
    if isinstance(speed, (int, float)):
        facts.append(f"speed {speed * 3.6:.1f} km/h")
    manoeuvre = scenario.get("manoeuvre")
    if isinstance(manoeuvre, Mapping) and manoeuvre.get("kind"):
        facts.append(f"manoeuvre {manoeuvre['kind']}")
    gun = scenario.get("gun")
    if isinstance(gun, Mapping) and gun.get("name"):
        facts.append(f"gun {gun['name']}")
    turret = scenario.get("turret")
    if isinstance(turret, Mapping) and turret.get("mode"):
        az = turret.get("azimuth_rad")
        facts.append(f"turret {turret['mode']}" + (f", azimuth {math.degrees(az):.0f} deg"
                                                   if isinstance(az, (int, float)) else ""))
    shots = scenario.get("shot_times_s")
    if isinstance(shots, list) and shots:
        facts.append("shots at " + ", ".join(f"{t:g} s" for t in shots if isinstance(t, (int, float))))
    time = scenario.get("time")
    if isinstance(time, Mapping) and isinstance(time.get("duration_s"), (int, float)):
        facts.append(f"{time['duration_s']:g} s at {time.get('base_step_s', 0) * 1e3:g} ms")
    lines += [f"- {f}" for f in facts]
    return lines


def scenario_markdown(summary: Mapping[str, Any], variants: Sequence[str],
                      metrics: Mapping[str, Mapping[str, float]]) -> str:
    """Markdown: the scenario's facts, then one table row per metric and one column per variant."""
    lines = _scenario_lines(summary)
    names: list[str] = []
    for v in variants:
        names += [m for m in metrics.get(v, {}) if m not in names]
    if names:
        lines += ["", "## Metrics", "", "| metric | unit | " + " | ".join(variants) + " |",
                  "|---|---|" + "---:|" * len(variants)]
        for m in names:
            label, unit, factor = metric_heading(m)
            cells = [_number(metrics.get(v, {}).get(m), factor) for v in variants]
            lines.append(f"| {label} | {unit} | " + " | ".join(cells) + " |")
    lines += ["", "Angles in degrees; lateral deviation is from the driver's intended motion, the distance "
              "from the road is the path error."]
    return "\n".join(lines) + "\n"


def shot_message(index: int, time_s: float, force_n: float) -> str:
    """One text-log line of a shot, e.g. ``shot 1 at 2.000 s: peak recoil 412 kN``."""
    return f"shot {index + 1} at {time_s:.3f} s: peak recoil {abs(force_n) / 1e3:.0f} kN"
