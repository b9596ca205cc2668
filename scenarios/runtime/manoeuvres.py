"""Manoeuvre geometry: the path a driver follows, as a polyline in world axes (X forward, Y left).

The vehicle starts at the origin heading along +X. Every path begins 20 m behind the start (so the
first projection is interior) and extends past the distance the vehicle can cover plus the preview.
Lane changes use the cosine transition ``Y = offset * (1 - cos(pi xi))/2``, continuous in slope.
"""

from __future__ import annotations

import math

import numpy as np

from scenarios.core.jit import kernel
from scenarios.runtime.schema import ConstantRadius, DoubleLaneChange, LaneChange, SteerStep, Straight

#: spacing of the path polyline (m): the chord error of a 10 m radius at 0.25 m is 0.8 mm
PATH_SPACING_M = 0.25
PATH_START_M = -20.0


def _transition(x: np.ndarray, start: float, length: float) -> np.ndarray:
    xi = np.clip((x - start) / length, 0.0, 1.0)
    return 0.5 * (1.0 - np.cos(np.pi * xi))


def _arclength(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))]) + PATH_START_M


def build_path(manoeuvre, length_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(X, Y, arclength) of the manoeuvre's path covering ``length_m`` ahead; None for open loop."""
    if isinstance(manoeuvre, SteerStep):
        return None
    if isinstance(manoeuvre, ConstantRadius):
        x0 = np.arange(PATH_START_M, manoeuvre.entry_length_m, PATH_SPACING_M)
        y0 = np.zeros_like(x0)
        arc = np.arange(0.0, max(length_m - manoeuvre.entry_length_m, 0.0) + 2 * PATH_SPACING_M, PATH_SPACING_M)
        theta = arc / manoeuvre.radius_m
        side = 1.0 if manoeuvre.direction == "left" else -1.0
        x1 = manoeuvre.entry_length_m + manoeuvre.radius_m * np.sin(theta)
        y1 = side * manoeuvre.radius_m * (1.0 - np.cos(theta))
        x, y = np.concatenate([x0, x1]), np.concatenate([y0, y1])
        return x, y, _arclength(x, y)
    x = np.arange(PATH_START_M, length_m + 2 * PATH_SPACING_M, PATH_SPACING_M)
    if isinstance(manoeuvre, Straight):
        y = np.zeros_like(x)
    elif isinstance(manoeuvre, LaneChange):
        y = manoeuvre.offset_m * _transition(x, manoeuvre.start_m, manoeuvre.length_m)
    elif isinstance(manoeuvre, DoubleLaneChange):
        up = _transition(x, manoeuvre.start_m, manoeuvre.change_length_m)
        down_start = manoeuvre.start_m + manoeuvre.change_length_m + manoeuvre.hold_length_m
        down = _transition(x, down_start, manoeuvre.change_length_m)
        y = manoeuvre.offset_m * (up - down)
    else:  # pragma: no cover - the schema's union is exhaustive
        raise TypeError(f"unknown manoeuvre {manoeuvre!r}")
    return x, y, _arclength(x, y)


def path_heading_at(path: tuple[np.ndarray, np.ndarray, np.ndarray], distance_m: np.ndarray) -> np.ndarray:
    """Path tangent heading (rad, unwrapped) at arclength ``distance_m`` from the start point."""
    x, y, s = path
    heading = np.unwrap(np.arctan2(np.diff(y), np.diff(x)))
    mid = 0.5 * (s[1:] + s[:-1])
    return np.interp(distance_m, mid, heading)


def path_errors(path, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """Signed lateral distance (m, left positive) of each point from the polyline (compiled, for metrics).

    The first point is projected on every segment; each later one on the segments from 40 before to
    399 after the previous point's nearest segment (points in order along the path; the nearest
    wins, the first on a tie).
    """
    return path_projection(path, xs, ys)[0]


def path_projection(path, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(signed lateral distance [m], road heading [rad, unwrapped along the path]) at each point's projection
    on its nearest segment, as :func:`path_errors`; the heading is interpolated along the path between
    segment midpoints (:func:`path_heading_at`: a segment's own heading would step by curvature x spacing,
    0.4 deg in the bundled double lane change)."""
    px, py, arc = path
    out = np.empty(xs.shape[0])
    where = np.empty(xs.shape[0])
    _path_errors_into(np.ascontiguousarray(px, dtype=float), np.ascontiguousarray(py, dtype=float),
                      np.ascontiguousarray(xs, dtype=float), np.ascontiguousarray(ys, dtype=float), out, where)
    return out, path_heading_at(path, np.interp(where, np.arange(arc.size), arc))


@kernel
def _path_errors_into(px, py, xs, ys, out, where):
    j = 0
    n = px.shape[0]
    for i in range(xs.shape[0]):
        lo, hi = (0, n - 1) if i == 0 else (max(j - 40, 0), min(j + 400, n - 1))
        best = np.inf
        m = lo
        w_best = 0.0
        for q in range(lo, hi):
            dx, dy = px[q + 1] - px[q], py[q + 1] - py[q]
            w = ((xs[i] - px[q]) * dx + (ys[i] - py[q]) * dy) / (dx * dx + dy * dy)
            w = min(max(w, 0.0), 1.0)
            ex, ey = xs[i] - (px[q] + w * dx), ys[i] - (py[q] + w * dy)
            d2 = ex * ex + ey * ey
            if d2 < best:
                best = d2
                m = q
                w_best = w
        j = m
        where[i] = m + w_best
        dx, dy = px[m + 1] - px[m], py[m + 1] - py[m]
        out[i] = ((ys[i] - py[m]) * dx - (xs[i] - px[m]) * dy) / math.hypot(dx, dy)
