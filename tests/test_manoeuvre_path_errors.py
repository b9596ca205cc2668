"""Lateral path error of the metrics (:func:`scenarios.runtime.manoeuvres.path_errors`) against brute force.

Brute force: the signed distance to the nearest of all segments of the polyline (no search window).
Points stay within a few metres of the path, where the nearest segment is unique and the windowed
search must find the same one; tolerance 1e-12 m (same formula, only the search differs).
"""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.runtime.manoeuvres import build_path, path_errors, path_projection
from scenarios.runtime.schema import ConstantRadius, DoubleLaneChange, Straight


def _brute_force(path, xs, ys):
    px, py, _ = path
    dx, dy = np.diff(px), np.diff(py)
    out = np.empty(xs.shape[0])
    for i, (x, y) in enumerate(zip(xs, ys, strict=True)):
        w = np.clip(((x - px[:-1]) * dx + (y - py[:-1]) * dy) / (dx * dx + dy * dy), 0.0, 1.0)
        d2 = (x - px[:-1] - w * dx) ** 2 + (y - py[:-1] - w * dy) ** 2
        m = int(np.argmin(d2))
        out[i] = ((y - py[m]) * dx[m] - (x - px[m]) * dy[m]) / np.hypot(dx[m], dy[m])
    return out


@pytest.mark.parametrize("manoeuvre", [
    Straight(kind="straight"),
    DoubleLaneChange(kind="double_lane_change", start_m=20.0, change_length_m=25.0, hold_length_m=10.0, offset_m=3.5),
    ConstantRadius(kind="constant_radius", entry_length_m=10.0, radius_m=60.0, direction="left"),
])
def test_path_errors_match_the_nearest_segment(manoeuvre):
    path = build_path(manoeuvre, 150.0)
    rng = np.random.default_rng(2)
    s = np.linspace(0.0, 140.0, 700)
    px, py, ps = path
    x0, y0 = np.interp(s, ps, px), np.interp(s, ps, py)
    heading = np.unwrap(np.arctan2(np.gradient(y0), np.gradient(x0)))
    offset = rng.uniform(-2.0, 2.0, s.size)
    xs, ys = x0 - offset * np.sin(heading), y0 + offset * np.cos(heading)
    ours = path_errors(path, xs, ys)
    np.testing.assert_allclose(ours, _brute_force(path, xs, ys), rtol=0, atol=1e-12)
    assert np.abs(ours - offset).max() < 0.01  # and the offsets we put in (chord error of the polyline)


def test_a_single_point_far_along_a_curved_path():
    """The metrics ask for the end point alone: it must not be searched near the start only."""
    path = build_path(ConstantRadius(kind="constant_radius", entry_length_m=10.0, radius_m=60.0, direction="left"),
                      400.0)
    px, py, ps = path
    for s in (150.0, 300.0):
        x0, y0 = np.interp(s, ps, px), np.interp(s, ps, py)
        k = np.searchsorted(ps, s)
        heading = np.arctan2(py[k + 1] - py[k], px[k + 1] - px[k])
        x, y = np.array([x0 - np.sin(heading)]), np.array([y0 + np.cos(heading)])  # 1 m to the left
        assert path_errors(path, x, y)[0] == pytest.approx(1.0, abs=0.01)
        np.testing.assert_allclose(path_errors(path, x, y), _brute_force(path, x, y), rtol=0, atol=1e-12)


def test_road_heading_at_the_projection_is_the_circle_tangent():
    """On the constant-radius arc the road heading at a point's projection is the tangent s/R of the exact
    circle; interpolated between segment midpoints its error is the polyline's (spacing^2 / (8 R^2)-order
    chord effects and the 0.125 m half-segment at most: 2e-3 rad x 0.125/60); tolerance 1e-4 rad."""
    radius = 60.0
    path = build_path(ConstantRadius(kind="constant_radius", entry_length_m=10.0, radius_m=radius, direction="left"),
                      200.0)
    theta = np.linspace(0.1, 2.0, 400)
    offset = np.linspace(-1.5, 1.5, theta.size)
    xs = 10.0 + (radius - offset) * np.sin(theta)
    ys = radius - (radius - offset) * np.cos(theta)
    errors, heading = path_projection(path, xs, ys)
    np.testing.assert_allclose(heading, theta, rtol=0, atol=1e-4)
    np.testing.assert_allclose(errors, path_errors(path, xs, ys), rtol=0, atol=0)
