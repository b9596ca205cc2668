"""Entity layout of a run's Rerun recording: what is logged where, in which unit.

One subtree per variant (``/variants/<variant>/...``), so variants overlay and toggle; the unit is in
every entity name and every series name (angles a person reads are in degrees)::

    /variants/<v>/<series key>          Scalars, one per :data:`SERIES` entry (e.g. yaw_rate_deg_s)
    /variants/<v>/wheel/<role>_deg      Scalars, the road-wheel angles of :data:`WHEEL_SERIES`
    /variants/<v>/topdown/hull          LineStrips2D, hull outline (every :data:`HULL_SPACING_S`)
    /variants/<v>/topdown/gun           Arrows2D, gun direction (same rows as the hull)
    /variants/<v>/topdown/path/s<k>     LineStrips2D, the path of second k, logged once as it is driven
    /variants/<v>/topdown/recoil        Arrows2D, recoil force at each shot
    /topdown/road, /topdown/scale, /topdown/key, /topdown/shots   static road, scale bars, variant key, shots
    /events                             TextLog, one line at each shot time
    /about                              TextDocument (Markdown), the scenario and its metrics

Everything temporal is on the :data:`TIMELINE` duration timeline. The top-down view is the along-road
frame (:mod:`scenarios.outputs.road_frame`): x is the distance driven, y the distance from the road
times the run's lateral exaggeration; the 2-D view's y axis points down, so y is logged negated.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

TIMELINE = "sim_time"
EVENTS_PATH = "/events"
ABOUT_PATH = "/about"
TOPDOWN_PATH = "/topdown"
DEG = 180.0 / math.pi

#: hull and gun rows every this long [s] (the top-down view is read at 100 Hz at most)
HULL_SPACING_S = 0.01
#: one path entity per this much time [s]: each point is logged once, the strip grows block by block
PATH_CHUNK_S = 1.0


@dataclass(frozen=True)
class Series:
    """A time series of every variant: entity key, source column (SI), factor to the unit shown, view title
    and the short label of its series names."""

    key: str
    column: str
    factor: float
    unit: str
    title: str
    label: str

    def name(self, variant: str) -> str:
        """Series name with the unit, e.g. ``foma_pid yaw rate [deg/s]``."""
        return f"{variant} {self.label} [{self.unit}]"


#: series overlaid across variants; ``road_offset_m`` comes from :class:`~scenarios.outputs.road_frame.RoadFrame`
SERIES: tuple[Series, ...] = (
    Series("yaw_rate_deg_s", "yaw_rate_rad_s", DEG, "deg/s", "Yaw rate", "yaw rate"),
    Series("heading_dev_deg", "heading_dev_rad", DEG, "deg", "Heading deviation from the driver's intended heading",
           "heading dev"),
    Series("heading_deg", "heading_rad", DEG, "deg", "Heading (absolute)", "heading"),
    Series("lateral_dev_m", "lateral_dev_m", 1.0, "m", "Lateral deviation from the driver's intended motion",
           "lateral dev"),
    Series("road_offset_m", "offset_m", 1.0, "m", "Distance from the road (left +)", "from road"),
    Series("recoil_force_kn", "recoil_force_n", 1e-3, "kN", "Recoil force", "recoil"),
    Series("dist_yaw_moment_knm", "dist_mz_nm", 1e-3, "kN·m", "Disturbance yaw moment", "yaw moment"),
    Series("sideslip_deg", "sideslip_rad", DEG, "deg", "Sideslip", "sideslip"),
    Series("lateral_accel_m_s2", "lateral_accel_m_s2", 1.0, "m/s²", "Lateral acceleration", "lat accel"),
    Series("motor_voltage_v", "motor_voltage_v", 1.0, "V", "Steering motor voltage", "voltage"),
    Series("motor_current_a", "motor_current_a", 1.0, "A", "Steering motor current", "current"),
)

#: the per-variant road-wheel view: (series, colour, colour name, line width); one colour per role in every variant
WHEEL_SERIES: tuple[tuple[Series, tuple[int, int, int], str, float], ...] = (
    (Series("wheel/actual_deg", "wheel_angle_rad", DEG, "deg", "Actual", "actual"), (80, 170, 255), "blue", 2.5),
    (Series("wheel/command_deg", "wheel_angle_cmd_rad", DEG, "deg", "Command", "command"), (255, 150, 40), "orange",
     1.5),
    (Series("wheel/driver_deg", "driver_wheel_angle_rad", DEG, "deg", "Driver", "driver"), (175, 175, 175), "grey",
     1.0),
    (Series("wheel/correction_deg", "foma_correction_rad", DEG, "deg", "FOMA correction", "FOMA correction"),
     (90, 210, 90), "green", 1.0),
)


def series_by_key() -> dict[str, Series]:
    return {s.key: s for s in SERIES}


def entity_name(variant: str) -> str:
    """Variant name as one entity-path part (letters, digits, ``_``, ``-``)."""
    return re.sub(r"[^A-Za-z0-9_\-]", "_", variant) or "_"


def variant_root(variant: str) -> str:
    return f"/variants/{entity_name(variant)}"


def path_chunk_entity(variant: str, chunk: int) -> str:
    return f"{variant_root(variant)}/topdown/path/s{chunk:04d}"
