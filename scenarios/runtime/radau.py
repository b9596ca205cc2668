"""The loop's continuous part by Radau: an accuracy reference for its partitioned fixed-step scheme.

The coupled derivative of :mod:`scenarios.runtime.coupling` (recoil loads at the exact time, the
aligning moment fed back to the plant continuously) is advanced by ``scipy.integrate.solve_ivp``
(Radau) tick by tick with the discrete inputs held as the loop computed them (armature voltage for
the SIL actuator, road-wheel command for the ideal one), as :func:`steering.convergence.radau_replay`
does for the plant alone. Holding the loop's own discrete inputs isolates the integration and
coupling error (RK4 sub-steps, the extrapolated aligning-moment hold) from branch flips of the
controllers' limiters.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from scenarios.runtime import loop as L
from scenarios.runtime.columns import COL
from scenarios.runtime.coupling import CoupledPlant, coupled_jacobian, coupled_rhs, coupled_scratch
from steering import plant as SP
from vehicle import model as VM

#: default relative tolerance of the reference
RADAU_RTOL = 1e-10


def absolute_tolerances(sil: bool) -> np.ndarray:
    """Per-state absolute tolerance of the reference ([vehicle state, plant state (SIL)] order)."""
    atol = np.full(VM.N_STATES, 1e-10)
    atol[VM.WORLD_X] = atol[VM.WORLD_Y] = 1e-8  # m over hundreds of metres
    if not sil:
        return atol
    sa = np.full(SP.N_STATES, 1e-12)
    for i in (SP.X_SUPPLY_PRESSURE, SP.X_LEFT_PRESSURE, SP.X_RIGHT_PRESSURE):
        sa[i] = 1e-4  # Pa: 1e-10 of the 1e6 Pa working pressures (as steering.convergence)
    sa[SP.X_CURRENT] = 1e-9
    return np.concatenate([atol, sa])


def radau_reference(closed, traces: np.ndarray, rtol: float = RADAU_RTOL, n_ticks: int | None = None) -> dict[str, Any]:
    """Radau over the first ``n_ticks`` ticks (default: the whole run) of a built closed loop.

    ``traces`` are the loop's (:func:`scenarios.runtime.compose.simulate`); returns the yaw rate
    [rad/s] and road-wheel angle [rad] at ticks ``0..n_ticks`` and the wall time [s].
    """
    lp = closed.loop
    sil = lp.actuator_kind == L.ACTUATOR_SIL
    if lp.actuator_kind == L.ACTUATOR_RIG:
        raise ValueError("radau_reference: a rig closed loop has no plant on the host")
    n = lp.n_ticks if n_ticks is None else min(lp.n_ticks, n_ticks)
    h = lp.step_s
    nv = VM.N_STATES
    y = np.concatenate([lp.vehicle_state0, lp.plant_state0]) if sil else np.array(lp.vehicle_state0, dtype=float)
    held = traces[:, COL["motor_voltage_v" if sil else "wheel_angle_cmd_rad"]]
    scratch = coupled_scratch()
    atol = absolute_tolerances(sil)
    f0, f1 = np.empty(y.shape[0]), np.empty(y.shape[0])
    r = np.empty(n + 1)
    delta = np.empty(n + 1)
    seg = 0
    step = None
    t0 = time.perf_counter()
    for k in range(n + 1):
        r[k] = y[VM.YAW_RATE]
        delta[k] = y[nv + SP.X_ROAD_WHEEL_ANGLE] if sil else held[k]
        if k == n:
            break
        while seg + 1 < lp.friction_ticks.shape[0] and lp.friction_ticks[seg + 1] <= k:
            seg += 1
        cp = CoupledPlant(sil, lp.vehicle_params[seg], lp.plant, lp.aligning_index)
        u_k = float(held[k])

        def fun(t, yy, cp=cp, u_k=u_k):
            dy = np.empty_like(yy)
            coupled_rhs(t, yy, u_k, cp, lp.recoil, lp.turret, scratch, dy)
            return dy

        def jac(t, yy, cp=cp, u_k=u_k):
            out = np.empty((yy.shape[0], yy.shape[0]))
            coupled_jacobian(t, yy, u_k, cp, lp.recoil, lp.turret, scratch, f0, f1, out)
            return out

        ta, tb = k * h, (k + 1) * h
        sol = solve_ivp(fun, (ta, tb), y, method="Radau", rtol=rtol, atol=atol, jac=jac,
                        first_step=None if step is None else min(step, tb - ta))
        if not sol.success:
            raise RuntimeError(f"Radau reference failed at tick {k}: {sol.message}")
        y = sol.y[:, -1]
        step = float(np.diff(sol.t)[-1])
    wall = time.perf_counter() - t0
    return {"yaw_rate_rad_s": r, "road_wheel_angle_rad": delta, "wall_time_s": wall}
