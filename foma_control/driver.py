"""Driver model: path following with single-point preview, reaction delay and neuromuscular lag.

One driver tick (every ``period_s``), from the (possibly noisy) measured position and heading:

1. project the vehicle CG on the path polyline (forward search from the last projection);
2. take the path point ``d = max(d_min, preview_time * u)`` further along the path, express it in
   vehicle axes (``x_t``, ``y_t``) and ask for the curvature of the circle through it,
   ``kappa = 2 y_t / (x_t^2 + y_t^2)`` (pure pursuit);
3. turn the curvature into a road-wheel angle with the driver's internal steady-state model of the
   vehicle, ``delta = gain * (L_eff + K_us u^2) * kappa``, limited to ``max_wheel_angle_rad``;
4. delay it by ``reaction_delay_s`` (a FIFO of whole driver ticks);
5. pass it through the neuromuscular lag ``1/(T_n s + 1)``, discretised exactly for a held input:
   ``y <- a y + (1 - a) u`` with ``a = exp(-period/T_n)``; ``y`` is the driver's road-wheel angle.

Open-loop mode (``MODE_OPEN_LOOP``, the steer-step manoeuvre of a steering robot): the road-wheel
angle is the scheduled profile at the tick time, without delay or lag.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from scenarios.core.jit import kernel

MODE_PATH = 0.0
MODE_OPEN_LOOP = 1.0

# driver state slots
D_NEAR_INDEX = 0
D_LAG_OUTPUT = 1
D_DELAY_HEAD = 2
N_DRIVER_STATES = 3


class DriverNumeric(NamedTuple):
    """Compiled driver settings: the law's constants, the path polyline, the open-loop profile."""

    mode: float
    preview_time_s: float
    min_preview_distance_m: float
    gain: float
    effective_wheelbase_m: float
    understeer_rad_per_m_s2: float
    max_wheel_angle_rad: float
    delay_ticks: int
    lag_coefficient: float
    path_x_m: np.ndarray
    path_y_m: np.ndarray
    path_s_m: np.ndarray
    profile_time_s: np.ndarray
    profile_angle_rad: np.ndarray


@kernel
def path_point(s, j0, px, py, ps):
    """Point at arclength ``s`` on the polyline (linear interpolation), searching forward from ``j0``."""
    n = ps.shape[0]
    j = j0
    while j < n - 2 and ps[j + 1] < s:
        j += 1
    seg = ps[j + 1] - ps[j]
    w = (s - ps[j]) / seg
    if w > 1.0:
        w = 1.0
    return px[j] + w * (px[j + 1] - px[j]), py[j] + w * (py[j + 1] - py[j]), j


@kernel
def project(x, y, j0, px, py, ps):
    """(segment index, arclength, signed lateral offset left-positive) of (x, y) on the polyline.

    Forward search from ``j0`` while the next segment is closer: the vehicle moves forward along
    the path, so the projection index never has to go back.
    """
    n = ps.shape[0]
    j = j0
    best = 1e300
    jbest = j0
    sbest = 0.0
    lat = 0.0
    while j < n - 1:
        dx = px[j + 1] - px[j]
        dy = py[j + 1] - py[j]
        seg2 = dx * dx + dy * dy
        w = ((x - px[j]) * dx + (y - py[j]) * dy) / seg2
        if w < 0.0:
            w = 0.0
        elif w > 1.0:
            w = 1.0
        qx = px[j] + w * dx
        qy = py[j] + w * dy
        d2 = (x - qx) ** 2 + (y - qy) ** 2
        if d2 <= best:
            best = d2
            jbest = j
            sbest = ps[j] + w * (ps[j + 1] - ps[j])
            seg = math.sqrt(seg2)
            lat = ((y - py[j]) * dx - (x - px[j]) * dy) / seg
            j += 1
        else:
            break
    return jbest, sbest, lat


@kernel
def driver_reset(state, delay, initial_angle_rad):
    """At rest: projection index 0, lag output and delay line at ``initial_angle_rad``."""
    state[D_NEAR_INDEX] = 0.0
    state[D_LAG_OUTPUT] = initial_angle_rad
    state[D_DELAY_HEAD] = 0.0
    delay[:] = initial_angle_rad


@kernel
def profile_value(t, times, values):
    """Piecewise-constant profile: the value of the last breakpoint at or before ``t`` (0 before)."""
    out = 0.0
    for i in range(times.shape[0]):
        if times[i] <= t + 1e-12:
            out = values[i]
    return out


@kernel
def driver_step(t, x, y, heading, speed, dn, state, delay):
    """One driver tick; returns the driver's road-wheel angle (rad), held until the next tick."""
    if dn.mode == MODE_OPEN_LOOP:
        return profile_value(t, dn.profile_time_s, dn.profile_angle_rad)
    j, s, _ = project(x, y, int(state[D_NEAR_INDEX]), dn.path_x_m, dn.path_y_m, dn.path_s_m)
    state[D_NEAR_INDEX] = j
    d = max(dn.min_preview_distance_m, dn.preview_time_s * speed)
    tx, ty, _ = path_point(s + d, j, dn.path_x_m, dn.path_y_m, dn.path_s_m)
    c = math.cos(heading)
    sn = math.sin(heading)
    xt = c * (tx - x) + sn * (ty - y)
    yt = -sn * (tx - x) + c * (ty - y)
    kappa = 2.0 * yt / (xt * xt + yt * yt)
    wanted = dn.gain * (dn.effective_wheelbase_m + dn.understeer_rad_per_m_s2 * speed * speed) * kappa
    wanted = max(-dn.max_wheel_angle_rad, min(dn.max_wheel_angle_rad, wanted))
    # reaction delay: FIFO of delay_ticks + 1 slots; the slot about to be overwritten is the oldest
    head = int(state[D_DELAY_HEAD])
    delayed = wanted
    if dn.delay_ticks > 0:
        delayed = delay[head]
        delay[head] = wanted
        head += 1
        if head >= dn.delay_ticks:
            head = 0
        state[D_DELAY_HEAD] = head
    a = dn.lag_coefficient
    out = a * state[D_LAG_OUTPUT] + (1.0 - a) * delayed
    state[D_LAG_OUTPUT] = out
    return out
