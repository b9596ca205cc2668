"""Turret azimuth and elevation (fixed, scheduled with slew-rate limits, or stabilised) and the
trunnion position relative to the vehicle CG.

Azimuth ``psi_t`` is relative to the hull, 0 forward, positive to the left (about +z); elevation
``theta_e`` positive up. The trunnion sits at ``ring_centre + R_z(psi_t) * (trunnion_forward, 0,
trunnion_height)`` in hull axes from the CG (DESIGN.md section 5's P = (x_t, y_t, z_t)).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from scenarios.core.jit import kernel
from scenarios.core.parameters import FrozenParams, ParameterError, validate_model

MODE_FIXED = 0.0
MODE_SCHEDULED = 1.0
MODE_STABILISED = 2.0


class TurretGeometry(FrozenParams):
    """Turret-ring centre from the CG (hull axes) and the trunnion offset in the turret frame."""

    ring_centre_x_m: float
    ring_centre_y_m: float
    ring_centre_z_m: float
    trunnion_forward_m: float
    trunnion_height_m: float


class TurretNumeric(NamedTuple):
    """Numba-compatible turret description (see :func:`turret_angles`).

    Scheduled mode: piecewise-linear azimuth (unwrapped) and elevation trajectories, already
    rate-limited. Stabilised mode: ``bearing_rad`` (world, from the X axis, positive left) and a
    fixed elevation ``elevation_rad``. Fixed mode: ``azimuth_rad``, ``elevation_rad``.
    """

    mode: float
    azimuth_rad: float
    elevation_rad: float
    bearing_rad: float
    az_time_s: np.ndarray
    az_rad: np.ndarray
    el_time_s: np.ndarray
    el_rad: np.ndarray
    ring_centre_x_m: float
    ring_centre_y_m: float
    ring_centre_z_m: float
    trunnion_forward_m: float
    trunnion_height_m: float


def geometry(**values: float) -> TurretGeometry:
    """Validated :class:`TurretGeometry` from keyword values (errors name the field)."""
    return validate_model(TurretGeometry, values, "turret")


_EMPTY = np.zeros(0)


def _geom(g: TurretGeometry) -> dict:
    return dict(ring_centre_x_m=g.ring_centre_x_m, ring_centre_y_m=g.ring_centre_y_m,
                ring_centre_z_m=g.ring_centre_z_m, trunnion_forward_m=g.trunnion_forward_m,
                trunnion_height_m=g.trunnion_height_m)


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{name}: must be finite, got {value!r}")
    return value


def fixed_turret(g: TurretGeometry, azimuth_rad: float, elevation_rad: float) -> TurretNumeric:
    """Turret held at a fixed azimuth and elevation."""
    return TurretNumeric(MODE_FIXED, _finite("azimuth_rad", azimuth_rad), _finite("elevation_rad", elevation_rad),
                         0.0, _EMPTY, _EMPTY, _EMPTY, _EMPTY, **_geom(g))


def stabilised_turret(g: TurretGeometry, bearing_rad: float, elevation_rad: float) -> TurretNumeric:
    """Turret stabilised on a world bearing: azimuth = bearing - hull heading (ideal stabiliser)."""
    return TurretNumeric(MODE_STABILISED, 0.0, _finite("elevation_rad", elevation_rad),
                         _finite("bearing_rad", bearing_rad), _EMPTY, _EMPTY, _EMPTY, _EMPTY, **_geom(g))


def _rate_limited(times: np.ndarray, targets: np.ndarray, rate: float, wrap: bool) -> tuple[np.ndarray, np.ndarray]:
    """Breakpoints of the angle that moves toward each target at ``rate`` from its command time."""
    out_t = [times[0]]
    out_a = [targets[0]]
    angle = targets[0]
    for j in range(1, len(times)):
        target = targets[j]
        if wrap:  # shortest way round
            target = angle + (target - angle + math.pi) % (2.0 * math.pi) - math.pi
        t0 = times[j]
        t_next = times[j + 1] if j + 1 < len(times) else math.inf
        out_t.append(t0)
        out_a.append(angle)
        t_reach = t0 + abs(target - angle) / rate
        if t_reach <= t_next:
            out_t.append(t_reach)
            out_a.append(target)
            angle = target
        else:
            angle = angle + math.copysign(rate * (t_next - t0), target - angle)
    return np.array(out_t), np.array(out_a)


def scheduled_turret(g: TurretGeometry, schedule: Sequence[tuple[float, float, float]],
                     azimuth_rate_rad_s: float, elevation_rate_rad_s: float) -> TurretNumeric:
    """Turret following commanded (time s, azimuth rad, elevation rad) points at rate limits.

    The turret starts at the first point's angles; at each later command time it slews toward the
    new angles at the rate limits (azimuth the shorter way round) and holds them when reached.
    """
    sched = np.asarray(schedule, dtype=np.float64)
    if sched.ndim != 2 or sched.shape[1] != 3 or sched.shape[0] < 1 or not np.all(np.isfinite(sched)):
        raise ParameterError("schedule: expected rows of finite (time_s, azimuth_rad, elevation_rad)")
    if np.any(np.diff(sched[:, 0]) <= 0.0):
        raise ParameterError("schedule: command times must increase strictly")
    for name, rate in (("azimuth_rate_rad_s", azimuth_rate_rad_s), ("elevation_rate_rad_s", elevation_rate_rad_s)):
        if not (math.isfinite(rate) and rate > 0.0):
            raise ParameterError(f"{name}: must be a finite number > 0, got {rate!r}")
    az_t, az = _rate_limited(sched[:, 0], sched[:, 1], float(azimuth_rate_rad_s), wrap=True)
    el_t, el = _rate_limited(sched[:, 0], sched[:, 2], float(elevation_rate_rad_s), wrap=False)
    return TurretNumeric(MODE_SCHEDULED, 0.0, 0.0, 0.0, az_t, az, el_t, el, **_geom(g))


@kernel
def _interp_hold(t, tt, vv):
    n = tt.shape[0]
    if t <= tt[0]:
        return vv[0]
    if t >= tt[n - 1]:
        return vv[n - 1]
    j = np.searchsorted(tt, t, side="right") - 1
    if tt[j + 1] == tt[j]:
        return vv[j + 1]
    w = (t - tt[j]) / (tt[j + 1] - tt[j])
    return (1.0 - w) * vv[j] + w * vv[j + 1]


@kernel
def wrap_angle(a):
    """Angle wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@kernel
def turret_angles(t, heading_rad, tn):
    """(azimuth rad relative to the hull, wrapped; elevation rad) at time ``t`` and hull heading."""
    if tn.mode == MODE_FIXED:
        return wrap_angle(tn.azimuth_rad), tn.elevation_rad
    if tn.mode == MODE_STABILISED:
        return wrap_angle(tn.bearing_rad - heading_rad), tn.elevation_rad
    return wrap_angle(_interp_hold(t, tn.az_time_s, tn.az_rad)), _interp_hold(t, tn.el_time_s, tn.el_rad)


@kernel
def trunnion_position(azimuth_rad, tn):
    """Trunnion position (x, y, z) in m from the CG, hull axes, at turret azimuth ``azimuth_rad``."""
    c = math.cos(azimuth_rad)
    s = math.sin(azimuth_rad)
    return (tn.ring_centre_x_m + c * tn.trunnion_forward_m,
            tn.ring_centre_y_m + s * tn.trunnion_forward_m,
            tn.ring_centre_z_m + tn.trunnion_height_m)
