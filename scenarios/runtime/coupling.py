"""The vehicle-steering coupling, written once: firing loads and road-wheel angle into the vehicle's
input, and the coupled derivative of [vehicle state, steering plant state].

The vehicle's road-wheel angle is the plant's (SIL) or the held command (ideal actuator); the plant
carries the vehicle's aligning moment (output ``aligning_index``). Three integrations use these:

- the loop (:mod:`scenarios.runtime.loop`), a partitioned multirate scheme: the vehicle by RK4 over its
  step (the reference step, or the base step over recoil pulses) with :func:`vehicle_inputs_into` at
  each stage, the plant by RK4 sub-steps every base step with the aligning moment held at its value
  extrapolated from the last vehicle evaluations (the two derivatives are those called here);
- :func:`scenarios.runtime.nlsys.as_nlsys`, the coupled plant for python-control, loads as inputs;
- :mod:`scenarios.runtime.radau`, the continuous coupling by Radau, loads at the exact times.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from firing.loadpath import FX, FY, MX, MZ, firing_loads_into
from scenarios.core.jit import kernel, njit
from steering import plant as SP
from vehicle import model as VM

#: coupled input vector (the inputs of :func:`scenarios.runtime.nlsys.as_nlsys`, in this order)
U_HELD = 0  # armature voltage [V] (SIL) or road-wheel angle [rad] (ideal actuator), held by the caller
U_FX = 1  # disturbance loads at the CG, vehicle frame [N, N, N m, N m]
U_FY = 2
U_MX = 3
U_MZ = 4
N_INPUTS = 5


class CoupledPlant(NamedTuple):
    """The coupled model's parameters: actuator kind, vehicle and plant parameters, the loading output."""

    sil: bool                # True: the steering plant's states follow the vehicle's; False: wheel angle is an input
    vehicle: tuple           # vehicle.model VehicleNumeric (one road-friction segment)
    plant: tuple             # steering.plant.PlantNumeric
    aligning_index: int      # vehicle output that loads the plant (VM.OUT_ALIGNING_MOMENT or per wheel)


class CoupledScratch(NamedTuple):
    """The coupled model's working storage and outputs (allocated once by :func:`coupled_scratch`)."""

    loads: np.ndarray            # firing loads at the CG (firing.loadpath layout)
    input: np.ndarray            # coupled input vector (U_* layout), for callers that compute it
    vehicle_input: np.ndarray    # VM.N_INPUTS: the vehicle's input (road-wheel angle and loads) last used
    vehicle_output: np.ndarray   # VM.N_OUTPUTS: the vehicle's outputs (aligning moment among them)
    plant_input: np.ndarray      # SP.N_INPUTS
    plant_output: np.ndarray     # SP.N_OUTPUTS


def coupled_scratch() -> CoupledScratch:
    return CoupledScratch(np.zeros(6), np.zeros(N_INPUTS), np.zeros(VM.N_INPUTS), np.zeros(VM.N_OUTPUTS),
                          np.zeros(SP.N_INPUTS), np.zeros(SP.N_OUTPUTS))


@kernel
def vehicle_inputs_into(t, heading, wheel_angle, recoil, turret, loads, uv):
    """Recoil loads at time ``t`` [s] and hull heading [rad], and the road-wheel angle [rad], into ``uv``.

    ``loads`` receives the firing loads at the CG; returns the recoil force [N].
    """
    force = firing_loads_into(t, heading, recoil, turret, loads)
    uv[VM.DISTURBANCE_FX] = loads[FX]
    uv[VM.DISTURBANCE_FY] = loads[FY]
    uv[VM.DISTURBANCE_MX] = loads[MX]
    uv[VM.DISTURBANCE_MZ] = loads[MZ]
    uv[VM.ROAD_WHEEL_ANGLE] = wheel_angle
    return force


@kernel
def coupled_derivatives_into(t, x, u, p, dx, y):
    """d/dt of ``x`` = [vehicle state, plant state (SIL)] into ``dx`` for the input ``u`` (U_* layout).

    The project's model-function signature: ``p`` a :class:`CoupledPlant`, ``y`` a :class:`CoupledScratch`
    whose ``vehicle_input`` and ``vehicle_output`` hold the road-wheel angle and the aligning moment
    (output ``p.aligning_index``) afterwards.
    """
    nv = VM.N_STATES
    uv = y.vehicle_input
    uv[VM.DISTURBANCE_FX] = u[U_FX]
    uv[VM.DISTURBANCE_FY] = u[U_FY]
    uv[VM.DISTURBANCE_MX] = u[U_MX]
    uv[VM.DISTURBANCE_MZ] = u[U_MZ]
    uv[VM.ROAD_WHEEL_ANGLE] = x[nv + SP.X_ROAD_WHEEL_ANGLE] if p.sil else u[U_HELD]
    VM.evaluate_into(t, x[:nv], uv, p.vehicle, dx[:nv], y.vehicle_output)
    if p.sil:
        us = y.plant_input
        us[SP.U_VOLTAGE] = u[U_HELD]
        us[SP.U_ALIGNING_MOMENT] = y.vehicle_output[p.aligning_index]
        SP.derivatives_into(t, x[nv:], us, p.plant, dx[nv:], y.plant_output)


@kernel
def coupled_rhs(t, x, held, p, recoil, turret, y, dx):
    """:func:`coupled_derivatives_into` with the recoil loads at ``t`` and the heading of ``x``."""
    u, loads = y.input, y.loads
    firing_loads_into(t, x[VM.HEADING], recoil, turret, loads)
    u[U_HELD] = held
    u[U_FX] = loads[FX]
    u[U_FY] = loads[FY]
    u[U_MX] = loads[MX]
    u[U_MZ] = loads[MZ]
    coupled_derivatives_into(t, x, u, p, dx, y)


@njit
def coupled_jacobian(t, x, held, p, recoil, turret, y, f0, f1, jac):
    """Forward-difference Jacobian of :func:`coupled_rhs` into ``jac`` (one compiled call, not n Python calls)."""
    coupled_rhs(t, x, held, p, recoil, turret, y, f0)
    xx = x.copy()
    n = x.shape[0]
    for j in range(n):
        dj = 1.49e-8 * max(abs(x[j]), 1e-3)
        xx[j] = x[j] + dj
        coupled_rhs(t, xx, held, p, recoil, turret, y, f1)
        for i in range(n):
            jac[i, j] = (f1[i] - f0[i]) / dj
        xx[j] = x[j]
