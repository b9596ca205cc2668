"""Ziegler-Nichols tuning of the cascade on the linearised plant (the paper's method, section 4).

Closed-loop (ultimate-gain) method, one loop at a time, inner first:

1. the sampled plant (zero-order hold at the controller period) from voltage to column
   angle under proportional control: the ultimate gain K_u is the gain margin and T_u
   the period of the phase-crossover frequency (python-control ``stability_margins``);
2. the inner loop closed with its Ziegler-Nichols PID; the outer plant from the
   wheel-equivalent demand (column reference / steering ratio) to the road-wheel
   angle, again under proportional control.

Classic Ziegler-Nichols PID: P = 0.6 K_u, T_i = T_u / 2, T_d = T_u / 8, reported in the
ideal form of the presets (I = 1/T_i, D = T_d).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import control
import numpy as np

from steering.linear import linearize_plant
from steering.parameters import SteeringParams


@dataclass(frozen=True)
class UltimatePoint:
    """Ultimate gain and period of one loop under proportional control."""

    gain: float
    period_s: float


@dataclass(frozen=True)
class ZieglerNicholsResult:
    """Ultimate points and the classic Ziegler-Nichols PID of both loops (ideal form)."""

    inner: UltimatePoint
    outer: UltimatePoint
    inner_gains: dict[str, float]
    outer_gains: dict[str, float]

    def as_dict(self) -> dict:
        return asdict(self)


def _response(loop, omega: float) -> complex:
    return complex(np.squeeze(loop(np.exp(1j * omega * loop.dt))))


def ultimate_point(loop: control.StateSpace, n_grid: int = 4000) -> UltimatePoint:
    """K_u and T_u of ``K * loop`` (discrete SISO) in negative feedback.

    Phase crossovers are the frequencies where L(e^{j w dt}) is real and negative; they
    are bracketed on a logarithmic grid up to the Nyquist frequency and refined with
    Brent's method. K_u = 1/|L| at the crossover with the largest |L| (the first gain
    at which a closed-loop pole reaches the unit circle).
    """
    from scipy.optimize import brentq

    nyquist = math.pi / loop.dt
    grid = np.geomspace(1e-2, 0.999 * nyquist, n_grid)
    values = np.array([_response(loop, w) for w in grid])
    best: tuple[float, float] | None = None
    for k in range(n_grid - 1):
        if np.sign(values[k].imag) != np.sign(values[k + 1].imag):
            w = brentq(lambda om: _response(loop, om).imag, grid[k], grid[k + 1], xtol=1e-12)
            value = _response(loop, w)
            if value.real < 0.0 and (best is None or abs(value) > best[1]):
                best = (w, abs(value))
    if best is None:
        raise ValueError("the loop has no phase crossover below the Nyquist frequency: no ultimate point")
    return UltimatePoint(1.0 / best[1], 2.0 * math.pi / best[0])


def zn_pid(point: UltimatePoint) -> dict[str, float]:
    """Classic Ziegler-Nichols PID in ideal form: {p, i_per_s, d_s}."""
    return {"p": 0.6 * point.gain, "i_per_s": 2.0 / point.period_s, "d_s": point.period_s / 8.0}


def discrete_pid(gains: dict[str, float], dt: float, filter_s: float) -> control.TransferFunction:
    """Sampled ideal PID with the filtered backward-difference derivative of the cascade."""
    z = control.tf([1.0, 0.0], [1.0], dt)
    kp = gains["p"]
    ki = kp * gains["i_per_s"]
    kd = kp * gains["d_s"]
    return kp + ki * dt * z / (z - 1) + kd * (z - 1) / ((filter_s + dt) * z - filter_s)


def ziegler_nichols(plant: SteeringParams, dt: float = 1e-3, filter_s: float = 0.01) -> ZieglerNicholsResult:
    """Tune both loops on ``plant`` linearised at rest; see the module docstring."""
    sampled = control.c2d(linearize_plant(plant.numeric()), dt, method="zoh")
    to_column = sampled[0, 0]
    inner_point = ultimate_point(to_column)
    inner_gains = zn_pid(inner_point)
    c_inner = discrete_pid(inner_gains, dt, filter_s)
    # column reference -> voltage -> (column, wheel); loop closed on the column angle
    ratio = plant.overall_steering_ratio
    forward = control.ss(sampled) * control.ss(c_inner)
    column_feedback = control.ss([], [], [], [[1.0, 0.0]], dt)
    closed = control.feedback(forward, column_feedback, sign=-1)
    outer_plant = ratio * closed[1, 0]
    outer_point = ultimate_point(outer_plant)
    return ZieglerNicholsResult(inner_point, outer_point, inner_gains, zn_pid(outer_point))
