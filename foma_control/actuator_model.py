"""First-order model of the SIL actuator (steering plant + SILS cascade), identified before time zero.

The design models need ``1/(tau s + 1)`` from the commanded to the actual road-wheel angle. The SIL
actuator is nonlinear (voltage limit, friction, hydraulic valve) and its speed depends on the load:
the tyres' aligning moment acts on the road wheel like a spring of the vehicle's aligning stiffness,
in series with the linkage compliance K_SL. :func:`identify_time_constant` runs the closed tracking
loop (the same compiled plant, integrator and cascade as the co-simulation) for a step of the
configured size against that spring and fits tau by least squares on the normalised response.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from steering import plant as P
from steering.capability import loaded_response


def loaded_step_response(step_rad, aligning_stiffness_nm_per_rad, n_ticks, p, c, x0, n_substeps):
    """Road-wheel angle [rad] per tick for a wheel-angle step at tick 0 against ``-K_al * delta``.

    Exact sensors, no dead time: :func:`steering.capability.loaded_response` with a constant command
    and no external moment.
    """
    n = int(n_ticks)
    wheel, _ = loaded_response(np.full(n, float(step_rad)), np.zeros(n), float(aligning_stiffness_nm_per_rad),
                               p, c, x0, n_substeps)
    return wheel


@dataclass(frozen=True)
class ActuatorIdentification:
    """Fitted time constant, the load it was fitted under, and the response's key figures."""

    time_constant_s: float
    aligning_stiffness_nm_per_rad: float
    step_rad: float
    rise_63_s: float
    overshoot: float
    rms_fit_error: float


@functools.lru_cache(maxsize=16)
def identify_time_constant(plant, cascade, aligning_stiffness_nm_per_rad: float, step_rad: float,
                           window_s: float, n_substeps: int) -> ActuatorIdentification:
    """Fit ``1 - exp(-t/tau)`` to the normalised loaded step response over ``window_s``.

    Pure in its (hashable, frozen) arguments, so the last identifications are kept per process
    (a sweep varying only the shot reuses it).
    """
    dt = cascade.sample_time_s
    n = int(round(window_s / dt))
    resp = loaded_step_response(float(step_rad), float(aligning_stiffness_nm_per_rad), n, plant, cascade,
                                P.neutral_state(plant), int(n_substeps)) / step_rad
    t = np.arange(n) * dt

    def cost(tau: float) -> float:
        return float(np.mean((resp - (1.0 - np.exp(-t / tau))) ** 2))

    best = minimize_scalar(cost, bounds=(dt, window_s), method="bounded", options={"xatol": 1e-6})
    above = np.nonzero(resp >= 1.0 - np.exp(-1.0))[0]
    return ActuatorIdentification(
        time_constant_s=float(best.x),
        aligning_stiffness_nm_per_rad=float(aligning_stiffness_nm_per_rad),
        step_rad=float(step_rad),
        rise_63_s=float(t[above[0]]) if above.size else float("nan"),
        overshoot=float(max(resp.max() - 1.0, 0.0)),
        rms_fit_error=float(np.sqrt(best.fun)),
    )
