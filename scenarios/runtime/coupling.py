"""The vehicle-steering coupling, written once: firing loads and road-wheel angle into the vehicle's
input, and the coupled derivative of [vehicle state, steering plant state].

The vehicle's road-wheel angle is the plant's (SIL) or the held command (ideal actuator); the plant
carries the vehicle's aligning moment (output ``aligning_index``). Three integrations use these:

- the loop (:mod:`scenarios.runtime.loop`), a partitioned scheme: the vehicle by RK4 at the base step
  with :func:`vehicle_inputs_into` at each stage, the plant by RK4 sub-steps with the aligning moment
  held at its mid-step extrapolation (the two derivatives are those called here);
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


class CoupledPlant(NamedTuple):
    """What the coupled derivative reads: actuator kind, vehicle and plant parameters, the loading output."""

    sil: bool                # True: the steering plant's states follow the vehicle's; False: wheel angle is an input
    vehicle: tuple           # vehicle.model VehicleNumeric (one road-friction segment)
    plant: tuple             # steering.plant.PlantNumeric
    aligning_index: int      # vehicle output that loads the plant (VM.OUT_ALIGNING_MOMENT or per wheel)


class CoupledScratch(NamedTuple):
    """Scratch arrays of the coupled derivative (allocated once by :func:`coupled_scratch`)."""

    loads: np.ndarray            # firing loads at the CG (firing.loadpath layout)
    vehicle_input: np.ndarray    # VM.N_INPUTS
    vehicle_output: np.ndarray   # VM.N_OUTPUTS
    plant_input: np.ndarray      # SP.N_INPUTS


def coupled_scratch() -> CoupledScratch:
    return CoupledScratch(np.zeros(6), np.zeros(VM.N_INPUTS), np.zeros(VM.N_OUTPUTS), np.zeros(SP.N_INPUTS))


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
def coupled_derivatives_into(t, y, held, cp, uv, yv, us, dy):
    """d/dt of ``y`` = [vehicle state, plant state (SIL)] into ``dy``; returns (wheel angle, aligning moment).

    ``uv`` carries the disturbance loads (set by the caller); ``held`` is the armature voltage [V]
    (SIL) or the road-wheel angle [rad] (ideal actuator), held by the caller.
    """
    nv = VM.N_STATES
    uv[VM.ROAD_WHEEL_ANGLE] = y[nv + SP.X_ROAD_WHEEL_ANGLE] if cp.sil else held
    VM.evaluate_into(t, y[:nv], uv, cp.vehicle, dy[:nv], yv)
    moment = yv[cp.aligning_index]
    if cp.sil:
        us[SP.U_VOLTAGE] = held
        us[SP.U_ALIGNING_MOMENT] = moment
        SP.derivatives_into(y[nv:], us, cp.plant, dy[nv:])
    return uv[VM.ROAD_WHEEL_ANGLE], moment


@kernel
def coupled_rhs(t, y, held, cp, recoil, turret, scratch, dy):
    """:func:`coupled_derivatives_into` with the recoil loads at ``t`` and the heading of ``y``."""
    wheel = y[VM.N_STATES + SP.X_ROAD_WHEEL_ANGLE] if cp.sil else held
    vehicle_inputs_into(t, y[VM.HEADING], wheel, recoil, turret, scratch.loads, scratch.vehicle_input)
    coupled_derivatives_into(t, y, held, cp, scratch.vehicle_input, scratch.vehicle_output, scratch.plant_input, dy)


@njit
def coupled_jacobian(t, y, held, cp, recoil, turret, scratch, f0, f1, jac):
    """Forward-difference Jacobian of :func:`coupled_rhs` into ``jac`` (one compiled call, not n Python calls)."""
    coupled_rhs(t, y, held, cp, recoil, turret, scratch, f0)
    yy = y.copy()
    n = y.shape[0]
    for j in range(n):
        dj = 1.49e-8 * max(abs(y[j]), 1e-3)
        yy[j] = y[j] + dj
        coupled_rhs(t, yy, held, cp, recoil, turret, scratch, f1)
        for i in range(n):
            jac[i, j] = (f1[i] - f0[i]) / dj
        yy[j] = y[j]
