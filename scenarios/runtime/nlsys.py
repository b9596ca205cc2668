"""``as_nlsys()``: the coupled plant (vehicle + steering plant) as a python-control ``NonlinearIOSystem``.

For users who design in python-control. One model definition: the update function is the coupled
derivative of :mod:`scenarios.runtime.coupling` (the vehicle's and the plant's compiled derivatives,
the aligning moment fed from the vehicle to the plant continuously). Inputs (named):
``armature_voltage_v`` (SIL actuator) or ``road_wheel_angle_rad`` (ideal actuator), then
``disturbance_fx_n``, ``disturbance_fy_n``, ``disturbance_mx_nm``, ``disturbance_mz_nm`` (loads at
the CG, vehicle frame, as the firing load path gives them). States: the vehicle's
:data:`vehicle.model.STATE_NAMES` then (SIL) the plant's :data:`steering.plant.STATE_NAMES`. Outputs:
:data:`OUTPUT_NAMES`. Vehicle parameters: the first road-friction segment of the closed loop.
"""

from __future__ import annotations

import control
import numpy as np

from scenarios.runtime import loop as L
from scenarios.runtime.columns import COL
from scenarios.runtime.coupling import CoupledPlant, coupled_derivatives_into, coupled_scratch, vehicle_inputs_into
from steering import plant as SP
from vehicle import model as VM

DISTURBANCE_NAMES = ("disturbance_fx_n", "disturbance_fy_n", "disturbance_mx_nm", "disturbance_mz_nm")
OUTPUT_NAMES = (
    "yaw_rate_rad_s",
    "heading_rad",
    "lateral_velocity_m_s",
    "world_x_m",
    "world_y_m",
    "road_wheel_angle_rad",
    "aligning_moment_nm",
)


def as_nlsys(closed, name: str = "foma_plant") -> control.NonlinearIOSystem:
    """The coupled plant of a built closed loop (:func:`scenarios.runtime.compose.build_closed_loop`)."""
    lp = closed.loop
    if lp.actuator_kind == L.ACTUATOR_RIG:
        raise ValueError("as_nlsys: a rig closed loop has no plant on the host")
    sil = lp.actuator_kind == L.ACTUATOR_SIL
    cp = CoupledPlant(sil, lp.vehicle_params[0], lp.plant, lp.aligning_index)
    n = VM.N_STATES + (SP.N_STATES if sil else 0)
    scratch = coupled_scratch()

    def _eval(x, u):
        dx = np.zeros(n)
        coupled_derivatives_into(0.0, np.ascontiguousarray(x, dtype=np.float64),
                                 np.ascontiguousarray(u, dtype=np.float64), cp, dx, scratch)
        return dx, scratch.vehicle_input[VM.ROAD_WHEEL_ANGLE], scratch.vehicle_output[lp.aligning_index]

    def updfcn(t, x, u, params):
        return _eval(x, u)[0]

    def outfcn(t, x, u, params):
        _, wheel, moment = _eval(x, u)
        return np.array(
            [x[VM.YAW_RATE], x[VM.HEADING], x[VM.LATERAL_VELOCITY], x[VM.WORLD_X], x[VM.WORLD_Y], wheel, moment]
        )

    first = "armature_voltage_v" if sil else "road_wheel_angle_rad"
    states = list(VM.STATE_NAMES) + ([f"steering_{s}" for s in SP.STATE_NAMES] if sil else [])
    sys = control.nlsys(
        updfcn, outfcn, states=states, inputs=[first, *DISTURBANCE_NAMES], outputs=list(OUTPUT_NAMES), name=name
    )
    return sys


def initial_state(closed) -> np.ndarray:
    """The closed loop's state at time zero in the order of :func:`as_nlsys`'s states."""
    lp = closed.loop
    if lp.actuator_kind == L.ACTUATOR_SIL:
        return np.concatenate([lp.vehicle_state0, lp.plant_state0])
    return np.array(lp.vehicle_state0, dtype=float)


#: input samples per base step of :func:`loop_inputs` (the recoil pulse is resolved at h/10)
INPUT_SAMPLES_PER_TICK = 10


def loop_inputs(closed, traces: np.ndarray, n_ticks: int) -> tuple[np.ndarray, np.ndarray]:
    """Time points and inputs of :func:`as_nlsys` that replay the loop's run over ticks ``0..n_ticks``.

    First input: the loop's held discrete input (SIL: armature voltage; ideal: road-wheel command)
    as a zero-order hold, with a point 1 ns before each tick so the step falls at the tick; then the
    recoil loads at the CG on a grid of ``h / INPUT_SAMPLES_PER_TICK``, with the heading of the trace.
    Returns ``(t of shape (m,), u of shape (5, m))``.
    """
    lp = closed.loop
    h, kind = lp.step_s, lp.actuator_kind
    n = int(n_ticks)
    held = traces[:n, COL["motor_voltage_v" if kind == L.ACTUATOR_SIL else "wheel_angle_cmd_rad"]]
    ticks = np.arange(n + 1) * h
    fine = np.unique(
        np.concatenate([np.arange(n * INPUT_SAMPLES_PER_TICK + 1) * (h / INPUT_SAMPLES_PER_TICK), ticks[1:] - 1e-9])
    )
    u0 = held[np.clip(np.searchsorted(ticks, fine, side="right") - 1, 0, n - 1)]
    heading = np.interp(fine, traces[:, 0], traces[:, COL["heading_rad"]])
    scratch = coupled_scratch()
    uv = scratch.vehicle_input
    dist = np.zeros((4, fine.size))
    for i, t in enumerate(fine):
        vehicle_inputs_into(t, heading[i], 0.0, lp.recoil, lp.turret, scratch.loads, uv)
        dist[:, i] = uv[VM.DISTURBANCE_FX], uv[VM.DISTURBANCE_FY], uv[VM.DISTURBANCE_MX], uv[VM.DISTURBANCE_MZ]
    return fine, np.vstack([u0, dist])
