"""The along-road frame of the top-down view: distance driven and signed distance from the road.

A run's road is the polyline of its manoeuvre (``summary["scenario"]["manoeuvre"]``, built by
:func:`scenarios.runtime.manoeuvres.build_path`); the distance from it is
:func:`~scenarios.runtime.manoeuvres.path_errors`, the function of the path-error metrics. A run
without a road (open-loop steer step, or a summary that does not record one) is measured from the
line through its first sample along its first heading. :class:`RoadFrame` keeps the distance
driven across blocks, so a live sink and a whole run give the same coordinates.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

#: road polyline beyond the distance driven [m]: the road drawn ahead of the last hull
ROAD_AHEAD_M = 10.0
#: the distance from the road is measured every this long [s] and linear in the distance driven between
#: (0.11 m apart at 40 km/h; the offset changes over seconds, as the path-error metrics assume)
NODE_SPACING_S = 0.01


def road_polyline(summary: Mapping[str, Any], length_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(x [m], y [m], arclength [m]) of the run's road covering ``length_m``; None without a road."""
    scenario = summary.get("scenario") if isinstance(summary, Mapping) else None
    manoeuvre = scenario.get("manoeuvre") if isinstance(scenario, Mapping) else None
    if not isinstance(manoeuvre, Mapping) or manoeuvre.get("kind") in (None, "steer_step"):
        return None
    from pydantic import TypeAdapter, ValidationError

    from scenarios.runtime.manoeuvres import build_path
    from scenarios.runtime.schema import Manoeuvre

    try:
        parsed = TypeAdapter(Manoeuvre).validate_python(dict(manoeuvre))
    except ValidationError:
        return None
    return build_path(parsed, max(float(length_m), 1.0) + ROAD_AHEAD_M)


def nice_exaggeration(largest_offset_m: float, length_m: float, share: float = 0.12) -> float:
    """Lateral scale factor (1, 2, 5 x 10^k, at least 1) that draws ``largest_offset_m`` as at most
    ``share`` of ``length_m``."""
    if not (largest_offset_m > 0 and math.isfinite(largest_offset_m)):
        return 1.0
    target = share * max(length_m, 1.0) / largest_offset_m
    return 1.0 if target <= 1.0 else nice_125(target)


def nice_125(limit: float) -> float:
    """The largest 1, 2 or 5 x 10^k not above ``limit`` (> 0; a value within round-off of one counts as it)."""
    decade = 10.0 ** math.floor(math.log10(limit))
    return max(m * decade for m in (1.0, 2.0, 5.0) if m * decade <= limit * (1 + 1e-12))


class RoadFrame:
    """Along-road coordinates of a trace, block by block.

    :meth:`update` returns ``distance_m`` (driven since the first sample, the along-road coordinate),
    ``offset_m`` (signed distance from the road, positive left; with a road measured at the first
    sample of every :data:`NODE_SPACING_S` slot and at the block's last sample, linear between) and
    ``relative_heading_rad`` (heading against the road's tangent there).
    """

    def __init__(self, road: tuple[np.ndarray, np.ndarray, np.ndarray] | None) -> None:
        self.road = road
        self._last: tuple[float, float, float] | None = None  # x, y, distance of the previous sample
        self._line: tuple[float, float, float] | None = None  # x0, y0, heading0 without a road
        self._slot = -1.0  # last NODE_SPACING_S slot measured

    def update(self, cols: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        x, y, heading = cols["x_m"], cols["y_m"], cols["heading_rad"]
        if self._last is None:
            self._last = (float(x[0]), float(y[0]), 0.0)
            self._line = (float(x[0]), float(y[0]), float(heading[0]))
        x_prev, y_prev, s_prev = self._last
        steps = np.hypot(np.diff(x, prepend=x_prev), np.diff(y, prepend=y_prev))
        distance = s_prev + np.cumsum(steps)
        self._last = (float(x[-1]), float(y[-1]), float(distance[-1]))
        if self.road is None:
            x0, y0, psi0 = self._line
            offset = -(x - x0) * math.sin(psi0) + (y - y0) * math.cos(psi0)
            tangent = np.full_like(distance, psi0)
        else:
            from scenarios.runtime.manoeuvres import path_errors, path_heading_at

            t = cols["time_s"]
            slot = np.floor(t / NODE_SPACING_S + 1e-6)
            nodes = np.flatnonzero(np.diff(slot, prepend=self._slot) > 0)
            nodes = np.union1d(nodes, [t.size - 1])
            self._slot = float(slot[-1])
            offset = np.interp(distance, distance[nodes], path_errors(self.road, x[nodes], y[nodes]))
            tangent = path_heading_at(self.road, distance)
        relative = np.angle(np.exp(1j * (heading - tangent)))
        return {"distance_m": distance, "offset_m": offset, "relative_heading_rad": relative}
